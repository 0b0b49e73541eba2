"""Sliver removal for 3-D and 4-D meshes.

:func:`remove` takes any valid simplex mesh of a domain and raises its worst
dihedral angles with local, quality-guarded operations, vectorised over the
neighbourhood of the bad cells:

1. *peel* flat cells lying on the surface (all vertices on the boundary);
2. *relax* interior vertices toward the volume-weighted centroid of their
   cells and *even out* the boundary vertices (:mod:`.relaxation`);
3. *fix*, until every cell reaches the target or nothing improves: flip
   (bistellar flips and face removal, :mod:`.flips`), peel, and smooth the
   vertices of bad cells (:mod:`.smoothing`), boundary vertices sliding on
   the surface; when that stalls, *collapse* edges of the worst cells
   (:mod:`.collapse`) and fix a few passes more;
4. *polish* the mean: flips and smoothing around poor cells that raise the
   mean radius ratio and never push a cell below the target.

What each vertex may do is its :class:`~ndmesh.constraints.Constraint`. Every operation is accepted only if it raises the worst score of
the cells it touches (or, when polishing, their mean quality without lowering
that worst score below the target), so the mesh never gets worse. The score of a
cell is its smallest dihedral angle, large angles counting as
``RATIO · (180° − θ)``. Boundary moves may not grow the volume error.
"""

import logging
import time

import numpy as np

from ... import constraints, quality
from ...errors import NdmeshError
from ...geometry.base import Geometry
from ...mesh import Mesh
from ...settings import Settings
from ...simplices import compacted, signed_volumes
from ...sizing import as_size_function
from . import collapse, flips, relaxation, smoothing, surface
from .stars import rescored

log = logging.getLogger(__name__)

RATIO = 25.0 / 30.0  # a dihedral angle θ > 90° scores RATIO·(180° − θ): 150° ≙ 25°


__all__ = ["RATIO", "remove"]


def _checked(mesh, domain, min_dihedral, settings):
    if not isinstance(mesh, Mesh) or not isinstance(domain, Geometry):
        raise NdmeshError(
            "remove(mesh, domain, h=...) needs an ndmesh Mesh and Geometry"
        )
    d = mesh.dim
    if d not in (3, 4) or domain.dim != d:
        raise NdmeshError(
            "sliver removal works on 3-D and 4-D meshes of a domain of the same "
            f"dimension, got a {d}-D mesh and a {domain.dim}-D domain"
        )
    if settings is not None and settings.dim != d:
        raise NdmeshError(f"settings are for {settings.dim}-D meshes, the mesh is {d}-D")
    cfg = Settings.for_dim(d) if settings is None else settings
    target = float(cfg.sliver_target if min_dihedral is None else min_dihedral)
    if not 0 < target < 70:
        raise NdmeshError(
            f"min_dihedral must be between 0 and 70 degrees, got {min_dihedral}"
        )
    if len(mesh.cells) == 0 or (mesh.volumes() <= 0).any():
        raise NdmeshError(
            "sliver removal needs a non-empty mesh of positively oriented cells "
            "(reorder them with ndmesh.simplices.oriented)"
        )
    return target, cfg


