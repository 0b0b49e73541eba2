"""Cell scores and vertex stars: the bookkeeping every sliver pass shares.

The score of a cell is its worst dihedral angle with large angles counted
against it too: ``min(θ_min, ratio · (180° − θ_max))``, in degrees. With
``ratio = 25/30`` a 150° angle scores like a 25° one. Angles come from
:func:`ndmesh.quality.min_max_dihedral`, so the metric has one definition.
"""

import numpy as np

from ... import quality

GAIN = 1e-3  # degrees: the smallest gain of a worst score that counts (flips, smoothing, collapses)


def scores(points, cells, ratio):
    """Score ``(m,)`` in degrees of each cell; 0 for inverted or flat cells.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    ratio : float
        Weight of ``180° − θ`` against ``θ``.
    """
    if len(cells) == 0:
        return np.zeros(0)
    lo, hi = quality.min_max_dihedral(points, cells)
    return np.minimum(lo, ratio * (180.0 - hi))


def simplex_scores(X, ratio):
    """Scores of simplices given by coordinates ``X (..., d + 1, d)``, shape ``X.shape[:-2]``."""
    lo, hi = quality.simplex_min_max_dihedral(X)
    return np.minimum(lo, ratio * (180.0 - hi))


class Stars:
    """Vertex-to-cell incidence in CSR form (the star of every vertex).

    Parameters
    ----------
    cells : (m, d + 1) int
    n : int
        Number of points.
    """

    def __init__(self, cells, n):
        k = cells.shape[1]
        flat = cells.ravel()
        order = np.argsort(flat, kind="stable")
        self.ptr = np.concatenate([[0], np.cumsum(np.bincount(flat, minlength=n))])
        self.cell, self.slot = order // k, order % k

    def degree(self, verts):
        """Number of cells around each vertex, ``(s,)``."""
        return self.ptr[verts + 1] - self.ptr[verts]

    def gather(self, verts):
        """Star entries of ``verts``: ``(owner, cell, slot)``, grouped by owner.

        ``owner`` indexes ``verts``; ``cells[cell, slot] == verts[owner]``.
        """
        start, deg = self.ptr[verts], self.degree(verts)
        owner = np.repeat(np.arange(len(verts)), deg)
        first = np.repeat(start - (np.cumsum(deg) - deg), deg)
        idx = first + np.arange(int(deg.sum()))
        return owner, self.cell[idx], self.slot[idx]

    def cells_of(self, verts):
        """Unique cells that touch any of ``verts``, ``(k,)`` int."""
        return np.unique(self.gather(np.asarray(verts, dtype=np.int64))[1])


def group_min(values, owner, n):
    """Minimum of ``values`` per owner (owners sorted, every owner present), ``(n, ...)``."""
    starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
    out = np.minimum.reduceat(values, starts, axis=0)
    if len(out) != n:  # owners with no entry keep +inf
        full = np.full((n,) + values.shape[1:], np.inf)
        full[owner[starts]] = out
        return full
    return out


def independent(verts, stars, cells, rng):
    """A subset of ``verts`` no two of which share a cell (Luby's rule).

    Each candidate draws a random priority; it is kept if it has the highest
    priority among the candidates of every cell around it. A vertex in no
    cell (peeling removed its last one) has no star to improve and is never
    kept.
    """
    verts = np.asarray(verts, dtype=np.int64)
    if len(verts) == 0:
        return verts
    prio = np.full(len(stars.ptr) - 1, -1.0)
    prio[verts] = rng.random(len(verts))
    owner, c, _ = stars.gather(verts)
    top = prio[cells[c]].max(axis=1)
    lost = np.bincount(owner, weights=top > prio[verts][owner], minlength=len(verts))
    return verts[(lost == 0) & (stars.degree(verts) > 0)]


def rescored(points, cells, score, moved, ratio):
    """``score`` with the cells around the ``moved`` vertices scored again (a new array)."""
    touched = np.zeros(len(points), dtype=bool)
    touched[moved] = True
    near = touched[cells].any(axis=1)
    out = score.copy()
    out[near] = scores(points, cells[near], ratio)
    return out
