"""Constructive solid geometry: union, intersection, difference, smooth blends.

min/max combinations are exact on one side of the boundary only (union
outside, intersection and difference inside) and bounds elsewhere; the
engine's Newton projection ``p -= d ∇d/|∇d|²`` copes with that.
"""

import itertools

import numpy as np

from ..errors import GeometryError
from .base import Geometry
from .creases import crease_points
from .features import _h_values, clipped, face_curves, samples
from .points import kd_tree, on_boundary, spaced

MERGE = 0.5  # times h: a cut point this close to an operand's corner is dropped
# An operand's feature is one of the result only where the result's surface is
# not smooth: probed PROBE·h around the point, the distance deviates from its
# tangent plane by more than BENT times the probe radius (about a 10° turn of
# the normal). Faces that coincide, an operand's edge lying on a face of the
# result (boxes that overlap), make no feature.
PROBE, BENT = 0.05, 0.1
# Feature points closer than TWINS·h (the operands' corners and curve samples
# where faces nearly coincide) are one. A curve's own samples sit 0.4-0.5·h
# from its end where a piece is short, so a larger radius would open gaps.
TWINS = 0.3


def _directions(d):
    """Unit probe directions ``(3^d - 1, d)``: the steps to the neighbours of a lattice cell."""
    u = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=d)))
    u = u[np.abs(u).sum(axis=1) > 0]
    return u / np.linalg.norm(u, axis=1)[:, None]


def _same_dim(a, b):
    if not isinstance(b, Geometry):
        raise GeometryError(f"CSG needs two geometries, got {type(b).__name__}")
    if a.dim != b.dim:
        raise GeometryError(f"cannot combine a {a.dim}-D and a {b.dim}-D geometry")
    return a.dim


class _Binary(Geometry):
    """Common part of the two-operand combinations."""

    def __init__(self, a, b):
        self.dim = _same_dim(a, b)
        self.a, self.b = a, b
        self.bbox = self._bbox(a.bbox, b.bbox)
        self._memo = None  # (constant size, _features of it)

    def _bbox(self, A, B):
        return A.copy()

    def _parts(self, p):
        """Return the two signed distances that ``min``/``max`` combine."""
        return self.a.distance(p), self.b.distance(p)

    def _grads(self, p):
        return self.a.gradient(p), self.b.gradient(p)

    def _filter(self, pts):
        return on_boundary(self, np.unique(pts, axis=0) if len(pts) else pts, tol=1e-9)

    def corners(self):
        return self._filter(np.vstack([self.a.corners(), self.b.corners()]))

    # An operand's sharp curve stays where side · (the other's value) <= 0:
    # inside the other for a maximum (a & b, a - b), outside for a minimum (a | b).
    side = 1.0

    def feature_points(self, h):
        """The operands' feature points on the boundary, their sharp curves cut where they
        leave it (the cut points are new corners), and the crease where the surfaces cross."""
        _, own, crease = self._features(h)
        return np.vstack([own, crease])

    def point_features(self, h):
        points, _, crease = self._features(h)
        return np.vstack([points, crease])

    def _features(self, h):
        """``(point features, all own features, crease points)``, each ``(k, d)``, read-only.

        The engine asks for them with its uniform size function and sliver
        removal with the float ``h`` (0.1-0.25 s each on a 4-D CSG shape):
        for a constant size the last result is kept.
        """
        key = float(h) if np.isscalar(h) else getattr(h, "h0", None)
        if key is not None and self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        points, curves = self._own(h)
        points, along = self._filter(points), self._filter(samples(curves, h, self.dim))
        # Twins (see TWINS) are one: the corners first, then the curve samples.
        own = np.vstack([points, along])
        keep = spaced(own, TWINS * _h_values(h, own)) if len(own) else np.zeros(0, dtype=np.int64)
        own, points = np.unique(own[keep], axis=0), points[keep[keep < len(points)]]
        out = (points, own, self._crease(h, own))
        for a in out:
            a.flags.writeable = False
        if key is not None:
            self._memo = (key, out)
        return out

    def crease_samples(self, h):
        return self._features(h)[2]

    def sharp_curves(self, h):
        """The operands' sharp curves, cut to the pieces on this boundary."""
        return self._own(h)[1]

    def _bent(self, x, h):
        """``(k,) bool``: where the boundary is not smooth at ``x (k, d)`` (see PROBE, BENT)."""
        if len(x) == 0:
            return np.zeros(0, dtype=bool)
        u = _directions(self.dim)
        r = PROBE * _h_values(h, x)
        g = self.gradient(x)
        d0 = self.distance(x)
        y = x[:, None, :] + r[:, None, None] * u[None]
        dy = self.distance(y.reshape(-1, self.dim)).reshape(len(x), len(u))
        linear = d0[:, None] + r[:, None] * (u @ g.T).T
        return np.abs(dy - linear).max(axis=1) > BENT * r

    def _on_bent(self, curve, h):
        """Whether ``curve`` (an operand's, clipped) has a point where the boundary is not smooth."""
        return bool(self._bent(curve.at(np.array([0.25, 0.5, 0.75])), h).any())

    def _own(self, h):
        """``(points (k, d), curves)``: the operands' point features and cut points, and the pieces.

        Only those where the result's boundary is not smooth (:meth:`_bent`).
        """
        if self.crease_parts is None:  # a blend: operand features near it are off the boundary
            return self._filter(np.vstack([self.a.feature_points(h), self.b.feature_points(h)])), []
        points = self._filter(np.vstack([self.a.point_features(h), self.b.point_features(h)]))
        points = points[self._bent(points, h)]
        tol = 1e-9 * float(np.ptp(self.bbox, axis=0).max())
        curves, cuts = [], [np.empty((0, self.dim))]
        for k, op in enumerate((self.a, self.b)):
            other = lambda x, k=k: self._parts(x)[1 - k]
            grad = lambda x, k=k: self._grads(x)[1 - k]
            for c in op.sharp_curves(h):
                kept, ends = clipped(c, other, lambda v: self.side * v <= tol, h)
                curves += [piece for piece in kept if self._on_bent(piece, h)]
                cuts.append(ends[self._bent(ends, h)] if len(ends) else ends)
            for origin, span in op.sharp_faces():  # 4-D: where a 2-face crosses the other
                curves += [c for c in face_curves(origin, span, other, grad, h) if self._on_bent(c, h)]
        cuts = np.vstack(cuts)
        if len(cuts) and len(points):  # a cut next to an operand's corner: the corner stays
            near = kd_tree(points).query(cuts)[0] < MERGE * _h_values(h, cuts)
            cuts = cuts[~near]
        return np.vstack([points, cuts]), curves

    def crease_parts(self, x):
        """The two operand distances whose zero sets cross at the crease, and their gradients.

        Returns ``(da, db, ga, gb)``: ``(k,)``, ``(k,)``, ``(k, d)``, ``(k, d)``
        at ``x (k, d)`` (for ``a - b`` the second is ``-b``'s).
        """
        return (*self._parts(x), *self._grads(x))

    def _crease(self, h, own):
        """Points along the crease where the two operand surfaces cross (see :mod:`.creases`)."""
        return crease_points(self.bbox, self.crease_parts, h, keep_away=own)

    def __repr__(self):
        return f"{type(self).__name__}({self.a!r}, {self.b!r})"


