"""A size that resolves sharp features closer together than ``h``.

A geometry's fixed points (:meth:`~ndmesh.geometry.base.Geometry.features`)
sit about ``h`` apart along each feature and, at a convex corner or edge of
90°, about ``h`` from those of the next one. Where two features come closer
than that (a step a fraction of ``h`` high, two corners 0.1·h apart, a face
narrower than ``h``), their fixed points are near-duplicates and every cell
between them is a sliver: no later stage can move them. So the size is made
smaller there, until the fixed points sampled at it are at least
``ratio`` times the local size apart: each round samples the features at the
current size, and every fixed point whose nearest other fixed point is
closer than ``ratio`` times the size there prescribes ``distance / ratio``
(never below ``floor·h``), and every feature point the geometry merged
into another at that size (:meth:`~ndmesh.geometry.base.Geometry.merged_features`:
a crease sample beside a sharp edge, a corner beside another) prescribes the
size below which it is kept; the size is
the smallest of these prescriptions' cones of slope ``grading``
(:class:`ConeSize`), and ``h`` elsewhere.

Surfaces read from files merge their close feature points instead (their
sharp edges between a scan's own triangles are far closer than any mesh
size: :meth:`~ndmesh.geometry.surface.Surface.point_features`), so a geometry
whose ``merges_close_features`` is true is left at the uniform ``h``.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.spatial import cKDTree

from .geometry.points import distinct

log = logging.getLogger(__name__)

CHUNK = 50_000  # query points per batch in ConeSize (bounds the pair lists)
ROUND_GAIN = 0.05  # a prescription counts when it is this much below the current size


class ConeSize:
    """``h(x) = min(h_max, min_i (sizes_i + grading · |x - points_i|))``, evaluated exactly.

    The minimum of cones of slope ``grading``: ``|∇h| <= grading`` everywhere
    and ``h(points_i) <= sizes_i``. Only the sources within
    ``(h_max - min(sizes)) / grading`` of a point can be below ``h_max``
    there, so each evaluation asks a k-d tree for those.

    Parameters
    ----------
    points : (k, d) float
    sizes : (k,) float
    h_max : float
    grading : float

    Attributes
    ----------
    h_min : float
        The spacing to build the starting lattice at: the smallest size,
        rounded down to ``h_max / 2**k``.
    """

    def __init__(self, points, sizes, h_max, grading):
        self.points = np.asarray(points, dtype=np.float64)
        self.sizes = np.minimum(np.asarray(sizes, dtype=np.float64), h_max)
        self.h_max, self.grading = float(h_max), float(grading)
        smallest = float(self.sizes.min()) if len(self.sizes) else self.h_max
        self.reach = (self.h_max - smallest) / self.grading
        # The lattice's spacing (``h_min`` is what the pipeline builds it at): the smallest
        # size rounded down to h_max / 2**k, so that far from the points, where the size is
        # h_max, the thinned lattice is exactly the uniform one (a whole sub-lattice).
        self.h_min = self.h_max / 2.0 ** np.ceil(np.log2(self.h_max / smallest) - 1e-9)
        self._tree = cKDTree(self.points)

    def __call__(self, p):
        p = np.asarray(p, dtype=np.float64)
        out = np.full(len(p), self.h_max)
        for lo in range(0, len(p), CHUNK):
            x = p[lo:lo + CHUNK]
            pairs = cKDTree(x).sparse_distance_matrix(self._tree, self.reach, output_type="ndarray")
            if len(pairs):
                cone = self.sizes[pairs["j"]] + self.grading * pairs["v"]
                np.minimum.at(out[lo:lo + CHUNK], pairs["i"], cone)
        return out


def fixed_points(domain, size):
    """The fixed points ``(k, d)`` that ``domain.features(size)`` gives, without repeats."""
    feats = domain.features(size)
    pf = np.vstack([np.empty((0, domain.dim))] + [f.points for f in feats])
    if len(pf) == 0:
        return pf
    return pf[distinct(pf, float(np.ptp(domain.bbox, axis=0).max()))]


def resolved(domain, h, settings):
    """The size that resolves ``domain``'s close features at mesh size ``h``, or None.

    None when no two fixed points are closer than ``settings.resolve_ratio``
    times ``h`` (the uniform size stands), when the knob is off, or when the
    domain merges its close features itself (``merges_close_features``).

    Returns
    -------
    ConeSize or None
    """
    ratio = settings.resolve_ratio
    if not ratio or getattr(domain, "merges_close_features", False):
        return None
    floor, grading = settings.resolve_floor * h, settings.resolve_grading
    points, sizes = np.empty((0, domain.dim)), np.empty(0)
    size = h
    for _ in range(settings.resolve_rounds):
        pf = fixed_points(domain, size)
        merged, below = domain.merged_features(size)
        near = cKDTree(pf).query(pf, k=2)[0][:, 1] if len(pf) > 1 else np.full(len(pf), np.inf)
        pf, want = np.vstack([pf, merged]), np.concatenate([near / ratio, (1 - ROUND_GAIN) * below])
        if len(pf) == 0:
            break
        now = size(pf) if callable(size) else np.full(len(pf), h)
        want = np.maximum(want, floor)
        close = want < (1 - ROUND_GAIN) * now
        if not close.any():
            break
        points, sizes = np.vstack([points, pf[close]]), np.concatenate([sizes, want[close]])
        size = ConeSize(points, sizes, h, grading)
    if not len(sizes):
        return None
    log.info("resolution: %d fixed points closer than %.2g·h prescribe sizes down to %.3g·h",
             len(sizes), ratio, sizes.min() / h)
    return size

