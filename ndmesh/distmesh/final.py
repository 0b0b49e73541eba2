"""The end of the DistMesh loop: exact boundary projection and the final triangulation.

:func:`project` is the loop's step 7 (Newton projection onto the boundary);
:func:`finished` projects the boundary vertices exactly, triangulates the
points once more and keeps the cells that belong to the domain, oriented and
compacted. The ODT rounds (:func:`ndmesh.odt.rounds`) end each round with it.
"""

import logging

import numpy as np
from scipy.spatial import cKDTree

from ..constraints import DEEP, NOTCH, REACH, SNAP
from ..geometry.points import spaced, unit_gradient
from ..simplices import boundary_facets, compacted, open_ridges, signed_volumes
from . import delaunay, flips2d

log = logging.getLogger(__name__)

# The final triangulation keeps every cell whose centroid is inside by more than
# GEPS_FINAL·h: with the loop's 0.1·h, valid boundary cells would be dropped and
# interior points exposed as boundary vertices. Cells with all vertices on the
# boundary still need the loop's geps, which drops flat cells of co-planar
# boundary points.
GEPS_FINAL = 1e-3
# A final boundary vertex deeper than DEEP·h (constraints.DEEP) whose projection
# still inverts cells after PLAIN triangulations sits where cells across a
# feature too small for the loop's points (a hole of radius 0.6 h) were dropped:
# surface points at least SPACING·h apart are added there instead, and the
# points triangulated again.
SPACING = 0.25
PLAIN, TRIES = 3, 10  # final triangulations without surface points added, and in all
LATE = 40  # more Newton steps for boundary points still off the surface (see onto_surface)
STUCK = 1e-4  # times h: a boundary vertex farther from the surface after them is stuck


def project(domain, p, mask, steps=1):
    """Step 7: the rows in ``mask`` onto the boundary by ``domain.project`` (in place).

    :meth:`ndmesh.geometry.base.Geometry.project` is the one projection: Newton's
    ``p -= d ∇d / |∇d|²`` (a :class:`~ndmesh.geometry.surface.Surface` projects exactly).
    """
    idx = np.flatnonzero(mask)
    if len(idx):
        p[idx] = domain.project(p[idx], steps=steps)
    return p


def onto_surface(domain, p, mask, h0):
    """:func:`project` of the rows in ``mask`` with 6 steps, then up to LATE more for those
    still off the surface by more than 1e-12·h0 (a sharp edge of an ``Implicit``, where
    Newton's steps alternate between the two sides and converge only linearly)."""
    p = project(domain, p, mask, steps=6)
    idx = np.flatnonzero(mask)
    for _ in range(LATE):
        off = idx[np.abs(domain.distance(p[idx])) > 1e-12 * h0]
        if len(off) == 0:
            break
        off_mask = np.zeros(len(p), dtype=bool)
        off_mask[off] = True
        p = project(domain, p, off_mask, steps=1)
        idx = off
    return p


