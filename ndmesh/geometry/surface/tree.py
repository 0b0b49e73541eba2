"""A binary tree over triangles, as ranges of one permutation.

The winding number (:mod:`.winding`) sums clusters of it and the closest
points (:mod:`.distance`) search its boxes.
"""

import numpy as np

_BLOCK = 1 << 12  # query boxes searched together by frontier


def ranges(start, count):
    """Concatenated ``arange(start[i], start[i] + count[i])``."""
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    return np.repeat(start, count) + local


def split_order(centroids, leaf):
    """A tree over the triangles: a permutation and the nodes as ranges of it.

    Each node's range is split at its median along the longest side of its
    centroids' box until at most ``leaf`` remain.

    Returns
    -------
    order : (m,) int
    start, stop, left : (k,) int
        Node ranges ``order[start:stop]`` and first child (-1 for a leaf;
        the second child is ``left + 1``).
    """
    order = np.arange(len(centroids))
    start, stop, left = [0], [len(centroids)], [-1]
    todo = [0]
    while todo:
        node = todo.pop()
        s, e = start[node], stop[node]
        if e - s <= leaf:
            continue
        idx = order[s:e]
        axis = int(np.argmax(np.ptp(centroids[idx], axis=0)))
        half = (e - s) // 2
        part = np.argpartition(centroids[idx, axis], half)
        order[s:e] = idx[part]
        left[node] = len(start)
        for lo, hi in ((s, s + half), (s + half, e)):
            start.append(lo)
            stop.append(hi)
            left.append(-1)
            todo.append(len(start) - 1)
    return order, np.array(start), np.array(stop), np.array(left)


def box_gap2(box, x):
    """Squared distance from each point ``x (k, 3)`` to its box ``box (k, 2, 3)``."""
    gap = np.maximum(box[:, 0] - x, x - box[:, 1])
    gap = np.maximum(gap, 0.0, out=gap)
    return np.einsum("ij,ij->i", gap, gap)


def frontier(box, left, query, reach, size):
    """For each query box, the nodes that hold every triangle within ``reach`` of it.

    The tree is searched from the root for all query boxes at once; a node is
    kept when its box is within ``reach`` of the query box, and opened while
    it is longer than ``size`` and not a leaf. A triangle within ``reach`` of
    the query box lies in a node box within it, so it lies in one of the
    nodes returned.

    Parameters
    ----------
    box : (k, 2, 3) float
        Node boxes (lower and upper corner).
    left : (k,) int
        First child of each node, -1 for a leaf.
    query : (n, 2, 3) float
        Query boxes.
    reach : (n,) float
    size : float

    Returns
    -------
    first, count : (n,) int
        Query ``i`` has the nodes ``nodes[first[i]:first[i] + count[i]]``.
    nodes : (s,) int
    """
    n = len(query)
    long = np.ptp(box, axis=1).max(axis=1) > size
    done_ball, done_node = [], []
    for s in range(0, n, _BLOCK):  # blocks of queries bound the pairs held at once
        ball = np.arange(s, min(s + _BLOCK, n))
        node = np.zeros(len(ball), dtype=np.int64)
        while len(ball):
            b, qb = box[node], query[ball]
            gap = np.maximum(np.maximum(b[:, 0] - qb[:, 1], qb[:, 0] - b[:, 1]), 0.0)
            keep = np.einsum("ij,ij->i", gap, gap) <= reach[ball] ** 2
            ball, node = ball[keep], node[keep]
            stay = (left[node] < 0) | ~long[node]
            done_ball.append(ball[stay])
            done_node.append(node[stay])
            ball = np.repeat(ball[~stay], 2)
            node = np.repeat(left[node[~stay]], 2)
            node[1::2] += 1
    ball = np.concatenate(done_ball + [np.empty(0, dtype=np.int64)])
    node = np.concatenate(done_node + [np.empty(0, dtype=np.int64)])
    order = np.argsort(ball, kind="stable")
    count = np.bincount(ball, minlength=n)
    return np.cumsum(count) - count, count, node[order]
