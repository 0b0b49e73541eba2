"""Steps 3-8 of Persson & Strang (SIAM Review 2004): the DistMesh loop.

The mesh points are the joints of a truss of repulsive springs. Forward-Euler
steps move them toward force equilibrium; Delaunay retriangulation resets the
bars when the points have moved enough; points that leave the domain are
projected back onto its boundary. :func:`loop` is that loop, written as the
paper's numbered steps; every knob comes from a :class:`~ndmesh.settings.Settings`.
"""

import time
from dataclasses import dataclass

import numpy as np

from ..constraints import CROWD
from ..geometry.points import kd_tree
from ..simplices import edges, regular_volume, signed_volumes
from . import delaunay, flips2d
from .final import project


@dataclass(frozen=True)
class IterationState:
    """What the optional callback sees after each force iteration."""

    iteration: int
    max_iter: int
    max_move: float
    n_points: int
    n_cells: int
    retriangulations: int
    elapsed: float


@dataclass
class LoopResult:
    """What the loop hands to the final triangulation, and its record."""

    points: np.ndarray  # (n, d) float
    cells: np.ndarray  # (m, d + 1) int: the last triangulation
    converged: bool
    stopped: bool  # by the callback
    iterations: int
    retriangulations: int
    max_move: float
    history: list  # (iteration, max move, retriangulated) per iteration


def l0mult(d):
    """Factor by which bars are stretched so nearly all of them push: 1 + 0.4/2^(d-1).

    The paper's ``Fscale`` (1.2 in 2-D, distmeshnd's ``L0mult`` = 1 + 0.4/2^(d-1)).
    """
    return 1 + 0.4 / 2 ** (d - 1)


def bar_forces(p, bars, size, h0, uniform):
    """Step 5: the repulsive bar forces summed at the points, ``(n, d)``.

    ``F = max(L0 - L, 0)`` along each bar, with the rest lengths ``L0`` the
    size function's, scaled so that the bars' total d-volume matches theirs:
    nearly all bars push. A bar of length 0 (a point projected onto another
    one, e.g. a free point onto a fixed concave corner, between two
    retriangulations) has no direction and pushes nothing; the next
    retriangulation removes the crowding point.
    """
    n, d = p.shape
    barvec = np.take(p, bars[:, 0], axis=0) - np.take(p, bars[:, 1], axis=0)
    L = np.sqrt((barvec**2).sum(axis=1))
    hbars = h0 if uniform else size((p[bars[:, 0]] + p[bars[:, 1]]) / 2)
    hb_sum = len(L) * h0**d if uniform else (hbars**d).sum()
    L0 = hbars * l0mult(d) * ((L**d).sum() / hb_sum) ** (1 / d)
    F = np.maximum(L0 - L, 0)
    Fvec = np.divide(F, L, out=np.zeros_like(L), where=L > 0)[:, None] * barvec
    Ftot = np.empty_like(p)
    for k in range(d):
        Ftot[:, k] = np.bincount(bars[:, 0], Fvec[:, k], n) - np.bincount(bars[:, 1], Fvec[:, k], n)
    return Ftot


