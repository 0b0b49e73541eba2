"""Optimal Delaunay triangulation (ODT) smoothing: one sweep of vertex moves.

Chen and Xu's ODT update moves a vertex to the volume-weighted mean of the
circumcentres of its cells, ``x* = Σ|τ| c_τ / Σ|τ|``, the minimiser over
``x`` of the interpolation error of ``|x|²`` on its star. With a Delaunay
retriangulation after each sweep (the caller's) the iteration lifts the mean
cell quality. Interior vertices relax toward ``x*``; boundary vertices on a
smooth part of the surface move by the tangential part of the same update
and are projected back; fixed and sharp-feature vertices stay.
"""

import numpy as np

from . import linalg
from .simplices import signed_volumes

OMEGA = 0.7  # relaxation: the fraction of the way to x* taken in one sweep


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