def bisected(domain, p, t, mask, h0, steps=60):
    """Rows of ``mask`` Newton left outside the surface go onto it by bisection (in place).

    Where the gradient vanishes on the surface (a cusp edge of an
    ``Implicit``) Newton's steps stall a little off it. The segment from
    such a vertex to the centroid of one of its cells inside the domain
    crosses the surface; halving it ``steps`` times puts the vertex on the
    inside end, within ``2**-steps`` of the cell's size from the surface.
    """
    idx = np.flatnonzero(mask)
    off = np.zeros(len(p), dtype=bool)
    off[idx[domain.distance(p[idx]) > 1e-9 * h0]] = True  # outside: a segment inward crosses
    if not off.any():
        return p
    near = np.flatnonzero(off[t].any(axis=1))  # the cells at those vertices, in order
    centre = p[t[near]].mean(axis=1)
    inside = near[domain.distance(centre) < 0]
    vert, first = np.unique(t[inside].ravel(), return_index=True)
    cell = np.full(len(p), -1)
    cell[vert] = inside[first // t.shape[1]]
    v = np.flatnonzero(off & (cell >= 0))
    centre = p[t[cell[v]]].mean(axis=1)
    a, b = p[v], centre  # outside, inside
    for _ in range(steps):
        mid = 0.5 * (a + b)
        out = domain.distance(mid) > 0
        a[out], b[~out] = mid[out], mid[~out]
    p[v] = b  # the inside end
    return p


def onto(domain):
    """``project(x (s, d)) -> (s, d)``: every point onto the boundary (Newton, as in :func:`finished`)."""
    return lambda x: project(domain, x, np.ones(len(x), dtype=bool), steps=6)


def onto_features(domain, p, mask, h0):
    """Points of ``mask`` within REACH·h0 of another flat face go onto the feature (in place).

    Probed at depth ``r = REACH·h0`` below the point along its normal, the
    distance is ``-r`` unless another face is closer; the nearest point on that
    face, backed up by ``r`` along the normal, lies on both faces where they
    are flat and meet at a right angle (box edges and 2-faces), which is
    checked; a target within SPACING·h0 of another point (a fixed corner) is
    not taken. Returns ``p`` and the ``(n,)`` bool mask of the moved points.
    """
    idx = np.flatnonzero(mask)
    x, r, tol = p[idx], REACH * h0, 1e-9 * h0
    n = unit_gradient(domain, x)
    below = x - r * n
    near = domain.distance(below) > -r * (1 - 1e-6)  # another face is closer than r
    y = project(domain, below, near, steps=6) + r * n
    on = (np.abs(domain.distance(y)) <= tol) & (np.abs(domain.distance(y - r * n)) <= tol)
    step = np.sqrt(((y - x) ** 2).sum(axis=1))
    take = np.flatnonzero(near & on & (step > tol) & (step <= r))
    if len(take):  # not onto (or next to) another point, such as a fixed corner
        dist, nbr = cKDTree(p).query(y[take], k=2)
        other = np.where(nbr[:, 0] == idx[take], dist[:, 1], dist[:, 0])
        take = take[other >= SPACING * h0]
    p[idx[take]] = y[take]
    moved = np.zeros(len(p), dtype=bool)
    moved[idx[take]] = True
    return p, moved


def _surface_points(domain, p, t, deep, h0):
    """Surface points ``(k, d)`` where ``deep`` vertices are exposed: the projections
    of the centroids of the boundary facets of ``t`` around them that reach the
    surface (within STUCK·h0), at least ``SPACING·h0`` from the points and from
    each other."""
    bf = boundary_facets(t)
    bf = bf[deep[bf].any(axis=1)]
    if len(bf) == 0:
        return p[:0]
    x = onto(domain)(p[bf].mean(axis=1))
    return _apart(x[np.abs(domain.distance(x)) <= STUCK * h0], p, h0)  # not stuck inside a union


def _pinch_points(domain, p, t, h0):
    """Points ``(k, d)`` at the midpoints of the ridges where the kept cells of ``t`` pinch
    the boundary, at least ``SPACING·h0`` from the points and from each other.

    Around such a ridge the Delaunay cells are kept and dropped in turn: the
    points are too sparse there for one choice (four co-planar feature points
    whose flat filler cell goes, a fold of the surface within a cell); a point
    at the ridge splits it. A midpoint within SNAP·h0 of the boundary, or
    outside it (a chord across a concave fold), is projected onto it.
    """
    ridges = open_ridges(t)
    if len(ridges) == 0:
        return p[:0]
    x = p[ridges].mean(axis=1)
    near = domain.distance(x) > -SNAP * h0
    x[near] = onto(domain)(x[near])
    return _apart(x, p, h0)


def _apart(x, p, h0):
    """The new points ``x (k, d)`` at least ``SPACING·h0`` from the points ``p`` and from
    each other (greedily, in order)."""
    x = x[cKDTree(p).query(x)[0] >= SPACING * h0]
    return x[spaced(x, SPACING * h0)]


def finished(domain, p, t, labels, geps, h0, *, backend=None):
    """Final triangulation, exact boundary projection, orientation, compaction.

    ``p`` starts with the ``len(labels)`` fixed points, ``labels (k,) int`` the
    feature each samples; returns ``(points, cells, labels)``, the fixed points
    (and their labels) still first, minus any no cell uses.

    Points within SNAP·h of the boundary and the boundary vertices of the
    loop's last triangulation ``t`` are projected first, so the final Delaunay
    sees them where they will stay (in 2-D by repairing ``t``, as in the loop;
    Qhull if that fails); if projecting the final boundary vertices still
    inverts a cell or puts its centroid outside the domain, the points are
    retriangulated once more (PLAIN times), then with surface points added
    where the inverting vertices lie deeper than DEEP·h (see there), and free
    vertices that Newton's steps cannot bring onto the surface removed.
    ``backend`` is the Delaunay code (``Settings.delaunay_backend``).
    """
    labels = np.asarray(labels, dtype=np.int64)
    nfix = len(labels)
    move = np.zeros(len(p), dtype=bool)
    move[boundary_facets(t)] = True
    move |= domain.distance(p) > -SNAP * h0
    grown = False  # surface points added: the 2-D repair of ``t`` cannot place them
    for attempt in range(TRIES):
        move[:nfix] = False  # fixed points stay exactly where they are
        start = p.copy()
        p = onto_surface(domain, p, move, h0)
        # A point whose distance only looks small is not on the boundary: near a
        # face of one operand inside a union (the minimum of the operands'
        # distances is the depth in one of them) the loop dropped its cells,
        # and Newton's steps go back and forth between the operands' faces
        # without reaching the surface. It stays; the triangulation decides.
        stuck = move & (domain.distance(p) < -SNAP * h0)
        p[stuck], move[stuck] = start[stuck], False
        p, _ = onto_features(domain, p, move, h0)
        # 2-D: flips of the loop's triangulation (None if they cannot repair it).
        repair = p.shape[1] == 2 and not grown
        t = flips2d.retriangulated(p, t, domain.distance, GEPS_FINAL * h0) if repair else None
        if t is None:
            on = np.abs(domain.distance(p)) <= GEPS_FINAL * h0
            t = delaunay.inside_simplices(
                p, domain.distance, GEPS_FINAL * h0, h=h0, on_boundary=on, flat_geps=geps,
                gradient=domain.gradient, backend=backend,
            )
        new = _pinch_points(domain, p, t, h0) if attempt < TRIES - 1 else p[:0]
        if len(new):  # a pinched boundary: points where it pinches, then again
            log.debug("%d pinched ridges: %d points added", len(open_ridges(t)), len(new))
            move = np.concatenate([move, domain.distance(new) > -SNAP * h0])
            p, grown = np.vstack([p, new]), True
            continue
        move[:] = False
        move[boundary_facets(t)] = True
        move[:nfix] = False
        depth = np.abs(domain.distance(p))
        if depth[move].max(initial=0) <= 1e-12 * h0:
            break
        before = p.copy()
        p = onto_surface(domain, p, move, h0)
        p = bisected(domain, p, t, move, h0)
        v = signed_volumes(p, t)
        # A cell whose last free vertex went onto a concave part of the surface
        # can end up outside the domain (in 4-D, 12 cells on a ball minus ball);
        # one across a concave crease may be a hair out (NOTCH).
        out = domain.distance(p[t].mean(axis=1)) >= NOTCH * h0
        # Newton may not reach the surface from a vertex exposed across a
        # concave crease whose distance is the depth in one operand of a union
        # (it goes back and forth between the operands' faces).
        stuck = move & (np.abs(domain.distance(p)) > STUCK * h0)
        if (v > 0).all() and not out.any() and not stuck.any():
            break
        log.debug(
            "final projection inverted %d cells, moved %d outside and left %d off the "
            "surface; retriangulating", int((v <= 0).sum()), int(out.sum()), int(stuck.sum()),
        )
        # A feature the loop's points missed: give it surface points instead.
        deep = move & ((depth > DEEP * h0) | stuck)
        plain = attempt < PLAIN - 1 or attempt == TRIES - 1
        new = before[:0] if plain else _surface_points(domain, before, t, deep, h0)
        if len(new):
            log.debug("%d vertices exposed %.2g h deep: %d surface points added",
                      int(deep.sum()), float(depth[deep].max() / h0), len(new))
            p[deep] = before[deep]
            p, grown = np.vstack([p, new]), True
            move = np.concatenate([move & ~deep, np.ones(len(new), dtype=bool)])
        # A free vertex still stuck is exposed on an operand's face inside a union (a
        # cell across a concave crease was dropped): Newton cannot reach the surface
        # from there, and it goes (the surface points above fill in for it).
        gone = np.flatnonzero(stuck)  # free: move excludes the fixed points
        if not plain and len(gone):
            log.debug("%d free vertices stuck off the surface removed", len(gone))
            p, move, grown = np.delete(p, gone, axis=0), np.delete(move, gone), True
    used = np.zeros(len(p), dtype=bool)
    used[t.ravel()] = True
    return (*compacted(p, t), labels[used[:nfix]])