def remove(
    mesh,
    domain,
    *,
    h,
    min_dihedral=None,
    max_passes=None,
    polish=None,
    seed=0,
    volume=None,
    settings=None,
    deadline=None,
    sliders=None,
    along=None,
):
    """Raise the worst dihedral angles of ``mesh``; returns a new Mesh.

    Parameters
    ----------
    mesh : Mesh
        A 3-D or 4-D mesh of ``domain`` with positively oriented cells and its
        boundary vertices on the surface. Its first ``mesh.info["n_fixed"]``
        points (0 if absent) never move, except those that sample the
        domain's CSG crease (``domain.crease_samples(h)``): they slide along it.
    domain : Geometry
        The signed distance function the mesh was made from.
    h : float or callable
        The mesh size (as in :func:`ndmesh.generate`), or ``h(points) -> (n,)``.
    min_dihedral : float, optional
        Target score in degrees (default ``settings.sliver_target``): fixing stops when
        every cell's smallest dihedral angle, and ``RATIO`` times ``180° −``
        its largest, reach it, or when no operation helps any more.
    max_passes : int, optional
        Budget of fix passes (flip, peel, smooth), default
        ``settings.max_passes``; each round of edge collapses (at most
        ``settings.collapse_rounds``) allows ``settings.collapse_passes`` more.
    polish : int, optional
        Mean-quality sweeps afterwards, default ``settings.polish_sweeps``:
        flips and smoothing around cells with radius ratio below
        ``settings.polish_q``; they never push a cell below the target.
    seed : int
        Seed of the random order in which independent vertex sets are drawn.
    volume : float, optional
        Volume of the mesh whose volume error must not be exceeded (default:
        the input's). ``generate`` passes the volume from before its 4-D ODT
        sweeps; boundary moves then first win back what those sweeps lost.
    settings : Settings, optional
        The knobs (default ``Settings.for_dim(mesh.dim)``).
    deadline : float, optional
        A ``time.perf_counter()`` value: no fix pass or polish sweep starts
        after it (``info["slivers"]["out_of_time"]`` says whether it cut the
        stage short).
    sliders : (n,) bool, optional
        The fixed points that sample a CSG crease (default: those equal to
        the crease samples of ``domain.features(h)``).
    along : (n,) bool, optional
        The fixed points that sample a sharp curve: they move along it where
        it is straight (``Settings.slide_edges``); none by default.

    Returns
    -------
    Mesh
        Points (some moved), cells changed by flips and peeling, unused points
        dropped (the fixed points stay first, in order); ``info`` is the
        input's plus ``info["slivers"]``: the target, the worst angles before
        and after, the cells still below the target, the counts of passes,
        flips, peeled cells, edge collapses and vertex moves, the volume
        change and the time. If the input had ``boundary_groups``, the
        result's are found again from ``domain`` (:mod:`ndmesh.tags`).

    Examples
    --------
    >>> import ndmesh
    >>> ball = ndmesh.Ball([0, 0, 0], 1.0)
    >>> raw = ndmesh.generate(ball, 0.3, slivers=False)
    >>> mesh = remove(raw, ball, h=0.3)
    >>> mesh.info["slivers"]["min_dihedral_after"] >= 30
    True
    """
    args = (min_dihedral, max_passes, polish, seed, volume, settings, deadline, sliders, along)
    return _removed(mesh, domain, h, *args)[0]


