"""Optimal Delaunay triangulation (ODT) smoothing: sweeps of vertex moves.

Chen and Xu's ODT update moves a vertex to the volume-weighted mean of the
circumcentres of its cells, ``x* = Σ|τ| c_τ / Σ|τ|``, the minimiser over
``x`` of the interpolation error of ``|x|²`` on its star. With a Delaunay
retriangulation after each sweep (the caller's) the iteration lifts the mean
cell quality. Interior vertices relax toward ``x*``; boundary vertices on a
smooth part of the surface move by the tangential part of the same update
and are projected back; fixed and sharp-feature vertices stay.
:func:`rounds` is what ``generate`` runs after the loop: rounds of sweeps,
each round ending with the final triangulation again (4-D) or not (3-D).
"""

import numpy as np

from . import finish, linalg
from .simplices import signed_volumes

OMEGA = 0.7  # relaxation: the fraction of the way to x* taken in one sweep
# 4-D: the loop's spring equilibria are disordered (interior cells q ~ 0.81;
# the A4* lattice has 0.89 but the loop does not keep it). ODT rounds, each of
# a few sweeps on a fixed triangulation and then the final triangulation, lift
# the mean radius ratio on the unit ball at h=0.2 from 0.79 to 0.82 before
# sliver removal, and make that stage faster. A sweep costs 1/7 of a round
# (the Qhull call): 8 rounds of 2 sweeps gain 0.001-0.002 over 8 of 1.
# 3-D: a new triangulation would cost a Qhull call (1 s on the ball at h=0.05),
# so its 2 sweeps keep the loop's; they gain 0.001-0.003 in mean q after
# sliver removal for ~0.4 s on that ball (4 sweeps left a smooth difference
# of balls with 4 cells under the 30° aim, worst 21°).
# dimension: (rounds, sweeps per round, triangulate again after each round)
ROUNDS = {3: (1, 2, False), 4: (8, 2, True)}


def circumcentres(points, cells):
    """Circumcentres ``(m, d)`` of the non-degenerate ``cells``.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    """
    X = points[cells]
    E = X[:, 1:] - X[:, :1]
    with np.errstate(divide="ignore", invalid="ignore"):  # flat cells: inf, then NaN targets
        offset = np.einsum("mij,mj->mi", linalg.inv(E), 0.5 * (E**2).sum(axis=2))
    return X[:, 0] + offset


def targets(points, cells):
    """ODT positions ``(n, d)``: volume-weighted circumcentre mean per vertex (NaN if unused)."""
    n, d = points.shape
    vol = np.abs(signed_volumes(points, cells))
    c = circumcentres(points, cells)
    flat = cells.ravel()
    with np.errstate(invalid="ignore"):
        weight = np.bincount(flat, np.repeat(vol, d + 1), n)
        sums = np.stack(
            [np.bincount(flat, np.repeat(vol * c[:, k], d + 1), n) for k in range(d)], axis=1
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / weight[:, None]


def sweep(points, cells, domain, *, interior, sliding, project, omega=OMEGA, flat=None):
    """One ODT sweep; returns new points ``(n, d)`` (the input is not changed).

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
        Positively oriented, non-degenerate cells.
    domain : Geometry
        Gives the surface normals of the sliding vertices.
    interior, sliding : (n,) bool
        Vertices that move freely, and boundary vertices that slide.
    project : callable
        ``project(x (s, d)) -> (s, d)`` onto the boundary.
    omega : float
        Relaxation factor in (0, 1].
    flat : tuple, optional
        ``(mask (n,), frames (n, d, d))`` as from
        :func:`ndmesh.slivers.surface.flat_frames`: boundary vertices that move
        by the part of the update within their flat faces, where it keeps them
        on the surface.
    """
    p = np.array(points, dtype=np.float64, copy=True)
    goal = targets(p, cells)
    step = omega * (goal - p)
    ok = np.isfinite(step).all(axis=1)
    free = interior & ok
    p[free] += step[free]
    slide = np.flatnonzero(sliding & ok)
    if len(slide):
        g = domain.gradient(p[slide])
        g /= np.maximum(np.sqrt((g**2).sum(axis=1)), 1e-300)[:, None]
        tangential = step[slide] - (step[slide] * g).sum(axis=1)[:, None] * g
        p[slide] = project(p[slide] + tangential)
    if flat is not None and (flat[0] & ok).any():
        f = np.flatnonzero(flat[0] & ok)
        U = flat[1][f]
        x = p[f] + np.einsum("sjd,sj->sd", U, np.einsum("sjd,sd->sj", U, step[f]))
        # A move out of the face's extent leaves the surface: such vertices stay.
        stay = np.abs(domain.distance(x)) <= 1e-6 * np.sqrt((step[f] ** 2).sum(axis=1))
        p[f[stay]] = x[stay]
    return p


def without_inversions(old, new, cells):
    """``new (n, d)`` with the vertices of cells it would invert kept at ``old`` (a new array).

    Reverting a vertex can flip a neighbouring cell in turn, so this repeats
    until every cell of ``cells`` is positively oriented, as it is at ``old``.
    """
    p = np.array(new, dtype=np.float64, copy=True)
    while True:
        bad = signed_volumes(p, cells) <= 0
        if not bad.any():
            return p
        back = np.unique(cells[bad])
        back = back[(p[back] != old[back]).any(axis=1)]
        if len(back) == 0:  # the inverted cells were inverted at ``old`` too
            return p
        p[back] = old[back]


def rounds(domain, p, t, fixed, size, geps, h0):
    """ODT smoothing after the loop: ``ROUNDS[d]`` rounds of :func:`sweep`.

    Within a round the triangulation stays fixed; after it the points are
    triangulated again (:func:`ndmesh.finish.finished`) or, without that, a
    sweep never inverts a cell (:func:`without_inversions`). Interior vertices move,
    boundary vertices on smooth parts of the surface slide along it, fixed
    and sharp-feature vertices stay; the fixed points remain the first ones.
    The sliding changes the volume error a little; sliver removal, told the
    volume from before, wins it back first.
    """
    from .slivers import surface

    project = finish.onto(domain)
    count, sweeps, again = ROUNDS[p.shape[1]]
    for _ in range(count):
        nfix = int(fixed.sum())
        boundary, sliding = surface.classify(p, t, domain, nfix, size)
        flat = surface.flat_frames(p, t, np.flatnonzero(boundary & ~sliding & ~fixed))
        for _ in range(sweeps):
            new = sweep(
                p, t, domain, interior=~boundary & ~fixed, sliding=sliding & ~fixed,
                project=project, flat=flat,
            )
            p = new if again else without_inversions(p, new, t)
        if again:
            p, t, fixed = finish.finished(domain, p, t, nfix, geps, h0)
    return p, t, fixed
