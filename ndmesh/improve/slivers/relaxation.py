"""Whole-mesh relaxation sweeps that never let a cell fall below the target.

* :func:`relaxed` moves interior vertices toward the volume-weighted centroid
  of their cells (a Jacobi sweep; damaging moves are undone).
* :func:`uniformized` slides boundary vertices toward the mean of their
  boundary neighbours where that does not grow the volume error, which evens
  out the surface triangles (and, on a convex surface, recovers volume).
* :func:`volume_error` estimates how far, and which way, the mesh volume is off;
  :class:`Volume` keeps the stage's account of it.
"""

from math import factorial
from typing import NamedTuple

import numpy as np

from ... import constraints, linalg
from ...simplices import boundary_facets, signed_volumes
from .smoothing import (
    VOLUME_TOL,
    admissible,
    on_surface,
    spent_error,
    star_values,
    volume_cost,
)
from .stars import Stars, independent, scores


def volume_error(points, cells, domain):
    """Estimated volume error ``V_mesh - V_exact`` (``> 0``: the mesh holds too much).

    A boundary facet ``F`` misses ``∫_F d ≈ (k+1)/(k+2)·|F|·d(centroid)`` of
    volume (``k = d - 1``; exact for a quadratic surface through its vertices).
    """
    bf = boundary_facets(cells)
    X = points[bf]
    E = X[:, 1:] - X[:, :1]
    k = E.shape[1]
    area = np.sqrt(np.abs(linalg.det(np.einsum("fik,fjk->fij", E, E)))) / factorial(k)
    return float((area * domain.distance(X.mean(axis=1))).sum() * (k + 1) / (k + 2))


class Volume(NamedTuple):
    """The sliver stage's volume bookkeeping.

    ``reference``: the volume whose error must not be exceeded; ``error``: the
    input's estimated error ``V - V_exact`` (:func:`volume_error`), at its
    volume ``start``.
    """

    reference: float
    error: float
    start: float

    def growth(self, points, cells):
        """How much the mesh's volume error exceeds the reference's (< 0: less),
        with the sign of the input's error."""
        return (float(signed_volumes(points, cells).sum()) - self.reference) * float(np.sign(self.error))

    def now(self, points, cells):
        """The estimated volume error ``V - V_exact`` of the mesh ``(points, cells)``."""
        return self.error + float(signed_volumes(points, cells).sum()) - self.start


def uniformized(points, cells, verts, *, domain, size, ratio, floor, rng, error, debt=0.0):
    """Slide boundary vertices toward the mean of their boundary neighbours.

    Each vertex takes the longest of the steps 1, 1/2, 1/4 toward that mean
    (projected onto the surface) that does not grow the volume error (``error``
    as in :func:`.smoothing.improve`), keeps the cells around it at or above
    ``min(their worst score, floor)`` and does not lower their mean radius
    ratio (evening out the surface for its own sake costs 0.001-0.005 of
    the mesh's mean q, measured). While the volume error exceeds the
    reference's by ``debt`` (earlier smoothing grew it), vertices with no such
    step may take the step that shrinks the error most even if the mean
    drops, until the debt is paid. Returns ``(points, moved, spent)`` like
    :func:`.smoothing.improve`, with ``spent <= 0`` up to round-off.
    """
    n, d = points.shape
    p = np.array(points, dtype=np.float64, copy=True)
    bf = boundary_facets(cells)
    a, b = np.nonzero(~np.eye(d, dtype=bool))
    src, dst = bf[:, a].ravel(), bf[:, b].ravel()
    count = np.maximum(np.bincount(src, minlength=n), 1)
    stars = Stars(cells, n)
    moved, spent = [], 0.0
    todo = np.unique(np.asarray(verts, dtype=np.int64))
    steps = np.array([0.0, 1.0, 0.5, 0.25])
    while len(todo):
        sel = independent(todo, stars, cells, rng)
        if len(sel) == 0:
            break
        x = p[sel]
        mean = np.stack([np.bincount(src, p[dst, k], n)[sel] for k in range(d)], 1)
        mean /= count[sel][:, None]
        h = size(x)
        everywhere = np.ones(len(sel), dtype=bool)
        normal = constraints.unit_gradient(domain, x)
        trial = on_surface(
            domain,
            x[:, None] + steps[None, :, None] * (mean - x)[:, None],
            everywhere,
            normal,
        )
        hard, _, vol, qm = star_values(p, cells, stars, sel, trial, ratio, mean_q=True)
        cost = volume_cost(vol - vol[:, :1], spent_error(error, spent))
        tol = VOLUME_TOL * h[:, None] ** d
        ok = admissible(domain, trial, everywhere, normal, h) & (cost <= tol)
        ok &= hard >= np.minimum(hard[:, :1], floor)
        ok[:, 0] = False
        kind = ok & (qm >= qm[:, :1])
        col = kind.argmax(axis=1)  # the longest admissible step
        rows = np.flatnonzero(kind.any(axis=1))
        if spent > -debt:
            col, rows = _repaying(ok & (cost < -tol), cost, col, rows, debt + spent)
        p[sel[rows]] = trial[rows, col[rows]]
        moved.append(sel[rows])
        spent += float(cost[rows, col[rows]].sum())
        todo = np.setdiff1d(todo, sel, assume_unique=True)
    return p, np.concatenate(moved) if moved else np.zeros(0, np.int64), spent


