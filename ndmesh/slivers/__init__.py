"""Sliver removal for 3-D and 4-D meshes.

:func:`remove` takes any valid simplex mesh of a domain and raises its worst
dihedral angles with local, quality-guarded operations, vectorised over the
neighbourhood of the bad cells:

1. *peel* flat cells lying on the surface (all vertices on the boundary);
2. *relax* interior vertices toward the volume-weighted centroid of their
   cells (a few Jacobi sweeps that never let a cell drop below the target);
3. repeat until every cell reaches the target or nothing improves:
   *flip* (bistellar flips and face removal, :mod:`.flips`) and *smooth*
   the vertices of bad cells (:mod:`.smoothing`), boundary vertices sliding
   on the surface.

Every operation is accepted only if it raises the worst score of the cells
it touches, so the mesh never gets worse. The cell score is the smallest
dihedral angle, with large angles counted as ``RATIO · (180° − θ)``.
"""

import logging
import time

import numpy as np

from ..errors import NdmeshError
from ..geometry.base import Geometry
from ..mesh import Mesh
from ..simplices import compacted, signed_volumes
from ..sizing import as_size_function
from . import flips, smoothing, surface
from .stars import scores

log = logging.getLogger(__name__)

TARGET = {3: 30.0, 4: 15.0}  # default target score (degrees) per dimension
RATIO = 25.0 / 30.0  # a dihedral angle θ > 90° scores RATIO·(180° − θ): 150° ≙ 25°
RELAX_SWEEPS = 3
MAX_PASSES = 12
STALL = 2  # stop after this many passes without progress

__all__ = ["RATIO", "TARGET", "remove"]


def _angles(points, cells):
    from .. import quality

    lo, hi = quality.min_max_dihedral(points, cells)
    return float(lo.min()), float(hi.max())


def remove(mesh, domain, *, h, min_dihedral=None, max_passes=MAX_PASSES, seed=0):
    """Raise the worst dihedral angles of ``mesh``; returns a new Mesh.

    Parameters
    ----------
    mesh : Mesh
        A 3-D or 4-D mesh of ``domain`` with positively oriented cells and its
        boundary vertices on the surface. Its first ``mesh.info["n_fixed"]``
        points (0 if absent) never move.
    domain : Geometry
        The signed distance function the mesh was made from.
    h : float or callable
        Target edge length, or ``h(points) -> (n,)``.
    min_dihedral : float, optional
        Target score in degrees (default ``TARGET[dim]``): the stage stops
        when every cell's smallest dihedral angle, and ``RATIO`` times
        ``180° −`` its largest, reach it, or when no operation helps any more.
    max_passes : int
        Budget of flip-and-smooth passes.
    seed : int
        Seed of the random order in which independent vertex sets are drawn.

    Returns
    -------
    Mesh
        Same points (some moved), cells changed by flips and peeling, unused
        points dropped; ``info`` is the input's plus ``info["slivers"]``.

    Examples
    --------
    >>> import ndmesh
    >>> ball = ndmesh.Ball([0, 0, 0], 1.0)
    >>> raw = ndmesh.generate(ball, 0.3, slivers=False)
    >>> mesh = remove(raw, ball, h=0.3)
    >>> mesh.info["slivers"]["min_dihedral_after"] >= raw.info.get("min_dihedral", 0)
    True
    """
    tic = time.perf_counter()
    if not isinstance(mesh, Mesh) or not isinstance(domain, Geometry):
        raise NdmeshError(
            "remove(mesh, domain, h=...) needs an ndmesh Mesh and Geometry"
        )
    d = mesh.dim
    if d not in TARGET or domain.dim != d:
        raise NdmeshError(
            f"sliver removal works on 3-D and 4-D meshes of a domain of the same dimension, "
            f"got a {d}-D mesh and a {domain.dim}-D domain"
        )
    target = float(TARGET[d] if min_dihedral is None else min_dihedral)
    if not 0 < target < 70:
        raise NdmeshError(
            f"min_dihedral must be between 0 and 70 degrees, got {min_dihedral}"
        )
    size = as_size_function(h, domain.bbox)[0]
    rng = np.random.default_rng(seed)
    p = np.array(mesh.points, dtype=np.float64)
    t = np.array(mesh.cells, dtype=np.int64)
    if len(t) == 0 or (signed_volumes(p, t) <= 0).any():
        raise NdmeshError(
            "sliver removal needs a non-empty mesh of positively oriented cells"
        )
    n_fixed = int(mesh.info.get("n_fixed", 0))
    fixed = np.zeros(len(p), dtype=bool)
    fixed[:n_fixed] = True
    before = _angles(p, t)
    stats = {"peeled": 0, "flips": 0, "moves": 0, "passes": 0}

    boundary, slide = surface.classify(p, t, domain, n_fixed)
    sign = smoothing.volume_error_sign(p, t, domain)
    volume0 = float(signed_volumes(p, t).sum())
    s = scores(p, t, RATIO)
    t, s, stats["peeled"] = _peel(p, t, s, target, boundary, fixed, domain)
    interior = ~boundary & ~fixed
    for _ in range(RELAX_SWEEPS):
        p, s = smoothing.relaxed(
            p, t, interior, ratio=RATIO, floor=target, domain=domain, score=s
        )
    common = {"domain": domain, "size": size, "ratio": RATIO, "rng": rng, "sign": sign}
    p, n_uni, _ = smoothing.uniformized(
        p, t, np.flatnonzero(slide), floor=target, **common
    )
    stats["moves"] += n_uni
    free = slide | interior
    best, stall = (-np.inf, np.inf), 0
    for _ in range(max_passes):
        s = scores(p, t, RATIO)
        bad = s < target
        progress = (float(s.min()), -int(bad.sum()))
        if not bad.any():
            break
        stall = 0 if progress > best else stall + 1
        best = max(best, progress)
        if stall >= STALL:
            break
        stats["passes"] += 1
        t, n_flip = flips.flipped(p, t, s, bad, ratio=RATIO)
        stats["flips"] += n_flip
        if n_flip:
            s = scores(p, t, RATIO)
        t, s, n_peel = _peel(p, t, s, target, boundary, fixed, domain)
        stats["peeled"] += n_peel
        bad = s < target
        verts = np.unique(t[bad])
        slack = -(float(signed_volumes(p, t).sum()) - volume0) * sign
        p, moved, _ = smoothing.improve(
            p, t, verts[free[verts]], boundary=boundary, budget=slack, **common
        )
        stats["moves"] += moved
    p, n_uni, _ = smoothing.uniformized(
        p, t, np.flatnonzero(slide), floor=target, **common
    )
    stats["moves"] += n_uni
    stats["volume_change"] = float(signed_volumes(p, t).sum()) - volume0
    p, t = compacted(p, t)
    after = _angles(p, t)
    s = scores(p, t, RATIO)
    report = dict(
        target=target,
        min_dihedral_before=before[0],
        max_dihedral_before=before[1],
        min_dihedral_after=after[0],
        max_dihedral_after=after[1],
        below_target=int((s < target).sum()),
        seconds=time.perf_counter() - tic,
        **stats,
    )
    log.info("slivers: %s", report)
    return Mesh(p, t, {**mesh.info, "slivers": report})


def _peel(p, t, s, target, boundary, fixed, domain, rounds=200):
    """Peel flat surface cells round by round; returns cells, scores and the number removed."""
    m = len(t)
    for _ in range(rounds):
        keep = surface.peeled(
            p, t, s < target, boundary=boundary, fixed=fixed, domain=domain
        )
        if keep.all():
            break
        t, s = t[keep], s[keep]
    return t, s, m - len(t)