def _removed(mesh, domain, h, min_dihedral, max_passes, polish, seed, volume, settings, deadline, sliders,
             along=None):
    """:func:`remove`, and ``(n_fixed,) bool``: the fixed points still in the mesh."""
    tic = time.perf_counter()
    target, cfg = _checked(mesh, domain, min_dihedral, settings)
    max_passes = cfg.max_passes if max_passes is None else max_passes
    size = as_size_function(h, domain, geps=cfg.geps)[0]
    p = np.array(mesh.points, dtype=np.float64)
    t = np.array(mesh.cells, dtype=np.int64)
    n_fixed = int(mesh.info.get("n_fixed", 0))
    pinned = np.zeros(len(p), dtype=bool)  # the loop's fixed points: features for peeling
    pinned[:n_fixed] = True
    lo, hi = quality.min_max_dihedral(p, t)
    before = float(lo.min()), float(hi.max())
    s = np.minimum(lo, RATIO * (180.0 - hi))  # == scores(p, t, RATIO)
    volume0 = float(signed_volumes(p, t).sum()) if volume is None else float(volume)
    # What each vertex may do. Samples of a CSG crease, fixed in the loop, slide
    # along it here. Every smooth-spot vertex slides, also where the facet test
    # (``untilted``) would keep it still: here every trial must stay on the
    # surface with its normal and within the volume budget, and the tilted facet
    # is often the sliver itself (4-D box minus ball, h=0.25: 2.3° -> 15.0°).
    sliders = constraints.crease_sliders(p, n_fixed, domain, h, size, candidates=sliders)
    c = constraints.classified(p, t, domain, pinned, size, sliders=sliders, along=along)
    boundary, smooth, flat = c.boundary, c.smooth, c.flat
    interior, slide = c.of(constraints.FREE), c.of(constraints.SLIDE)
    ctx = {
        "domain": domain,
        "size": size,
        "ratio": RATIO,
        "rng": np.random.default_rng(seed),
    }
    error0 = relaxation.volume_error(p, t, domain)
    vol = relaxation.Volume(volume0, error0, float(signed_volumes(p, t).sum()))
    stats = {"passes": 0, "flips": 0, "peeled": 0, "collapses": 0, "moves": 0}

    clock = {"setup": time.perf_counter() - tic}
    lap = time.perf_counter()
    floor = max(target, float(s.min()))  # relaxation never pushes a cell below this
    chord = surface.feature_chords(domain, h, size, crease=sliders) if p.shape[1] == 3 else None
    t, s, stats["peeled"] = surface.peel(p, t, s, target, smooth, domain, pinned, chord=chord)
    for _ in range(cfg.relax_sweeps):
        p, s = relaxation.relaxed(
            p, t, interior, ratio=RATIO, floor=floor, domain=domain, score=s
        )
    debt = max(0.0, vol.growth(p, t))
    p, moved, _ = relaxation.uniformized(
        p, t, np.flatnonzero(slide), floor=floor, debt=debt, error=vol.now(p, t), **ctx
    )
    s = rescored(p, t, s, moved, RATIO)
    stats["moves"] += len(moved)
    clock["relax"], lap = time.perf_counter() - lap, time.perf_counter()
    free = slide | interior | flat.mask
    masks = (free, smooth, boundary, pinned, slide, chord)
    late = (lambda: False) if deadline is None else (lambda: time.perf_counter() > deadline)
    p, t, s = _fix(p, t, s, target, masks, flat, vol, ctx, stats, max_passes, cfg, late)
    slide &= np.bincount(t.ravel(), minlength=len(p)) > 0  # collapses drop vertices
    clock["fix"], lap = time.perf_counter() - lap, time.perf_counter()
    for _ in range(cfg.polish_sweeps if polish is None else polish):
        if late():
            break
        p, t, s = _polish(p, t, s, target, free, boundary, flat, vol.now(p, t), ctx, stats, cfg)
    clock["polish"] = time.perf_counter() - lap
    p, s = _repaid(p, t, s, target, slide, vol, ctx, stats)

    stats["volume_change"] = float(signed_volumes(p, t).sum()) - volume0
    kept = (np.bincount(t.ravel(), minlength=len(p)) > 0)[:n_fixed]  # peeling can free a fixed point
    p, t = compacted(p, t)
    lo, hi = quality.min_max_dihedral(p, t)
    report = {
        "target": target,
        "min_dihedral_before": before[0],
        "max_dihedral_before": before[1],
        "min_dihedral_after": float(lo.min()),
        "max_dihedral_after": float(hi.max()),
        "below_target": int((np.minimum(lo, RATIO * (180.0 - hi)) < target).sum()),
        "out_of_time": late(),
        **stats,
        "seconds": time.perf_counter() - tic,
        "phase_seconds": clock,
        "fixed_dropped": int((~kept).sum()),
    }
    log.info("slivers: %s", report)
    if report["below_target"]:  # said, not only recorded
        log.warning("sliver removal left %d cells below its %g° aim, the worst %.1f° at %s", report["below_target"],
                    target, lo.min(), np.round(p[t[np.argmin(lo)]].mean(axis=0), 6).tolist())
    out = Mesh(p, t, {**mesh.info, "n_fixed": int(kept.sum()), "slivers": report})
    if mesh.boundary_groups:  # the facets changed: name them again from the domain
        from ...tags import boundary_groups
        out = out.with_boundary_groups(boundary_groups(out, domain))
    return out, kept


