"""``generate``: the starting lattice, the DistMesh loop, the final triangulation, the stages.

The flow, each part in its own home:

1. :mod:`ndmesh.distmesh.lattice`: the paper's steps 1-2 (start points);
2. :mod:`ndmesh.distmesh.loop`: steps 3-8 (springs, retriangulation, projection);
3. :mod:`ndmesh.distmesh.final`: the final triangulation of the loop's points;
4. :mod:`ndmesh.improve`: the stages that ``settings.stages`` names;
5. :mod:`ndmesh.checks`: the validity gate;
6. the :class:`~ndmesh.mesh.Mesh`, with the record of the run in ``info`` and
   its named boundary groups (:mod:`ndmesh.tags`) in ``boundary_groups``.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from . import resolution
from .arguments import checked
from .checks import gate, validity
from .distmesh import final, lattice
from .distmesh.delaunay import no_cells
from .distmesh.loop import IterationState, loop
from .errors import ConvergenceWarning, GeometryError, NdmeshError
from .geometry.base import Geometry
from .improve import STAGES
from .improve.state import State
from .mesh import Mesh
from .settings import Settings
from .sizing import SizeFunction, as_size_function
from .tags import boundary_groups

log = logging.getLogger(__name__)

__all__ = ["IterationState", "generate"]


def _check_type(domain):
    if not isinstance(domain, Geometry):
        raise GeometryError(
            f"domain must be an ndmesh Geometry (e.g. ndmesh.Ball), got {type(domain).__name__}; "
            "wrap a plain function with ndmesh.Implicit(f, bbox)"
        )
    if domain.dim not in (2, 3, 4):
        raise GeometryError(f"ndmesh meshes 2-D, 3-D and 4-D domains, not {domain.dim}-D")


def _probe(domain):
    probe = domain.bbox[0] + np.random.default_rng(0).random((64, domain.dim)) * np.ptp(
        domain.bbox, axis=0
    )
    domain(probe)


def _settings(d, settings, max_iter, slivers, min_dihedral):
    s = Settings.for_dim(d) if settings is None else settings
    if not isinstance(s, Settings) or s.dim != d:
        raise NdmeshError(f"settings must be ndmesh.Settings.for_dim({d}) or a copy of it, got {s!r}")
    if max_iter is not None:
        s = s.replace(max_iter=int(max_iter))
    if s.max_iter < 1:
        raise NdmeshError(f"max_iter must be at least 1, got {max_iter}")
    if not slivers:
        s = s.replace(stages=())
    if min_dihedral is not None:
        s = s.replace(sliver_target=min_dihedral)
    unknown = [name for name in s.stages if name not in STAGES]
    if unknown:
        raise NdmeshError(f"unknown stages {unknown}; the stages are {sorted(STAGES)}")
    return s


def _stage_starter(stage_callback):
    """``started(name)``: logs the start of a stage and tells ``stage_callback``."""

    def started(name):
        log.info("stage: %s", name)
        if stage_callback is not None:
            stage_callback(name)

    return started


def generate(
    domain: Geometry,
    h: float | SizeFunction,
    *,
    fixed_points: ArrayLike | None = None,
    seed: int | np.random.Generator = 0,
    max_iter: int | None = None,
    time_limit: float | None = None,
    callback: Callable[[IterationState], bool | None] | None = None,
    stage_callback: Callable[[str], object] | None = None,
    max_points: int = 5_000_000,
    slivers: bool = True,
    min_dihedral: float | None = None,
    settings: Settings | None = None,
    strict: bool = True,
) -> Mesh:
    """Mesh ``domain`` with simplices of mesh size ``h``.

    Parameters
    ----------
    domain : Geometry
        Signed distance function, negative inside (``ndmesh.Ball``, CSG, ...).
    h : float or callable
        The mesh size: the spacing of the starting points (DistMesh's
        ``h0``), so edges come out about ``h`` long in 2-D, ``1.2·h`` in 3-D
        and ``1.4·h`` in 4-D; or ``h(points (n, d)) -> (n,)``, the local
        mesh size in the same sense (see ``docs/sizing.md``).
    fixed_points : (k, d) float, optional
        Points that must appear in the mesh, in addition to the domain's corners.
    seed : int or numpy.random.Generator
        The only source of randomness (the lattice's jitter, the random orders
        of sliver removal); equal inputs give bit-identical meshes.
    max_iter : int, optional
        Force-iteration budget (default ``settings.max_iter``: 1000 in 2-D, 300 above).
    time_limit : float, optional
        Wall-time budget in seconds for the loop and the improvement stages
        (the final triangulation and the checks always run). Hitting a
        budget is a ConvergenceWarning.
    callback : callable, optional
        Called with an :class:`IterationState` after each iteration; return
        True to stop early.
    stage_callback : callable, optional
        Called with the name of each stage as it starts, in order:
        ``"lattice"``, ``"loop"``, ``"final"`` (the final triangulation), the
        improvement stages that ``settings.stages`` names (``"polish2d"``;
        ``"odt"``, ``"slivers"``), ``"checks"``, ``"groups"``. Its return value
        is ignored. The ``ndmesh`` command draws its progress bar from this
        and ``callback``; each start is also logged (``logging.INFO``).
    max_points : int
        Guard on the size of the starting lattice.
    slivers : bool
        Run the improvement stages after the loop (3-D, 4-D: ODT smoothing
        sweeps and sliver removal; 2-D: the angle polish).
    min_dihedral : float, optional
        Target minimum dihedral angle in degrees for sliver removal.
    settings : Settings, optional
        The tuning knobs, for experts (default ``ndmesh.Settings.for_dim(d)``).
    strict : bool
        The result must pass the validity checks (:func:`ndmesh.checks.validity`:
        positively oriented cells, a closed manifold boundary, every vertex
        inside, the boundary vertices on the surface); else
        :class:`~ndmesh.errors.InvalidMeshError` says which failed and where.
        With ``strict=False`` the mesh is returned flagged instead, with an
        :class:`~ndmesh.errors.InvalidMeshWarning`.

    Returns
    -------
    Mesh
        With ``info`` recording convergence, iterations, retriangulations,
        the final maximum move, a per-iteration history and stage timings.
        The first ``info["n_fixed"]`` points are the fixed ones: the domain's
        corners and feature samples, then ``fixed_points``. Of these, only the
        samples of a CSG crease move, sliding along it in sliver removal.
        ``info["valid"]`` and ``info["checks"]`` (per check: ok, count and
        the first offenders) are always present; ``info["features"]`` counts
        the domain's features, their fixed points and those ``lost`` (not
        mesh vertices: the mesh misses those corners or edge samples).
        ``boundary_groups`` names the boundary facets by the domain's
        patches (:mod:`ndmesh.tags`; rename them with ``Geometry.named``).

    Raises
    ------
    InvalidMeshError
        With ``strict`` (the default), when the mesh fails a validity check.

    Examples
    --------
    >>> import ndmesh
    >>> m = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.25)
    >>> bool((m.volumes() > 0).all())
    True
    """
    t_start = time.perf_counter()
    timings = dict.fromkeys(["lattice", "delaunay", "forces", "projection", "finish"], 0.0)
    _check_type(domain)
    d = domain.dim
    a = checked(d, h, fixed_points=fixed_points, seed=seed, max_iter=max_iter, time_limit=time_limit,
                callback=callback, stage_callback=stage_callback, max_points=max_points,
                slivers=slivers, min_dihedral=min_dihedral, strict=strict)
    h, fixed_points, seed, time_limit, callback, strict = (
        a[k] for k in ("h", "fixed_points", "seed", "time_limit", "callback", "strict")
    )
    s = _settings(d, settings, a["max_iter"], a["slivers"], a["min_dihedral"])
    if not callable(h):  # refused before the domain builds anything (a surface's distance grid)
        lattice.checked_size(domain.bbox, float(h), a["max_points"])
    _probe(domain)  # raises on NaN or a wrong shape
    started = _stage_starter(a["stage_callback"])

    # 1-2. Starting lattice, kept inside the domain and thinned by the size function.
    started("lattice")
    requested, finer = h, None
    if not callable(h):  # features closer than h get a finer size there (ndmesh.resolution)
        finer = resolution.resolved(domain, float(h), s)
        h = h if finer is None else finer
    size, h0, uniform = as_size_function(h, domain, geps=s.geps)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    geps = s.geps * h0
    if callable(h):  # a number was checked above, before the probe
        lattice.checked_size(domain.bbox, h0, a["max_points"], size=size)  # before the features are sampled
    lattice.contained(domain, geps)
    pfix, labels, features = lattice.fixed_points(domain, size, fixed_points, geps)
    nfix = len(pfix)
    covered = domain.fixed_cover(size)
    p = lattice.initial_points(domain, size, h0, uniform, pfix, geps, rng, a["max_points"], covered)
    timings["lattice"] = time.perf_counter() - t_start
    log.debug("lattice: %d points (%d fixed) in %.3fs", len(p), nfix, timings["lattice"])

    # 3-8. The DistMesh loop.
    started("loop")
    run = loop(domain, size, h0, uniform, p, nfix, s, geps=geps, callback=callback,
               time_limit=time_limit, t_start=t_start, timings=timings, covered=covered)
    if not (run.converged or run.stopped):
        msg = (f"DistMesh loop stopped after {run.iterations} iterations without converging "
               f"(max move {run.max_move:.2e}·h)")
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        log.warning(msg)

    # The final triangulation.
    started("final")
    tic = time.perf_counter()
    points, cells, labels = final.finished(domain, run.points, run.cells, labels, geps, h0,
                                           backend=s.delaunay_backend)
    if len(cells) == 0:
        raise no_cells(h0)
    timings["finish"] = time.perf_counter() - tic
    info = dict(
        converged=run.converged,
        stopped_by_callback=run.stopped,
        iterations=run.iterations,
        retriangulations=run.retriangulations,
        max_move=run.max_move,
        history=run.history,
        timings=timings,
        h=requested if not callable(requested) else "callable",
        seed=seed if isinstance(seed, int) else None,
        n_fixed=len(labels),
    )
    if finer is not None:
        info["resolution"] = {"points": len(finer.sizes), "h_min": float(finer.sizes.min())}
    if isinstance(getattr(domain, "report", None), dict):  # a Surface: what its checks found
        info["surface"] = domain.report

    # The improvement stages.
    deadline = None if time_limit is None else t_start + time_limit
    stage_seed = seed if isinstance(seed, (int, np.integer)) else int(rng.integers(2**32))
    state = State(points, cells, labels, features, None, info, seed=stage_seed, deadline=deadline,
                  size=size, h0=h0)
    for name in s.stages:
        started(name)
        state = STAGES[name](state, domain, h, s)
    if state.out_of_time():
        msg = f"time_limit of {time_limit:g} s reached: the improvement stages were cut short"
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        log.warning(msg)
    if len(state.cells) == 0:
        raise no_cells(h0)

    # Feature points no cell uses any more (dropped by the final triangulation or
    # freed by peeling): the mesh misses those corners and edge samples.
    lost = nfix - len(state.labels)
    state.info["features"] = {
        "count": len(features), "fixed_points": nfix, "lost": lost,
        "by_dim": {dim: sum(len(f.points) for f in features if f.dim == dim)
                   for dim in sorted({int(f.dim) for f in features})},
    }
    if lost:
        log.warning("%d of %d feature points are not mesh vertices (dropped by the final "
                    "triangulation or sliver removal)", lost, nfix)

    # The validity gate.
    started("checks")
    tic = time.perf_counter()
    if finer is not None:  # a resolved size that fails a check: the uniform h, once more
        checks = validity(state.points, state.cells, domain, h=h)
        if not checks.valid:
            log.warning("the mesh at the size that resolves close features failed %s; "
                        "meshing again at the uniform h = %g", ", ".join(c.name for c in checks.ran() if not c.ok),
                        requested)
            left = None if time_limit is None else max(time_limit - (time.perf_counter() - t_start), 1e-3)
            return generate(domain, requested, fixed_points=fixed_points, seed=seed, max_iter=max_iter,
                            time_limit=left, callback=callback, stage_callback=stage_callback,
                            max_points=max_points, slivers=slivers, min_dihedral=min_dihedral,
                            settings=s.replace(resolve_ratio=None), strict=strict)
    else:
        checks = gate(state.points, state.cells, domain, h=h, strict=strict)
    timings["checks"] = time.perf_counter() - tic
    mesh = Mesh(state.points, state.cells, {**state.info, "valid": checks.valid, "checks": checks.as_dict()})

    # The named boundary groups, from the domain's patches (ndmesh.tags).
    started("groups")
    tic = time.perf_counter()
    mesh = mesh.with_boundary_groups(boundary_groups(mesh, domain))
    mesh.info["timings"]["groups"] = time.perf_counter() - tic
    mesh.info["timings"]["total"] = time.perf_counter() - t_start
    for stage, sec in mesh.info["timings"].items():
        log.debug("stage %-10s %.3fs", stage, sec)
    return mesh
