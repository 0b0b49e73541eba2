"""A binary tree over triangles, as ranges of one permutation.

The winding number (:mod:`.winding`) sums clusters of it and the closest
points (:mod:`.distance`) search its boxes.
"""

import numpy as np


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
