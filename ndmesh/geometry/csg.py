"""Constructive solid geometry: union, intersection, difference, smooth blends.

min/max combinations are exact on one side of the boundary only (union
outside, intersection and difference inside) and bounds elsewhere; the
engine's Newton projection ``p -= d ∇d/|∇d|²`` copes with that.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..errors import GeometryError
from .base import Geometry
from .creases import THIN as CREASE_THIN
from .creases import crease_points
from .features import CLIP_SAMPLES, _h_values, clipped, face_curves, samples, size_key
from .points import kd_tree, on_boundary, spaced
from .probes import bent, corner, flat, on_bent, probed, two_sided

MERGE = 0.5  # times h: a cut point this close to an operand's corner is dropped
# Feature points closer than TWINS·h (the operands' corners and curve samples
# where faces nearly coincide) are one. A curve's own samples sit 0.4-0.5·h
# from its end where a piece is short, so a larger radius would open gaps.
TWINS = 0.3
ON_CREASE = 1e-6  # times the box: a fixed point this close to both operand surfaces is on the crease


def _same_dim(a, b):
    if not isinstance(b, Geometry):
        raise GeometryError(f"CSG needs two geometries, got {type(b).__name__}")
    if a.dim != b.dim:
        raise GeometryError(f"cannot combine a {a.dim}-D and a {b.dim}-D geometry")
    return a.dim


class _Binary(Geometry):
    """Common part of the two-operand combinations."""

    def __init__(self, a: Geometry, b: Geometry) -> None:
        self.dim = _same_dim(a, b)
        self.a, self.b = a, b
        self.bbox = self._bbox(a.bbox, b.bbox)
        self._memo = None  # (constant size, _features of it)
        self._candidate_memo = None  # (constant size, _candidates of it)

    def _bbox(self, A, B):
        return A.copy()

    @property
    def merges_close_features(self):
        return self.a.merges_close_features or self.b.merges_close_features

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
        leave it (the cut points are new corners), the crease where the surfaces cross,
        and the points of the operands' fixed groups that stay (:meth:`fixed_groups`)."""
        _, own, crease = self._features(h)[:3]
        return np.vstack([own, crease, *(x for x, _ in self.fixed_groups(h))])

    def point_features(self, h):
        points, _, crease = self._features(h)[:3]
        return np.vstack([points, crease, *(x for x, _ in self.fixed_groups(h))])

    grouped = (True, True)  # whose fixed groups can be kept: not a difference's b (outside it)

    def fixed_groups(self, h):
        """The operands' fixed groups (a polygon's sharp tips) where the other operand is at
        least the local size (plus a blend's radius) beyond each of their points."""
        margin, out = getattr(self, "radius", 0.0), []
        for k, op in enumerate((self.a, self.b)):
            for pts, covered in op.fixed_groups(h) if self.grouped[k] else []:
                parts = self._parts(pts)
                if (self.side * (parts[1 - k] - parts[k]) <= -(_h_values(h, pts) + margin)).all():
                    out.append((pts, covered))
        return out

    def _features(self, h):
        """``(point features, all own features, crease points, inner crease points)``, each
        ``(k, d)``, read-only (the last are among the first: the operands' crease samples).

        The engine asks for them with its uniform size function and sliver
        removal with the float ``h`` (0.1-0.25 s each on a 4-D CSG shape):
        for the same size (a number, or the same size function) the last result is kept.
        """
        key = size_key(h)
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        points, curves, inner, merged = self._own(h)
        points, along = self._filter(points), self._filter(samples(curves, h, self.dim))
        # Twins (see TWINS) are one: the corners first, then the curve samples.
        own = np.vstack([points, along])
        keep = spaced(own, TWINS * _h_values(h, own)) if len(own) else np.zeros(0, dtype=np.int64)
        twins = np.delete(own, keep, axis=0)
        own, points = np.unique(own[keep], axis=0), points[keep[keep < len(points)]]
        crease, dropped = self._crease(h, own)
        merged = [*merged, (twins, kd_tree(own).query(twins)[0] / TWINS if len(twins) else np.zeros(0)), dropped]
        merged = (np.vstack([m[0] for m in merged]), np.concatenate([m[1] for m in merged]))
        out = (points, own, crease, inner, *merged)
        for a in out:
            a.flags.writeable = False
        self._memo = (key, out)
        return out

    def crease_samples(self, h):
        return self._features(h)[2]

    def merged_features(self, h):
        """Twins, cut points beside an operand's corner, crease samples beside the other
        features (:meth:`Geometry.merged_features`), and the operands' on this boundary."""
        x, gap = self._features(h)[4:]
        ops = [op.merged_features(h) for op in (self.a, self.b)]
        tol = 1e-9 * float(np.ptp(self.bbox, axis=0).max())
        on = [np.abs(self.distance(y)) <= tol for y, _ in ops]
        return (np.vstack([x, *(y[m] for (y, _), m in zip(ops, on))]),
                np.concatenate([gap, *(g[m] for (_, g), m in zip(ops, on))]))

    def inner_crease_samples(self, h):
        return self._features(h)[3]

    def crease_nodes(self):
        own = [] if self.crease_parts is None else [self.crease_parts]
        return own + self.a.crease_nodes() + self.b.crease_nodes()

    def sharp_curves(self, h):
        """The operands' sharp curves, cut to the pieces on this boundary."""
        return self._own(h)[1]

    def _candidates(self, h):
        """``(points, cuts, creases, curves)``: the operands' features on this boundary.

        The operands' point features (``points``), the points where their
        sharp curves leave this boundary (``cuts``), the samples of an operand
        CSG's own crease and of the creases below it (``creases``), and the pieces of the curves, all
        before the test of whether this boundary bends there: a CSG operand
        hands its candidates up untested, because an edge lying in one of its
        faces (two boxes sharing a face plane) can be an edge of the parent
        (the re-entrant edge of an L made of three boxes).
        """
        key = size_key(h)
        if self._candidate_memo is not None and self._candidate_memo[0] == key:
            return self._candidate_memo[1]
        points, creases, curves = [], [np.empty((0, self.dim))], []
        for op in (self.a, self.b):
            if isinstance(op, _Binary) and op.crease_parts is not None:
                p, cuts, deeper, c = op._candidates(h)
                points += [p, cuts]
                creases += [op.crease_samples(h), deeper]
                curves.append(c)
            else:
                points.append(op.point_features(h))
                curves.append(op.sharp_curves(h))
        tol = 1e-9 * float(np.ptp(self.bbox, axis=0).max())
        pieces, cuts = [], [np.empty((0, self.dim))]
        for k, op in enumerate((self.a, self.b)):
            other = lambda x, k=k: self._parts(x)[1 - k]
            grad = lambda x, k=k: self._grads(x)[1 - k]
            for c in curves[k]:
                kept, ends = clipped(c, other, lambda v: self.side * v <= tol, h)
                cuts.append(ends)
                for piece in kept:
                    got, ends = self._off_sheet(piece, other, tol, h)
                    pieces += got
                    cuts.append(ends)
            for origin, span in op.sharp_faces():  # 4-D: where a 2-face crosses the other
                pieces += face_curves(origin, span, other, grad, h)
        out = (self._filter(np.vstack(points)), np.vstack(cuts),
               self._filter(np.vstack(creases)), pieces)
        self._candidate_memo = (key, out)
        return out

    def _off_sheet(self, curve, other, tol, h):
        """``(pieces, ends)``: ``curve`` (an operand's, clipped) without its parts on a sheet.

        Where the curve lies in the other operand's surface (``|other| <=
        tol``) and the result is on one side of it only (:func:`.probes.two_sided`),
        it lies on a sheet of coinciding faces, which is no boundary: if the
        whole of that part is such, only the pieces strictly on the kept side
        stay, cut where ``other`` reaches the surface (new corners, ``ends``).
        """
        x = curve.at(np.linspace(0.0, 1.0, 65))
        n = max(8, int(np.ceil(CLIP_SAMPLES * curve.length / _h_values(h, x).min())))
        x = curve.at(np.linspace(0.0, 1.0, n + 1))
        on = np.pad(np.abs(other(x)) <= tol, 1, constant_values=True)
        on = on[1:-1] & on[:-2] & on[2:]  # not next to a sample off it: the probes reach there
        if not on.any() or two_sided(self, x[on], probed(self, x[on], h)).any():
            return [curve], np.empty((0, self.dim))
        return clipped(curve, other, lambda v: self.side * v < -tol, h)

    def _own(self, h):
        """``(points (k, d), curves, inner (j, d))``: the operands' point features and cut
        points, the pieces, and the operand CSGs' crease samples (among the points).

        Only those where the result's boundary is not smooth (:func:`.probes.bent`)
        and, for corners and curves, not flat out of the feature
        (:func:`.probes.flat`): an operand CSG's crease samples only need the bend.
        """
        none = (np.empty((0, self.dim)), np.zeros(0))
        if self.crease_parts is None:  # a blend: operand features near it are off the boundary
            return self._filter(np.vstack([self.a.feature_points(h), self.b.feature_points(h)])), [], \
                none[0], [none]
        points, cuts, creases, curves = self._candidates(h)
        inner = creases[bent(self, creases, h)]
        points = np.vstack([points[corner(self, points, h)], inner])
        cuts = cuts[corner(self, cuts, h)] if len(cuts) else cuts
        curves = [c for c in curves if on_bent(self, c, h)]
        merged = [none]
        if len(cuts) and len(points):  # a cut next to an operand's corner: the corner stays
            gap = kd_tree(points).query(cuts)[0]
            near = gap < MERGE * _h_values(h, cuts)
            merged, cuts = [(cuts[near], gap[near] / MERGE)], cuts[~near]
        return np.vstack([points, cuts]), curves, inner, merged

    def crease_parts(self, x):
        """The two operand distances whose zero sets cross at the crease, and their gradients.

        Returns ``(da, db, ga, gb)``: ``(k,)``, ``(k,)``, ``(k, d)``, ``(k, d)``
        at ``x (k, d)`` (for ``a - b`` the second is ``-b``'s).
        """
        return (*self._parts(x), *self._grads(x))

    def _crease(self, h, own):
        """Points along the crease where the two operand surfaces cross (see :mod:`.creases`),
        where it is a sharp feature of the result (not inside faces that coincide, and
        with the result on both sides: not on a sheet of coinciding faces)."""
        x, ga, gb, kept, nearest = crease_points(self.bbox, self.crease_parts, h, keep_away=own,
                                                 gradients="dropped")
        if len(x) == 0:
            return x, (x, np.zeros(0))
        # the crease's tangent space: the last d - 2 right singular vectors of [ga; gb]
        tangents = np.linalg.svd(np.stack([ga, gb], axis=1))[2][:, 2:].transpose(0, 2, 1)
        probes = probed(self, x, h)
        sharp = ~flat(self, x, tangents, h, probes) & two_sided(self, x, probes)
        # A dropped sample was merged into another feature unless the fixed point beside
        # it lies on the crease itself (the crease runs into that corner or cut point).
        dropped = np.flatnonzero(sharp & ~kept)
        k = own[nearest[dropped]] if len(dropped) else np.empty((0, self.dim))
        off = np.abs(np.stack(self._parts(k))).max(axis=0) > ON_CREASE * float(
            np.ptp(self.bbox, axis=0).max()) if len(k) else np.zeros(0, dtype=bool)
        y = x[dropped[off]]
        return x[sharp & kept], (y, np.linalg.norm(y - k[off], axis=1) / CREASE_THIN)

    def __repr__(self):
        return f"{type(self).__name__}({self.a!r}, {self.b!r})"


