"""Combinatorics and volumes of simplex arrays, in any dimension.

Plain functions on ``points (n, d) float64`` and ``cells (m, d + 1) int``.
"""

import itertools
from math import factorial

import numpy as np

from .linalg import det


def regular_volume(d: int) -> float:
    """Volume of the unit-edge regular d-simplex, ``sqrt(d+1) / (d! 2^(d/2))``."""
    return np.sqrt(d + 1) / (factorial(d) * 2 ** (d / 2))


def signed_volumes(points, cells):
    """Signed d-volumes of the cells, ``(m,)``; positive for positive orientation.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    """
    p = np.asarray(points, dtype=np.float64)
    c = np.asarray(cells)
    d = p.shape[1]
    if len(c) == 0:
        return np.zeros(0)
    A = p[c[:, 1:]] - p[c[:, :1]]
    return det(A) / factorial(d)


def edges(cells):
    """Unique edges ``(k, 2) int`` of a simplex array, each with ``i < j``.

    Uses 1-D int64 keys ``i * n + j``, much cheaper than ``np.unique(axis=0)``.
    """
    c = np.asarray(cells, dtype=np.int64)
    if len(c) == 0:
        return np.empty((0, 2), dtype=np.int64)
    pairs = np.array(list(itertools.combinations(range(c.shape[1]), 2)))
    a, b = c[:, pairs[:, 0]].ravel(), c[:, pairs[:, 1]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = int(c.max()) + 1
    keys = np.sort(lo * n + hi)
    keys = keys[np.append(True, keys[1:] != keys[:-1])]  # cheaper than np.unique
    return np.stack([keys // n, keys % n], axis=1)


def facets(cells):
    """All facets ``(m * (d + 1), d) int`` in induced (outward) orientation.

    Facet ``i`` of a cell omits vertex ``i``; odd ``i`` get their first two
    vertices swapped, which is the boundary-operator orientation, so facets of
    positively oriented cells face outward. Row ``k`` belongs to cell ``k // (d+1)``.
    """
    c = np.asarray(cells)
    m, k = c.shape
    out = np.empty((m, k, k - 1), dtype=c.dtype)
    for i in range(k):
        f = np.delete(c, i, axis=1)
        if i % 2 and k > 2:
            f[:, [0, 1]] = f[:, [1, 0]]
        out[:, i] = f
    return out.reshape(m * k, k - 1)


def row_groups(rows, *, stable=True):
    """Sort order ``(r,)`` and group starts ``(r,) bool`` (in sorted order) of
    ``rows (r, k) int`` taken as vertex sets.

    Rows become single int64 keys when ``n ** k`` fits (an argsort of one
    array is much cheaper than ``lexsort`` of k); otherwise lexsort. With
    ``stable=False`` the order inside a group is unspecified (but still
    deterministic), and the sort is about twice as fast.
    """
    if rows.shape[1] == 2:  # edges: min/max is cheaper than a row sort
        r = rows.astype(np.int64)
        s = np.stack([np.minimum(r[:, 0], r[:, 1]), np.maximum(r[:, 0], r[:, 1])], axis=1)
    else:
        s = np.sort(rows, axis=1).astype(np.int64)
    n = int(s.max()) + 1 if len(s) else 1
    if n ** s.shape[1] < 2**62:
        keys = s[:, 0]
        for k in range(1, s.shape[1]):
            keys = keys * n + s[:, k]
        order = np.argsort(keys, kind="stable" if stable else None)
        keys = keys[order]
        new = np.append(True, keys[1:] != keys[:-1])
        return order, new
    order = np.lexsort(s.T[::-1])
    s = s[order]
    new = np.ones(len(s), dtype=bool)
    new[1:] = (s[1:] != s[:-1]).any(axis=1)
    return order, new


def boundary_facets(cells, *, with_cells=False):
    """Facets that belong to exactly one cell, ``(b, d) int``, outward oriented.

    With ``with_cells=True`` also return the owning cell of each facet, ``(b,)``.
    """
    c = np.asarray(cells)
    k = c.shape[1]
    f = facets(c)
    if len(f) == 0:
        empty = f.reshape(0, k - 1)
        return (empty, np.zeros(0, dtype=np.int64)) if with_cells else empty
    order, new = row_groups(f, stable=False)  # only groups of one are used
    starts = np.flatnonzero(new)
    counts = np.diff(np.append(starts, len(f)))
    once = order[starts[counts == 1]]
    once.sort()
    return (f[once], once // k) if with_cells else f[once]


def open_ridges(cells):
    """Ridges of the boundary not shared by exactly two boundary facets, ``(r, d - 1) int``
    (sorted vertices): none where the boundary is a closed manifold.

    >>> import numpy as np
    >>> open_ridges(np.array([[0, 1, 2, 3]])).shape  # one tetrahedron: closed
    (0, 2)
    >>> len(open_ridges(np.array([[0, 1, 2, 3], [0, 1, 4, 5]])))  # two that share only an edge
    1
    """
    bf = boundary_facets(cells)
    k = bf.shape[1]
    ridges = np.concatenate([np.delete(bf, i, axis=1) for i in range(k)])
    if len(ridges) == 0:
        return np.sort(ridges, axis=1)
    order, new = row_groups(ridges, stable=False)
    starts = np.flatnonzero(new)
    counts = np.diff(np.append(starts, len(ridges)))
    return np.sort(ridges[order[starts[counts != 2]]], axis=1)


def open_ridges_at(cells, verts):
    """How many :func:`open_ridges` of ``cells`` have a vertex among ``verts (k,)``.

    ``cells`` need only be the cells with a vertex among ``verts``: they hold
    every facet through such a ridge, so the count is the whole mesh's.
    """
    return int(np.isin(open_ridges(cells), verts).any(axis=1).sum())


def cell_neighbors(cells):
    """Neighbor across each facet, ``(m, d + 1) int``; -1 on the boundary.

    ``nbr[c, i]`` is the cell sharing the facet opposite vertex ``i`` of ``c``.
    """
    c = np.asarray(cells)
    m, k = c.shape
    f = facets(c)
    order, new = row_groups(f)
    nbr = np.full(m * k, -1, dtype=np.int64)
    pair = ~new[1:]  # sorted row j+1 equals row j: an interior facet
    a, b = order[:-1][pair], order[1:][pair]
    nbr[a], nbr[b] = b // k, a // k
    return nbr.reshape(m, k)


def oriented(points, cells):
    """Cells reordered so that every signed volume is non-negative."""
    c = np.array(cells, copy=True)
    neg = signed_volumes(points, c) < 0
    c[neg, 0], c[neg, 1] = c[neg, 1], c[neg, 0].copy()
    return c


def compacted(points, cells):
    """Drop unused points and renumber the cells; returns ``(points, cells)``."""
    used = np.zeros(len(points), dtype=bool)
    used[np.asarray(cells).ravel()] = True
    new = np.cumsum(used) - 1
    return np.asarray(points)[used], new[cells]


def facet_normals(points, facets):
    """Unit normals ``(b, d)`` of facets ``(b, d) int`` (generalised cross product)."""
    X = points[facets]
    E = X[:, 1:] - X[:, :1]  # (b, d - 1, d)
    d = points.shape[1]
    n = np.empty((len(facets), d))
    for k in range(d):
        minor = np.delete(E, k, axis=2)
        n[:, k] = (-1) ** k * det(minor)
    norm = np.sqrt((n**2).sum(axis=1))
    return n / np.where(norm > 0, norm, 1.0)[:, None]
