"""The DistMesh engine, for any dimension (Persson & Strang, SIAM Review 2004).

The mesh points are the joints of a truss of repulsive springs. Forward-Euler
steps move them toward force equilibrium; Delaunay retriangulation resets the
bars when the points have moved enough; points that leave the domain are
projected back onto its boundary. :func:`generate` is that loop, written as
the paper's numbered steps.
"""

import logging
import time
import warnings
from dataclasses import dataclass

import numpy as np

from . import delaunay, finish, flips2d, lattice, odt, triangles
from .errors import ConvergenceWarning, GeometryError, NdmeshError
from .geometry.base import Geometry
from .mesh import Mesh
from .simplices import edges, regular_volume, signed_volumes
from .sizing import as_size_function

log = logging.getLogger(__name__)

# The constants, each stated once (distmeshnd values unless noted).
# Retriangulate when a point moved more than TTOL·h since the last time. The
# paper uses 0.1; 0.3 (0.5 in 4-D) gives the same quality with a third of the
# Qhull calls, which dominate the run time. The first time after the start
# uses TTOL_FIRST: the lattice's own Delaunay is a spring equilibrium, and an
# early second retriangulation lets the points leave it.
TTOL = {2: 0.3, 3: 0.3, 4: 0.5}
TTOL_FIRST = 0.1
# Converged when every interior point moves less than DPTOL·h in a step of the
# paper's size 0.2; with a smaller step the bound shrinks in proportion, so the
# test measures the force, not the step (else small steps stop too early).
DPTOL = 1e-3
# Forward-Euler step: distmeshnd's 0.1 above 2-D; in 2-D 0.3 (distmesh2d has
# 0.2) is still stable and settles in two thirds of the iterations.
DELTAT = {2: 0.3, 3: 0.1, 4: 0.1}
GEPS = {2: 1e-3}  # "inside" tolerance, times h (0.1·h in n-D, 0.001·h in 2-D)
GEPS_ND = 0.1
MAX_ITER = {2: 1000, 3: 300, 4: 300}
# 2-D stops when the QUANTILE of the interior moves passes the DPTOL test:
# the largest moves are a few points gliding along lattice defects, which
# changes no angle; the angle polish after the loop settles the rest.
QUANTILE = 0.9
# 3-D and 4-D: after WARMUP iterations, measure the mean quality every CHECK
# iterations and stop after PLATEAU checks without a gain. 2-D keeps the paper's
# movement test: stopping on a plateau there leaves boundary triangles unsettled.
WARMUP, CHECK, PLATEAU = 30, 10, 3
GAIN = 1e-3  # the smallest mean-quality gain that counts as progress

def l0mult(d):
    """Factor by which bars are stretched so nearly all of them push: 1 + 0.4/2^(d-1)."""
    return 1 + 0.4 / 2 ** (d - 1)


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


def _check_domain(domain):
    if not isinstance(domain, Geometry):
        raise GeometryError(
            f"domain must be an ndmesh Geometry (e.g. ndmesh.Ball), got {type(domain).__name__}; "
            "wrap a plain function with ndmesh.Implicit(f, bbox)"
        )
    if domain.dim not in (2, 3, 4):
        raise GeometryError(f"ndmesh meshes 2-D, 3-D and 4-D domains, not {domain.dim}-D")
    probe = domain.bbox[0] + np.random.default_rng(0).random((64, domain.dim)) * np.ptp(
        domain.bbox, axis=0
    )
    domain(probe)  # raises on NaN or a wrong shape


