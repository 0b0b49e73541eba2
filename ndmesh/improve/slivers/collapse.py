"""Edge collapse: a free vertex of a bad cell merged into a neighbour.

When flips and smoothing stall, the vertex that keeps a cell flat is often
pressed against another one it cannot leave: a loop point a hair from a
fixed crease point, a cap point squeezed against a sharp rim. Collapsing the
edge ``vw`` removes ``v``: the cells holding both ``v`` and ``w`` go, and the
rest of ``v``'s star takes ``w`` in its place (``w`` does not move). No other
vertex may so lose its last cell (a fixed point among them would be lost).

For an interior ``v`` the new cells cover the old star exactly when every one
of them is positively oriented (they then have the star's boundary, so each
point is covered once). A boundary ``v`` goes only into a boundary ``w``, and
every boundary facet the collapse creates must lie on the surface: its normal
within ``KEEP_NORMAL_COS`` of the surface normal (a facet cut across a sharp
edge fails that), unless the old facets around ``v`` already cut across the
feature at least as deep. No facet may end up in more than two cells, and
no ridge in other than two boundary facets where it was not (a pinch). A
collapse is taken when it raises the worst score of ``v``'s star, and
boundary collapses spend the volume budget like boundary moves do.
"""

import numpy as np

from ... import constraints
from ...simplices import (
    cell_neighbors,
    facet_normals,
    facets,
    open_ridges_at,
    signed_volumes,
)
from .smoothing import VOLUME_TOL, volume_cost
from .stars import GAIN, Stars, simplex_scores

IDENTITY_RTOL = 1e-9  # an interior collapse keeps the star's volume to this


def _pairs(cells, bad, movable, boundary):
    """Candidate edges ``(v, w) (k, 2)`` of the ``bad`` cells, ``v`` movable."""
    c = cells[bad]
    k = c.shape[1]
    i, j = np.nonzero(~np.eye(k, dtype=bool))
    pairs = np.unique(np.stack([c[:, i].ravel(), c[:, j].ravel()], axis=1), axis=0)
    v, w = pairs[:, 0], pairs[:, 1]
    return pairs[movable[v] & (boundary[w] | ~boundary[v])]


def _candidate(points, cells, score, stars, nbr, v, w, boundary, domain, ratio):
    """Evaluate collapsing ``v`` into ``w``.

    Returns ``(gain, star, new (r, d + 1), new_scores (r,), change, claim)`` or
    ``None`` if the collapse is invalid: ``star`` are the cells it removes,
    ``change`` the change of mesh volume, ``claim`` every cell it reads.
    """
    star = stars.gather(np.array([v]))[1]
    old = cells[star]
    new = old[~(old == w).any(axis=1)].copy()
    new[new == v] = w
    vol = signed_volumes(points, new)
    if len(new) == 0 or (vol <= 0).any():
        return None
    gone = np.setdiff1d(old.ravel(), np.append(new.ravel(), v))  # in the star, not in its new cells
    if any(len(np.setdiff1d(stars.cells_of([u]), star)) == 0 for u in gone):
        return None  # u would be left in no cell: only v goes
    each = simplex_scores(points[new], ratio)
    gain = float(each.min()) - float(score[star].min())
    if gain <= GAIN:
        return None
    change = float(vol.sum() - signed_volumes(points, old).sum())
    if not boundary[v] and abs(change) > IDENTITY_RTOL * float(vol.sum()):
        return None
    around = stars.gather(np.array([w]))[1]
    near = nbr[star].ravel()
    claim = np.unique(np.concatenate([star, around, near[near >= 0]]))
    rest = np.setdiff1d(claim, star, assume_unique=True)
    exposed, ok = _exposed(np.concatenate([cells[rest], new]), len(rest))
    if not ok:
        return None
    exposed = exposed[(exposed == w).any(axis=1)]
    if len(exposed):
        if not boundary[v] or not boundary[exposed].all():
            return None
        was = _exposed(cells[claim], 0)[0]
        if not _on_surface(points, exposed, was[(was == v).any(axis=1)], domain):
            return None
    if boundary[v] and _pinches(cells, stars, star, new):
        return None
    return gain, star, new, each, change, claim


