"""Rigid motions and uniform scaling of a geometry.

A point x of the transformed shape maps back to ``y = Qᵀ (x − t) / s`` in
the original; distances scale by ``s`` and gradients rotate by ``Q``, so an
exact signed distance stays exact.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import GeometryError
from .base import Geometry
from .features import Curve


class Transformed(Geometry):
    """``x = s Q y + t`` applied to a geometry (rotation Q, scale s, offset t)."""

    def __init__(self, base: Geometry, *, matrix: ArrayLike | None = None, scale: float = 1.0,
                 offset: ArrayLike | None = None) -> None:
        d = base.dim
        Q = np.eye(d) if matrix is None else np.array(matrix, dtype=float)
        t = np.zeros(d) if offset is None else np.array(offset, dtype=float).reshape(-1)
        if Q.shape != (d, d) or not np.allclose(Q.T @ Q, np.eye(d), atol=1e-9):
            raise GeometryError(f"rotated() needs an orthogonal ({d}, {d}) matrix")
        if t.shape != (d,) or not np.isfinite(t).all():
            raise GeometryError(f"translated() needs a finite vector of length {d}")
        if not np.isfinite(scale) or scale <= 0:
            raise GeometryError(f"scaled() needs a positive finite factor, got {scale}")
        if isinstance(base, Transformed):  # fold nested transforms into one
            Q, scale, t = Q @ base.Q, scale * base.s, scale * Q @ base.t + t
            if base._patch_labels is not None:  # names given to the inner one stay
                self._patch_labels = base._patch_labels
            base = base.base
        self.base, self.Q, self.s, self.t, self.dim = base, Q, float(scale), t, d
        box = np.array(list(itertools.product(*base.bbox.T)))
        img = self._forward(box)
        self.bbox = np.array([img.min(axis=0), img.max(axis=0)])

    @property
    def merges_close_features(self):
        return self.base.merges_close_features

    def _forward(self, y):
        return self.s * y @ self.Q.T + self.t

    def _back(self, x):
        return (x - self.t) @ self.Q / self.s

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.s * self.base.distance(self._back(p))

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.base.gradient(self._back(p)) @ self.Q.T

    def corners(self):
        return self._forward(self.base.corners())

    def _h_base(self, h):
        """``h`` as the base geometry sees it (lengths shrink by the scale); the same
        function for the same ``h``, so the base's memo of its features holds."""
        if not callable(h):
            return h / self.s
        memo = self.__dict__.get("_h_memo")
        if memo is None or memo[0] is not h:
            memo = self._h_memo = (h, lambda y: h(self._forward(y)) / self.s)
        return memo[1]

    def merged_features(self, h):
        x, below = self.base.merged_features(self._h_base(h))
        return self._forward(x), self.s * below

    def feature_points(self, h):
        return self._forward(self.base.feature_points(self._h_base(h)))

    def point_features(self, h):
        return self._forward(self.base.point_features(self._h_base(h)))

    def crease_samples(self, h):
        return self._forward(self.base.crease_samples(self._h_base(h)))

    def inner_crease_samples(self, h):
        return self._forward(self.base.inner_crease_samples(self._h_base(h)))

    def fixed_groups(self, h):
        return [(self._forward(pts), lambda x, c=covered: c(self._back(x)))
                for pts, covered in self.base.fixed_groups(self._h_base(h))]

    @property
    def crease_parts(self):
        """The base's ``crease_parts`` (see :meth:`ndmesh.geometry.csg._Binary.crease_parts`),
        mapped: distances scaled by ``s``, gradients rotated by ``Q``; None if the base has none."""
        parts = getattr(self.base, "crease_parts", None)
        return None if parts is None else self._mapped(parts)

    def crease_nodes(self):
        return [self._mapped(parts) for parts in self.base.crease_nodes()]

    def _mapped(self, parts):
        def mapped(x):
            da, db, ga, gb = parts(self._back(x))
            return self.s * da, self.s * db, ga @ self.Q.T, gb @ self.Q.T

        return mapped

    def sharp_curves(self, h):
        return [
            Curve(lambda t, c=c: self._forward(c.at(t)), self.s * c.length, c.closed)
            for c in self.base.sharp_curves(self._h_base(h))
        ]

    def sharp_faces(self):
        return [(self._forward(o[None])[0], self.s * v @ self.Q.T) for o, v in self.base.sharp_faces()]