def loop(domain, size, h0, uniform, p, nfix, s, *, geps, callback=None, time_limit=None,
         t_start=None, timings=None, covered=None):
    """Steps 3-8 from the starting points ``p (n, d)``; the first ``nfix`` are fixed.

    ``size`` is the size function (``h0`` its smallest value, ``uniform`` if
    constant), ``s`` the :class:`~ndmesh.settings.Settings`. ``timings``
    (a dict) receives the seconds of the ``delaunay``, ``forces`` and
    ``projection`` steps. A free point that comes within ``CROWD``·h of a
    fixed point, or into the region ``covered(p (n, d)) -> (n,) bool`` marks
    (where the fixed points alone make the mesh), goes. Returns a
    :class:`LoopResult`.
    """
    d = p.shape[1]
    t_start = time.perf_counter() if t_start is None else t_start
    timings = {} if timings is None else timings
    for key in ("delaunay", "forces", "projection"):
        timings.setdefault(key, 0.0)
    pold = np.full_like(p, np.inf)
    hp = size(p) if not uniform else None
    # the inside tolerance is geps times the local size (geps is given at h0, the smallest)
    keep_geps = geps if uniform else (lambda x: geps * size(x) / h0)
    history, retri, converged, stopped, move = [], 0, False, False, np.inf
    best_q, stale, t = -np.inf, 0, None
    it = 0
    for it in range(1, s.max_iter + 1):
        # 3. Retriangulate when some point moved more than ttol·h since the last time.
        tic = time.perf_counter()
        moved = np.sqrt(((p - pold) ** 2).sum(axis=1))
        retriangulated = (moved / (h0 if uniform else hp)).max() > s.ttol_at(retri)
        if retriangulated:
            crowd = crowding(p, nfix, CROWD * (h0 if uniform else hp)) if nfix else None
            if crowd is not None and covered is not None:
                crowd[nfix:] |= covered(p[nfix:])
            if crowd is not None and crowd.any():  # a free point on top of a fixed one goes
                p, hp = p[~crowd], None if uniform else hp[~crowd]
                t = None  # its indices are stale: Qhull below
            pold = p.copy()
            # 2-D, after the first phase: repairing the last triangulation by
            # flips is cheaper than Qhull (None if it cannot be repaired).
            t = flips2d.retriangulated(p, t, domain.distance, geps) if d == 2 and retri >= 2 and t is not None else None
            if t is None:
                t = delaunay.inside_simplices(p, domain.distance, keep_geps, h=h0, backend=s.delaunay_backend)
            if len(t) == 0:  # no cell inside: no bars, nothing to move
                raise delaunay.no_cells(h0)
            # 4. The bars are the unique edges of the kept simplices.
            bars = edges(t)
            retri += 1
            if d == 2:  # points in a gap of the boundary sampling go onto it now
                gap = flips2d.gap_apexes(p, t)
                gap[:nfix] = False
                if gap.any():
                    p = project(domain, p, gap)
                    pold[gap] = p[gap]
        timings["delaunay"] += time.perf_counter() - tic

        # 5. Repulsive bar forces; fixed points are pinned.
        tic = time.perf_counter()
        Ftot = bar_forces(p, bars, size, h0, uniform)
        Ftot[:nfix] = 0

        # 6. Forward-Euler step toward equilibrium.
        before = p.copy()
        p += s.deltat * Ftot
        timings["forces"] += time.perf_counter() - tic

        # 7. Project the points that left the domain back onto its boundary.
        tic = time.perf_counter()
        dist = domain(p)  # the checked call: a NaN anywhere is an error
        out = dist > 0
        if out.any():
            p = project(domain, p, out)
        if not uniform:
            hp = size(p)
        timings["projection"] += time.perf_counter() - tic

        # 8. Termination: interior points have (nearly) stopped moving, or, in
        #    3-D and up where Delaunay flips keep the points jittering and the
        #    movement test is rarely met, the mean quality stopped improving.
        scale = h0 if uniform else hp
        step = s.deltat * np.sqrt((Ftot**2).sum(axis=1)) / scale
        interior = dist < -(geps if uniform else geps * hp / h0)
        move = _move(step[interior], s.quantile)
        if s.boundary_settles:
            # The boundary points' own moves, along the boundary after the
            # projection: the interior can rest while they still glide.
            glide = np.sqrt(((p - before) ** 2).sum(axis=1)) / scale
            on = ~interior
            on[:nfix] = False
            move = max(move, _move(glide[on], s.quantile))
        history.append((it, move, bool(retriangulated)))
        if callback is not None:
            state = IterationState(it, s.max_iter, move, len(p), len(t), retri, time.perf_counter() - t_start)
            if callback(state):
                stopped = True
                break
        if move < s.dptol * s.deltat / 0.2 and it > s.warmup:
            converged = True
            break
        if s.check and it > s.warmup and it % s.check == 0:
            q = mean_quality(p, t)
            stale = 0 if q > best_q + s.plateau_gain else stale + 1
            best_q = max(best_q, q)
            if stale >= s.plateau:
                converged = True
                break
        if time_limit is not None and time.perf_counter() - t_start > time_limit:
            break  # a budget: the caller warns
    return LoopResult(p, t, converged, stopped, it, retri, move, history)


def crowding(p, nfix, r):
    """``(n,) bool``: the free points closer than ``r`` (a number or ``(n,)``) to a fixed point.

    A free point pushed out at a fixed corner comes back onto the boundary
    next to it (or onto it: the projection maps the region outside a box's
    edge onto the edge); the triangulation then drops the cells at the
    corner, and the corner is lost.
    """
    out = np.zeros(len(p), dtype=bool)
    dist = kd_tree(p[:nfix]).query(p[nfix:])[0]
    out[nfix:] = dist < (r if np.ndim(r) == 0 else r[nfix:])
    return out


def _move(step, quantile):
    """The movement measure of ``step (k,)``: its ``quantile``, or its largest value if None."""
    if len(step) == 0:
        return 0.0
    return float(step.max() if quantile is None else np.quantile(step, quantile))


def mean_quality(p, t):
    """Mean volume-length ratio of the cells: a cheap plateau signal."""
    d = p.shape[1]
    v = np.abs(signed_volumes(p, t))
    e = p[t[:, 1:]] - p[t[:, :1]]  # edges from vertex 0 only: a cheap length scale
    lrms = np.sqrt((e**2).sum(axis=2).mean(axis=1))
    return float(np.mean(v / (regular_volume(d) * lrms**d)))