def _fix(p, t, s, target, masks, flat, vol, ctx, stats, max_passes, cfg, late):
    """Flip, peel and smooth around the cells below ``target`` until none is left or nothing helps;
    when stuck, win back volume for the boundary moves (once), then collapse edges.

    ``masks`` are the ``(n,)`` bool masks ``(free, smooth, boundary, pinned, slide)``
    of the points and the peeling's ``chord`` test (:func:`.surface.feature_chords`)
    (``smooth``: boundary vertices in smooth spots, which peeling
    may free; ``pinned``: the loop's fixed points, the sliding crease samples
    among them, which peeling and collapses treat as features; ``slide``: those
    that slide); ``flat`` is the
    :class:`.surface.Frames` of constrained vertices; ``vol`` the :class:`.relaxation.Volume`;
    ``cfg`` the :class:`~ndmesh.settings.Settings`; no pass starts once ``late()``.
    """
    free, smooth, boundary, pinned, slide, chord = masks
    best, stall, passes, rounds, saves = (-np.inf, -np.inf), 0, 0, cfg.collapse_rounds, cfg.save_rounds
    while True:
        bad = s < target
        if not bad.any() or late():
            break
        progress = _progress(s, target)
        log.debug("fix pass %d: worst score %.2f°, %d cells below %.1f°", passes, progress[0], -progress[1], target)
        stall = 0 if progress > best else stall + 1
        best = max(best, progress)
        if stall >= cfg.stall or passes >= max_passes:
            # Stuck. Boundary moves may spend only what the volume error is below
            # the reference's, and in 4-D the ODT sliding's debt is often unpaid
            # yet: first repay it, and cfg.save of the error more, for them to spend.
            n_col = 0
            if saves and vol.error:
                saves, grown = saves - 1, vol.growth(p, t)
                p, s = _repaid(p, t, s, target, slide, vol, ctx, stats, margin=cfg.save * abs(vol.error))
                if vol.growth(p, t) < grown:
                    stall, best = 0, _progress(s, target)
                    max_passes = max(max_passes, passes + cfg.collapse_passes)
                    continue
            # Then merge a free vertex of a very bad cell into a neighbour, and go on.
            if rounds:
                rounds -= 1
                p, t, s, n_col = _collapse(p, t, s, target, masks, flat, vol, ctx, stats, cfg)
            if n_col == 0:
                break
            stats["collapses"] += n_col
            bad = s < target
            stall, best = 0, _progress(s, target)
            max_passes = max(max_passes, passes + cfg.collapse_passes)
        passes += 1
        stats["passes"] += 1
        t, s, n_flip = flips.flipped(p, t, s, bad, ratio=RATIO, max_ring=cfg.max_ring)
        stats["flips"] += n_flip
        t, s, n_peel = surface.peel(p, t, s, target, smooth, ctx["domain"], pinned, chord=chord)
        stats["peeled"] += n_peel
        verts = np.unique(t[s < target])
        p, moved, _ = smoothing.improve(
            p, t, verts[free[verts]], boundary=boundary, budget=-vol.growth(p, t),
            target=target, flat=flat, error=vol.now(p, t), **ctx,
        )
        s = rescored(p, t, s, moved, RATIO)
        stats["moves"] += len(moved)
    return p, t, s


def _progress(s, target):
    """What a fix pass compares: the worst score, then (negated) the count below ``target``."""
    return float(s.min()), -int((s < target).sum())