def _repaying(restore, cost, col, rows, debt):
    """Add to ``rows`` those with only error-shrinking steps, best first, until ``debt`` is repaid."""
    extra = np.setdiff1d(np.flatnonzero(restore.any(axis=1)), rows)
    best = np.where(restore, cost, np.inf).argmin(axis=1)
    extra = extra[np.argsort(cost[extra, best[extra]], kind="stable")]
    gain = -cost[extra, best[extra]]
    extra = extra[np.cumsum(gain) - gain < debt]
    col = col.copy()
    col[extra] = best[extra]
    return col, np.sort(np.concatenate([rows, extra]))


def relaxed(points, cells, movable, *, ratio, floor, domain, score=None, omega=0.5):
    """One Jacobi sweep of volume-weighted centroid smoothing of interior vertices.

    Every movable vertex steps ``omega`` of the way to the volume-weighted mean
    of the centroids of its cells. Moves are then undone, vertex by vertex,
    wherever a cell's score fell below ``min(old score, floor)`` or a vertex
    left the domain, until no such cell remains.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    movable : (n,) bool
        Interior vertices that may move.
    ratio, floor : float
        Score weight of large angles, and the score no cell may newly drop below.
    domain : Geometry
    score : (m,) float, optional
        The cells' current scores, if known.
    omega : float
        Relaxation factor.

    Returns
    -------
    points : (n, d) float
        A new array.
    score : (m,) float
        The cells' scores at the new points.
    """
    n, d = points.shape
    if score is None:
        score = scores(points, cells, ratio)
    vol = np.abs(linalg.det(points[cells[:, 1:]] - points[cells[:, :1]]))
    w = np.repeat(vol, d + 1)
    centre = np.repeat(points[cells].mean(axis=1), d + 1, axis=0)
    flat = cells.ravel()
    den = np.bincount(flat, w, n)
    goal = np.stack([np.bincount(flat, w * centre[:, k], n) for k in range(d)], axis=1)
    goal /= np.where(den > 0, den, 1.0)[:, None]
    new = points.copy()
    new[movable] += omega * (goal[movable] - points[movable])
    out = movable & (domain.distance(new) >= 0)
    new[out] = points[out]
    limit = np.minimum(score, floor)
    now = scores(new, cells, ratio)
    stars = Stars(cells, n)
    damaged = np.flatnonzero(now < limit)
    while len(damaged):
        back = np.unique(cells[damaged])
        new[back] = points[back]
        near = stars.cells_of(back)
        now[near] = scores(new, cells[near], ratio)
        damaged = near[now[near] < limit[near]]
    return new, now


RESTORE_STEPS = (0.1, 0.05, 0.025, 0.0125)  # times h, along the volume gradient
RESTORE_PROBE = 0.01  # times h: the finite-difference step


def restored(points, cells, verts, *, domain, size, ratio, floor, rng, error, debt):
    """Slide boundary vertices along the surface to win back ``debt`` of volume error.

    Each vertex of an independent set follows the gradient of the error
    shrinkage along its tangent plane (finite differences; every trial is
    projected onto the surface) and takes the step of ``RESTORE_STEPS`` that
    shrinks the error most while keeping the cells around it at or above
    ``min(their worst score, floor)`` and its normal; sets are drawn until
    the debt is repaid. For where evening out (:func:`uniformized`) cannot
    repay it. Returns ``(points, moved, spent)``, ``spent <= 0``.
    """
    n, d = points.shape
    p = np.array(points, dtype=np.float64, copy=True)
    stars = Stars(cells, n)
    moved, spent = [], 0.0
    todo = np.unique(np.asarray(verts, dtype=np.int64))
    while len(todo) and spent > -debt:
        sel = independent(todo, stars, cells, rng)
        if len(sel) == 0:
            break
        x, h = p[sel], size(p[sel])
        everywhere = np.ones(len(sel), dtype=bool)
        normal = constraints.unit_gradient(domain, x)
        U = constraints.tangent_frames(normal)  # (s, d - 1, d)
        err = spent_error(error, spent)
        probes = on_surface(
            domain, np.concatenate([x[:, None], x[:, None] + RESTORE_PROBE * h[:, None, None] * U], 1),
            everywhere, normal,
        )
        _, _, vol, _ = star_values(p, cells, stars, sel, probes, ratio)
        gain = -volume_cost(vol[:, 1:] - vol[:, :1], err) / (RESTORE_PROBE * h[:, None])
        g = np.einsum("sj,sjd->sd", gain, U)
        g /= np.maximum(np.sqrt((g**2).sum(axis=1)), 1e-300)[:, None]
        steps = np.asarray(RESTORE_STEPS)[None, :, None] * h[:, None, None]
        trial = on_surface(
            domain, np.concatenate([x[:, None], x[:, None] + steps * g[:, None]], 1), everywhere, normal
        )
        hard, _, vol, _ = star_values(p, cells, stars, sel, trial, ratio)
        cost = volume_cost(vol - vol[:, :1], err)
        ok = admissible(domain, trial, everywhere, normal, h) & (cost < -VOLUME_TOL * h[:, None] ** d)
        ok &= hard >= np.minimum(hard[:, :1], floor)
        ok[:, 0] = False
        none = np.zeros(0, dtype=np.int64)  # every row repays, best first, until the debt is paid
        col, rows = _repaying(ok, cost, np.zeros(len(sel), dtype=np.int64), none, debt + spent)
        p[sel[rows]] = trial[rows, col[rows]]
        moved.append(sel[rows])
        spent += float(cost[rows, col[rows]].sum())
        todo = np.setdiff1d(todo, sel, assume_unique=True)
    return p, np.concatenate(moved) if moved else np.zeros(0, np.int64), spent