class Union(_Binary):
    """``a | b``: points inside either operand."""

    side = -1.0

    def _bbox(self, A, B):
        return np.array([np.minimum(A[0], B[0]), np.maximum(A[1], B[1])])

    def distance(self, p):
        return np.minimum(*self._parts(p))

    def gradient(self, p):
        da, db = self._parts(p)
        ga, gb = self._grads(p)
        return np.where((da <= db)[:, None], ga, gb)


class Intersection(_Binary):
    """``a & b``: points inside both operands."""

    def _bbox(self, A, B):
        box = np.array([np.maximum(A[0], B[0]), np.minimum(A[1], B[1])])
        if not (box[1] > box[0]).all():
            raise GeometryError("the intersection is empty: the two bounding boxes do not overlap")
        return box

    def distance(self, p):
        return np.maximum(*self._parts(p))

    def gradient(self, p):
        da, db = self._parts(p)
        ga, gb = self._grads(p)
        return np.where((da >= db)[:, None], ga, gb)


class Difference(Intersection):
    """``a - b``: points inside ``a`` and outside ``b``."""

    def _bbox(self, A, B):
        return A.copy()

    def _parts(self, p):
        return self.a.distance(p), -self.b.distance(p)

    def _grads(self, p):
        return self.a.gradient(p), -self.b.gradient(p)


def _blend(da, db, radius):
    """Polynomial smooth minimum and its weight on ``da``."""
    w = np.clip(0.5 + 0.5 * (db - da) / radius, 0.0, 1.0)
    return db * (1 - w) + da * w - radius * w * (1 - w), w


class _Smooth(_Binary):
    sign = 1.0  # +1 blends a minimum (union), -1 a maximum

    def __init__(self, a, b, radius):
        super().__init__(a, b)
        if not np.isfinite(radius) or radius <= 0:
            raise GeometryError(f"blend radius must be positive and finite, got {radius}")
        self.radius = float(radius)
        if self.sign > 0:  # the blend adds material (up to radius/4 deep) around the seam
            self.bbox = self.bbox + np.array([[-self.radius], [self.radius]])

    def distance(self, p):
        s = self.sign
        da, db = self._parts(p)
        return s * _blend(s * da, s * db, self.radius)[0]

    def gradient(self, p):
        # d/dw of the blend vanishes inside the blend band, so the gradient is
        # the weighted mix of the two operand gradients.
        s = self.sign
        da, db = self._parts(p)
        w = _blend(s * da, s * db, self.radius)[1][:, None]
        ga, gb = self._grads(p)
        return w * ga + (1 - w) * gb

    # corners() and feature_points() come from _Binary: operand features in
    # the blend band are off the blended boundary and are filtered out.
    crease_parts = None  # blended: no crease

    def _crease(self, h, own):
        return np.zeros((0, self.dim))


class SmoothUnion(_Smooth, Union):
    """Union blended over a radius: no crease where the operands meet."""


class SmoothIntersection(_Smooth, Intersection):
    """Intersection blended over a radius."""

    sign = -1.0


class SmoothDifference(_Smooth, Difference):
    """Difference blended over a radius."""

    sign = -1.0