def _collapse(p, t, s, target, masks, flat, vol, ctx, stats, cfg):
    """Edge collapses around cells below ``cfg.collapse_below · target``, their volume repaid.

    Boundary collapses shrink the surface's chordal approximation where it is
    curved; surface evening in debt-repaying mode then wins the volume back.
    If it cannot, the volume error would grow: the round is undone.
    Returns ``(p, t, s, count)``.
    """
    _, _, boundary, pinned, slide, _ = masks
    before = vol.growth(p, t)
    t2, s2, n = collapse.collapsed(
        p, t, s, s < cfg.collapse_below * target, movable=~pinned & ~flat.crease,
        boundary=boundary, domain=ctx["domain"], size=ctx["size"], ratio=RATIO,
        error=vol.now(p, t), budget=np.inf,
    )
    if n == 0:
        return p, t, s, 0
    used = np.bincount(t2.ravel(), minlength=len(p)) > 0
    evened = {"moves": 0}
    p2, s2 = _repaid(p, t2, s2, target, slide & used, vol, ctx, evened)
    if vol.growth(p2, t2) > max(before, 0.0):
        return p, t, s, 0
    stats["moves"] += evened["moves"]
    return p2, t2, s2, n


def _polish(p, t, s, target, free, boundary, flat, error, ctx, stats, cfg):
    """Flips and smoothing that raise the mean radius ratio around poor cells, keeping the floor."""
    floor = max(target, float(s.min()))
    q = quality.radius_ratio(p, t)
    bar = cfg.polish_q
    low = q < bar
    judge = flips.mean_judge(s, q, RATIO, floor)
    t, s, n_flip = flips.flipped(p, t, s, low, ratio=RATIO, judge=judge, max_ring=cfg.max_ring)
    stats["flips"] += n_flip
    if n_flip:
        low = quality.radius_ratio(p, t) < bar
    verts = np.unique(t[low])
    p, moved, _ = smoothing.polished(
        p, t, verts[free[verts]], boundary=boundary, floor=floor, flat=flat, error=error, **ctx
    )
    s = rescored(p, t, s, moved, RATIO)
    stats["moves"] += len(moved)
    return p, t, s


def _repaid(p, t, s, target, slide, vol, ctx, stats, sweeps=3, margin=0.0):
    """Win back volume error that the stage (or the ODT sweeps before it) added, if any,
    and ``margin`` more.

    Peeling and the 4-D ODT sliding can leave the volume error above the
    reference's; surface evening in debt-repaying mode then moves sliding
    vertices in error-shrinking steps; the worst score does not drop.
    """
    for _ in range(sweeps):
        debt = vol.growth(p, t) + margin
        if debt <= 0:
            break
        floor = max(target, float(s.min()))  # no cell falls below the worst, nor the target
        p, moved, spent = relaxation.uniformized(
            p, t, np.flatnonzero(slide), floor=floor, debt=debt, error=vol.now(p, t), **ctx
        )
        if spent > -debt:  # evening out could not repay it all: follow the volume gradient
            p, more, _ = relaxation.restored(
                p, t, np.flatnonzero(slide), floor=floor, debt=debt + spent,
                error=vol.now(p, t), **ctx,
            )
            moved = np.concatenate([moved, more])
        s = rescored(p, t, s, moved, RATIO)
        stats["moves"] += len(moved)
        if len(moved) == 0:
            break
    return p, s


def stage(state, domain, h, settings):
    """The improvement stage: :func:`remove`, keeping the volume error of ``state.volume``."""
    tic = time.perf_counter()
    mesh = Mesh(state.points, state.cells, state.info)
    along = state.on_edges() if settings.slide_edges else None
    mesh, kept = _removed(mesh, domain, h, None, None, None, seed=state.seed, volume=state.volume,
                          settings=settings, deadline=state.deadline, sliders=state.sliders(), along=along)
    mesh.info["timings"]["slivers"] = time.perf_counter() - tic
    return state.replace(points=mesh.points, cells=mesh.cells, labels=state.labels[kept], info=mesh.info)