def _pinches(cells, stars, star, new):
    """Whether replacing the cells ``star`` by ``new`` pinches the boundary: more open
    ridges with a vertex among the star's (counted on the cells touching them)."""
    verts = np.unique(cells[star])
    patch = stars.cells_of(verts)
    rest = np.setdiff1d(patch, star, assume_unique=True)
    after = open_ridges_at(np.concatenate([cells[rest], new]), verts)
    return after > open_ridges_at(cells[patch], verts)


def _exposed(cells, start):
    """Facets ``(b, d)`` of ``cells[start:]`` in no other of ``cells``, and whether
    no facet of those is in three cells."""
    f = np.sort(facets(cells), axis=1)
    keys, inverse, count = np.unique(f, axis=0, return_inverse=True, return_counts=True)
    mine = inverse.ravel()[start * cells.shape[1]:]
    return keys[np.unique(mine[count[mine] == 1])], bool((count[mine] <= 2).all())


def _on_surface(points, exposed, was, domain):
    """Whether the new boundary facets ``exposed`` follow the surface.

    Each must keep the surface normal at its centre within ``KEEP_NORMAL_COS``
    or, where the old facets ``was`` already cut across a sharp feature,
    have its centre no deeper inside than the deepest of them.
    """
    centre = points[exposed].mean(axis=1)
    normal = facet_normals(points, exposed)
    cos = np.abs((normal * constraints.unit_gradient(domain, centre)).sum(axis=1))
    deepest = np.abs(domain.distance(points[was].mean(axis=1))).max(initial=0.0)
    return bool(((cos >= constraints.KEEP_NORMAL_COS) | (np.abs(domain.distance(centre)) <= deepest)).all())


def collapsed(points, cells, score, bad, *, movable, boundary, domain, size, ratio, error,
              budget):
    """One round of edge collapses that raise the worst score around ``bad`` cells.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
        Positively oriented cells.
    score : (m,) float
        Current cell scores (see :func:`.stars.scores`).
    bad : (m,) bool
        Cells whose edges are tried.
    movable, boundary : (n,) bool
        Vertices that may be removed; vertices on the surface.
    domain : Geometry
    size : callable
        ``size(x (s, d)) -> (s,)`` local edge length.
    ratio : float
    error : float
        Estimated volume error of the mesh (see :func:`.smoothing.volume_cost`).
    budget : float
        How much boundary collapses may grow the volume error in all.

    Returns
    -------
    cells : (m', d + 1) int
        A new array: untouched cells in their order, then the new ones.
        Removed vertices are no longer used (their points stay).
    score : (m',) float
    count : int
        Number of collapses.
    """
    pairs = _pairs(cells, bad, movable, boundary)
    if len(pairs) == 0:
        return cells, score, 0
    stars, nbr = Stars(cells, len(points)), cell_neighbors(cells)
    d = points.shape[1]
    tol = VOLUME_TOL * size(points[pairs[:, 0]]) ** d
    found = []
    for (v, w), free in zip(pairs, tol):
        c = _candidate(points, cells, score, stars, nbr, v, w, boundary, domain, ratio)
        if c is not None:
            found.append((c, volume_cost(c[4], error) if boundary[v] else 0.0, free))
    found.sort(key=lambda item: -item[0][0])
    taken = np.zeros(len(cells), dtype=bool)
    drop, added, added_score, spent = [], [], [], 0.0
    for (gain, star, new, each, change, claim), cost, free in found:
        if taken[claim].any() or (cost > free and spent + cost > budget):
            continue
        taken[claim] = True
        spent += max(cost, 0.0) if cost > free else 0.0
        drop.append(star)
        added.append(new)
        added_score.append(each)
    if not drop:
        return cells, score, 0
    keep = np.ones(len(cells), dtype=bool)
    keep[np.concatenate(drop)] = False
    return (
        np.concatenate([cells[keep], *added]),
        np.concatenate([score[keep], *added_score]),
        len(drop),
    )