def generate(
    domain,
    h,
    *,
    fixed_points=None,
    seed=0,
    max_iter=None,
    time_limit=None,
    callback=None,
    max_points=5_000_000,
    slivers=True,
    min_dihedral=None,
):
    """Mesh ``domain`` with simplices of edge length about ``h``.

    Parameters
    ----------
    domain : Geometry
        Signed distance function, negative inside (``ndmesh.Ball``, CSG, ...).
    h : float or callable
        Target edge length, or ``h(points (n, d)) -> (n,)`` absolute lengths.
    fixed_points : (k, d) float, optional
        Points that must appear in the mesh, in addition to the domain's corners.
    seed : int or numpy.random.Generator
        The only source of randomness; equal inputs give bit-identical meshes.
    max_iter : int, optional
        Force-iteration budget (default 1000 in 2-D, 300 above).
    time_limit : float, optional
        Wall-time budget in seconds. Hitting a budget is a ConvergenceWarning.
    callback : callable, optional
        Called with an :class:`IterationState` after each iteration; return
        True to stop early.
    max_points : int
        Guard on the size of the starting lattice.
    slivers : bool
        Run sliver removal (3-D, 4-D; preceded by ODT smoothing sweeps) / angle polish (2-D) after the loop.
    min_dihedral : float, optional
        Target minimum dihedral angle in degrees for sliver removal.

    Returns
    -------
    Mesh
        With ``info`` recording convergence, iterations, retriangulations,
        the final maximum move, a per-iteration history and stage timings.
        The first ``info["n_fixed"]`` points are the fixed ones: the domain's
        corners and feature samples, then ``fixed_points``. Of these, only the
        samples of a CSG crease move, sliding along it in sliver removal.

    Examples
    --------
    >>> import ndmesh
    >>> m = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.25)
    >>> bool((m.volumes() > 0).all())
    True
    """
    t_start = time.perf_counter()
    timings = dict.fromkeys(["lattice", "delaunay", "forces", "projection", "finish"], 0.0)
    _check_domain(domain)
    d = domain.dim
    size, h0, uniform = as_size_function(h, domain.bbox)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    geps = GEPS.get(d, GEPS_ND) * h0
    deltat, budget = DELTAT[d], MAX_ITER[d] if max_iter is None else int(max_iter)
    if budget < 1:
        raise NdmeshError(f"max_iter must be at least 1, got {max_iter}")

    # 1-2. Starting lattice, kept inside the domain and thinned by the size function.
    pfix = lattice.fixed_points(domain, size, fixed_points, geps)
    nfix = len(pfix)
    p = lattice.initial_points(domain, size, h0, uniform, pfix, geps, rng, max_points)
    timings["lattice"] = time.perf_counter() - t_start
    log.debug("lattice: %d points (%d fixed) in %.3fs", len(p), nfix, timings["lattice"])

    pold = np.full_like(p, np.inf)
    hp = size(p) if not uniform else None
    history, retri, converged, stopped, move = [], 0, False, False, np.inf
    best_q, stale = -np.inf, 0
    it = 0
    for it in range(1, budget + 1):
        # 3. Retriangulate when some point moved more than TTOL·h since the last time.
        tic = time.perf_counter()
        moved = np.sqrt(((p - pold) ** 2).sum(axis=1))
        retriangulated = (moved / (h0 if uniform else hp)).max() > (TTOL_FIRST if retri < 2 else TTOL[d])
        if retriangulated:
            pold = p.copy()
            # 2-D, after the TTOL_FIRST phase: repairing the last triangulation
            # by flips is cheaper than Qhull (None if it cannot be repaired).
            t = flips2d.retriangulated(p, t, domain.distance, geps) if d == 2 and retri >= 2 else None
            if t is None:
                t = delaunay.inside_simplices(p, domain.distance, geps, h=h0)
            # 4. The bars are the unique edges of the kept simplices.
            bars = edges(t)
            retri += 1
            if d == 2:  # points in a gap of the boundary sampling go onto it now
                gap = triangles.gap_apexes(p, t)
                gap[:nfix] = False
                if gap.any():
                    p = finish.project(domain, p, gap)
                    pold[gap] = p[gap]
        timings["delaunay"] += time.perf_counter() - tic

        # 5. Repulsive bar forces F = max(L0 - L, 0), with L0 scaled so that the
        #    bars' total d-volume matches the size function's: nearly all push.
        tic = time.perf_counter()
        barvec = np.take(p, bars[:, 0], axis=0) - np.take(p, bars[:, 1], axis=0)
        L = np.sqrt((barvec**2).sum(axis=1))
        hbars = h0 if uniform else size((p[bars[:, 0]] + p[bars[:, 1]]) / 2)
        hb_sum = len(L) * h0**d if uniform else (hbars**d).sum()
        L0 = hbars * l0mult(d) * ((L**d).sum() / hb_sum) ** (1 / d)
        F = np.maximum(L0 - L, 0)
        Fvec = (F / L)[:, None] * barvec
        Ftot = np.empty_like(p)
        for k in range(d):
            Ftot[:, k] = np.bincount(bars[:, 0], Fvec[:, k], len(p)) - np.bincount(
                bars[:, 1], Fvec[:, k], len(p)
            )
        Ftot[:nfix] = 0  # fixed points are pinned

        # 6. Forward-Euler step toward equilibrium.
        p += deltat * Ftot
        timings["forces"] += time.perf_counter() - tic

        # 7. Project the points that left the domain back onto its boundary.
        tic = time.perf_counter()
        dist = domain.distance(p)
        out = dist > 0
        if out.any():
            p = finish.project(domain, p, out)
        if not uniform:
            hp = size(p)
        timings["projection"] += time.perf_counter() - tic

        # 8. Termination: interior points have (nearly) stopped moving, or, in
        #    3-D and up where Delaunay flips keep the points jittering and the
        #    movement test is rarely met, the mean quality stopped improving.
        step = deltat * np.sqrt((Ftot**2).sum(axis=1)) / (h0 if uniform else hp)
        interior = dist < -geps
        if not interior.any():
            move = 0.0
        elif d == 2:
            move = float(np.quantile(step[interior], QUANTILE))
        else:
            move = float(step[interior].max())
        history.append((it, move, bool(retriangulated)))
        if callback is not None:
            state = IterationState(
                it, budget, move, len(p), len(t), retri, time.perf_counter() - t_start
            )
            if callback(state):
                stopped = True
                break
        if move < DPTOL * deltat / 0.2 and (d == 2 or it > WARMUP):
            converged = True
            break
        if d > 2 and it > WARMUP and it % CHECK == 0:
            q = _mean_quality(p, t)
            stale = 0 if q > best_q + GAIN else stale + 1
            best_q = max(best_q, q)
            if stale >= PLATEAU:
                converged = True
                break
        if time_limit is not None and time.perf_counter() - t_start > time_limit:
            break  # a budget: warned about below

    if not (converged or stopped):
        msg = f"DistMesh loop stopped after {it} iterations without converging (max move {move:.2e}·h)"
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        log.warning(msg)

    tic = time.perf_counter()
    points, cells, fixed = finish.finished(domain, p, t, nfix, geps, h0)
    timings["finish"] = time.perf_counter() - tic
    info = dict(
        converged=converged,
        stopped_by_callback=stopped,
        iterations=it,
        retriangulations=retri,
        max_move=move,
        history=history,
        timings=timings,
        h=h0 if uniform else "callable",
        seed=seed if isinstance(seed, int) else None,
        n_fixed=nfix,
    )
    if slivers and d == 2:
        tic = time.perf_counter()
        on = triangles.boundary_vertices(len(points), cells)
        points, cells, info["angles"] = triangles.angle_polish(
            points, cells, ~(fixed | on), slide=on & ~fixed,
            project=finish.onto(domain),
        )
        timings["angles"] = info["angles"]["seconds"] = time.perf_counter() - tic
    volume = None  # the volume error sliver removal must not exceed: the loop's
    if slivers and d in odt.ROUNDS:
        volume = float(signed_volumes(points, cells).sum())
        tic = time.perf_counter()
        points, cells, fixed = odt.rounds(domain, points, cells, fixed, size, geps, h0)
        info["n_fixed"] = int(fixed.sum())
        timings["odt"] = time.perf_counter() - tic
        rounds, sweeps, again = odt.ROUNDS[d]
        info["odt"] = {
            "rounds": rounds, "sweeps": rounds * sweeps, "retriangulated": again,
            "omega": odt.OMEGA, "seconds": timings["odt"],
        }
    mesh = Mesh(points, cells, info)
    if slivers and d > 2:
        from . import slivers as _slivers

        tic = time.perf_counter()
        mesh = _slivers.remove(mesh, domain, h=h, min_dihedral=min_dihedral, volume=volume)
        mesh.info["timings"]["slivers"] = time.perf_counter() - tic
    mesh.info["timings"]["total"] = time.perf_counter() - t_start
    for stage, sec in mesh.info["timings"].items():
        log.debug("stage %-10s %.3fs", stage, sec)
    return mesh


def _mean_quality(p, t):
    """Mean volume-length ratio of the cells: a cheap plateau signal."""
    d = p.shape[1]
    v = np.abs(signed_volumes(p, t))
    e = p[t[:, 1:]] - p[t[:, :1]]  # edges from vertex 0 only: a cheap length scale
    lrms = np.sqrt((e**2).sum(axis=2).mean(axis=1))
    return float(np.mean(v / (regular_volume(d) * lrms**d)))
