"""The :class:`Feature` record and the grouping of a geometry's point hooks into features.

:meth:`~ndmesh.geometry.base.Geometry.features` returns a list of them: the
corners, the samples of sharp curves and of CSG creases, each group with its
id, its samples and, for a crease, the projection its samples slide with.
"""

from collections.abc import Callable
from typing import NamedTuple

import numpy as np


class Feature(NamedTuple):
    """One sharp feature of a geometry, sampled at the mesh size (:meth:`Geometry.features`).

    Attributes
    ----------
    id : int
        Its index in the list ``features(h)`` returns.
    dim : int
        0 for corners (and other points that must be mesh vertices), 1 for
        sharp curves, ``d - 2`` for the crease where a CSG's two operand
        surfaces cross (a curve in 3-D, a surface in 4-D).
    points : (k, d) float
        Its samples: the mesh's fixed points on it.
    project : callable or None
        ``project(x (s, d)) -> (s, d)``: points near the feature onto it, for
        the samples that slide along it (the crease's); None where they stay.
    """

    id: int
    dim: int
    points: np.ndarray
    project: Callable | None = None


def grouped(geometry, h):
    """``geometry``'s :class:`Feature` list at spacing ``h``, from its point hooks.

    The rows of ``feature_points(h)`` fall into the corners (rows of
    ``point_features(h)``), the crease samples (``crease_samples(h)``, which
    project onto the crease), the samples of sharp curves (the rest) and the
    samples of the CSG operands' creases (``inner_crease_samples(h)``, among
    the corners; they project onto the crease nearest); each non-empty group
    is one feature, in that order.
    """
    from .creases import nearest_parts, onto

    d = geometry.dim
    pts = np.asarray(geometry.feature_points(h), dtype=np.float64).reshape(-1, d)
    crease = np.asarray(geometry.crease_samples(h), dtype=np.float64).reshape(-1, d)
    corner = np.asarray(geometry.point_features(h), dtype=np.float64).reshape(-1, d)
    rows = {r.tobytes() for r in np.ascontiguousarray(crease)}
    in_crease = np.array([r.tobytes() in rows for r in np.ascontiguousarray(pts)], dtype=bool)
    rows = {r.tobytes() for r in np.ascontiguousarray(corner)}
    in_corner = ~in_crease & np.array([r.tobytes() in rows for r in np.ascontiguousarray(pts)], dtype=bool)
    rows = {r.tobytes() for r in np.ascontiguousarray(geometry.inner_crease_samples(h))}
    inner = in_corner & np.array([r.tobytes() in rows for r in np.ascontiguousarray(pts)], dtype=bool)
    tol = 1e-9 * float(np.ptp(geometry.bbox, axis=0).max())
    own, nodes = getattr(geometry, "crease_parts", None), geometry.crease_nodes()
    slides = [None if p is None else (lambda x, p=p: onto(x, p, tol)[0])
              for p in (own, nearest_parts(nodes[1:] if own is not None else nodes))]
    inner &= slides[1] is not None
    groups = [(0, pts[in_corner & ~inner], None), (1, pts[~in_corner & ~in_crease], None),
              (max(d - 2, 0), pts[in_crease], slides[0]), (max(d - 2, 0), pts[inner], slides[1])]
    out = []
    for dim, x, proj in groups:
        if len(x):
            out.append(Feature(len(out), dim, x, proj))
    return out