class Union(_Binary):
    """``a | b``: points inside either operand."""

    side = -1.0

    def _bbox(self, A, B):
        return np.array([np.minimum(A[0], B[0]), np.maximum(A[1], B[1])])

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.minimum(*self._parts(p))

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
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

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.maximum(*self._parts(p))

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        da, db = self._parts(p)
        ga, gb = self._grads(p)
        return np.where((da >= db)[:, None], ga, gb)


class Difference(Intersection):
    """``a - b``: points inside ``a`` and outside ``b``."""

    grouped = (True, False)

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

    def __init__(self, a: Geometry, b: Geometry, radius: float) -> None:
        super().__init__(a, b)
        if not np.isfinite(radius) or radius <= 0:
            raise GeometryError(f"blend radius must be positive and finite, got {radius}")
        self.radius = float(radius)
        if self.sign > 0:  # the blend adds material (up to radius/4 deep) around the seam
            self.bbox = self.bbox + np.array([[-self.radius], [self.radius]])

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        s = self.sign
        da, db = self._parts(p)
        return s * _blend(s * da, s * db, self.radius)[0]

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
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
        return np.zeros((0, self.dim)), (np.zeros((0, self.dim)), np.zeros(0))


class SmoothUnion(_Smooth, Union):
    """Union blended over a radius: no crease where the operands meet."""


class SmoothIntersection(_Smooth, Intersection):
    """Intersection blended over a radius."""

    sign = -1.0


class SmoothDifference(_Smooth, Difference):
    """Difference blended over a radius."""

    sign = -1.0
