"""Constructive solid geometry: union, intersection, difference, smooth blends.

min/max combinations are exact on one side of the boundary only (union
outside, intersection and difference inside) and bounds elsewhere; the
engine's Newton projection ``p -= d ∇d/|∇d|²`` copes with that.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from ..errors import GeometryError
from .base import Geometry
from .creases import crease_points
from .features import CLIP_SAMPLES, _h_values, clipped, face_curves, samples
from .points import kd_tree, on_boundary, spaced, unit_gradient

MERGE = 0.5  # times h: a cut point this close to an operand's corner is dropped
# An operand's feature is one of the result only where the result's surface is
# not smooth: probed PROBE·h around the point, the distance's second difference
# along some direction exceeds BENT times the probe radius (about a 6° turn of
# the normal). Faces that coincide, an operand's edge lying on a face of the
# result (boxes that overlap), make no feature.
PROBE, BENT = 0.05, 0.1
# A feature of dimension k is one of the result only where the result's
# boundary is not flat along any direction out of the feature's k tangent
# directions: the distance around it changes by more than FLAT times the
# probe radius when shifted by a probe step out of the feature (an operand's
# corner on the result's edge, a box edge inside a face of another box in
# 4-D, a crease inside coplanar faces are not features).
# OFF: a probe direction leaves the feature when its part outside the
# feature's tangent space is at least sin 20°.
FLAT, OFF = 0.01, np.sin(np.radians(20.0))
# Feature points closer than TWINS·h (the operands' corners and curve samples
# where faces nearly coincide) are one. A curve's own samples sit 0.4-0.5·h
# from its end where a piece is short, so a larger radius would open gaps.
TWINS = 0.3
# A point is on the result's boundary only where the result is on both sides of
# it: some probe point is inside and some outside. Where operand faces coincide
# with opposite sides (a box cut by one sharing its face plane) the distance is
# zero on a sheet with the result on neither side. A probe that does not show
# a side steps SIDE_STEPS times to the surface along the gradient and SIDE·r
# past it, which finds the inside of a wedge narrower than the probes' spacing.
SIDE, SIDE_STEPS = 0.01, 4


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

    def __init__(self, a: Geometry, b: Geometry) -> None:
        self.dim = _same_dim(a, b)
        self.a, self.b = a, b
        self.bbox = self._bbox(a.bbox, b.bbox)
        self._memo = None  # (constant size, _features of it)
        self._candidate_memo = None  # (constant size, _candidates of it)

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
        leave it (the cut points are new corners), the crease where the surfaces cross,
        and the points of the operands' fixed groups that stay (:meth:`fixed_groups`)."""
        _, own, crease = self._features(h)
        return np.vstack([own, crease, *(x for x, _ in self.fixed_groups(h))])

    def point_features(self, h):
        points, _, crease = self._features(h)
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

    def _probed(self, x, h):
        """``(r (k,), d(x) (k,), d(x + r u) (k, U))`` for the probe directions ``u`` (PROBE)."""
        u = _directions(self.dim)  # u[i] == -u[-1 - i]
        r = PROBE * _h_values(h, x)
        y = x[:, None, :] + r[:, None, None] * u[None]
        return r, self.distance(x), self.distance(y.reshape(-1, self.dim)).reshape(len(x), len(u))

    def _bent(self, x, h, probed=None):
        """``(k,) bool``: where the boundary is not smooth at ``x (k, d)`` (see PROBE, BENT).

        The test is the second difference ``d(x + r u) + d(x - r u) - 2 d(x)``
        over the probe directions, which needs no gradient: at an operand's
        edge lying in a face of the result the gradient is that of either
        face the edge bounds, and a tangent plane built from it would call
        the flat face bent. ``probed`` is :meth:`_probed` at ``x``, if known.
        """
        if len(x) == 0:
            return np.zeros(0, dtype=bool)
        probed = probed or self._probed(x, h)
        r, d0, dy = probed
        bent = np.abs(dy + dy[:, ::-1] - 2 * d0[:, None]).max(axis=1) > BENT * r
        return bent & self._two_sided(x, probed)

    def _two_sided(self, x, probed):
        """``(k,) bool``: where the result is on both sides of ``x (k, d)`` (see SIDE).

        ``probed`` is :meth:`_probed` at ``x``. For each side a row none of
        whose probes lies on it moves its probes onto the surface along the
        unit gradient and ``SIDE`` times the probe radius beyond, up to
        ``SIDE_STEPS`` times: from a sheet where two operand faces coincide
        the step lands on the sheet's other side, still outside.
        """
        r, _, dy = probed
        u = _directions(self.dim)
        tiny = 1e-6 * r[:, None]
        both = np.ones(len(x), dtype=bool)
        for s in (1.0, -1.0):  # +1: some probe inside (d < 0); -1: some outside
            found = (s * dy < -tiny).any(axis=1)
            rows = np.flatnonzero(~found)
            if len(rows):
                z = (x[rows][:, None, :] + r[rows][:, None, None] * u[None]).reshape(-1, self.dim)
                dz, rz = dy[rows].ravel(), np.repeat(r[rows], len(u))
                for _ in range(SIDE_STEPS):
                    move = s * dz >= -1e-6 * rz
                    if not move.any():
                        break
                    g = unit_gradient(self, z[move])
                    z[move] -= s * (s * dz[move] + SIDE * rz[move])[:, None] * g
                    dz[move] = self.distance(z[move])
                found[rows] = (s * dz.reshape(len(rows), len(u)) < -1e-6 * rz.reshape(len(rows), -1)).any(axis=1)
            both &= found
        return both

    def _flat(self, x, tangents, h, probed=None):
        """``(k,) bool``: where the boundary at ``x (k, d)`` is flat along a probe direction
        out of the tangent space spanned by the orthonormal ``tangents (k, d, m)`` (see FLAT).

        A flat direction out of a feature's tangent space means the result's
        boundary there is smoother than the feature says: its dimension is
        higher, and the feature is not one of the result. ``probed`` is
        :meth:`_probed` at ``x``, if known.
        """
        if len(x) == 0:
            return np.zeros(0, dtype=bool)
        u = _directions(self.dim)
        along = np.einsum("kdm,ud->kum", tangents, u)
        off = np.sqrt(np.maximum(1.0 - (along**2).sum(axis=2), 0.0)) >= OFF  # (k, U)
        r, d0, dy = probed or self._probed(x, h)
        same = np.abs(dy - d0[:, None]) <= FLAT * r[:, None]
        k, j = np.nonzero(off & same & same[:, ::-1])  # candidates: both probes stay on it
        flat = np.zeros(len(x), dtype=bool)
        if len(k) == 0:
            return flat
        # flat along u: the distance around x does not change when shifted by ±r u
        rk = r[k][:, None, None]
        ok = np.ones(len(k), dtype=bool)
        for sign in (1.0, -1.0):
            z = x[k][:, None, :] + rk * (u[None] + sign * u[j][:, None, :])
            dz = self.distance(z.reshape(-1, self.dim)).reshape(len(k), len(u))
            ok &= (np.abs(dz - dy[k]) <= FLAT * r[k][:, None]).all(axis=1)
        flat[k[ok]] = True
        return flat

    def _sharp(self, x, tangents, h):
        """``(k,) bool``: where ``x (k, d)`` is a feature of the result with the tangent space
        ``tangents (k, d, m)``: the boundary bends there and is flat only within it."""
        if len(x) == 0:
            return np.zeros(0, dtype=bool)
        probed = self._probed(x, h)
        return self._bent(x, h, probed) & ~self._flat(x, tangents, h, probed)

    def _corner(self, x, h):
        """``(k,) bool``: where ``x (k, d)`` are corners of the result (bent, flat nowhere)."""
        return self._sharp(x, np.zeros((len(x), self.dim, 0)), h)

    def _on_bent(self, curve, h):
        """Whether ``curve`` (an operand's, clipped) has a point where it is a sharp curve of
        the result: the boundary is bent there and flat only along the curve."""
        t = np.array([0.25, 0.5, 0.75])
        x = curve.at(t)
        tangent = curve.at(t + 1e-3) - curve.at(t - 1e-3)
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-300)[:, None]
        return bool(self._sharp(x, tangent[:, :, None], h).any())

    def _candidates(self, h):
        """``(points, cuts, creases, curves)``: the operands' features on this boundary.

        The operands' point features (``points``), the points where their
        sharp curves leave this boundary (``cuts``), the samples of an operand
        CSG's own crease (``creases``), and the pieces of the curves, all
        before the test of whether this boundary bends there: a CSG operand
        hands its candidates up untested, because an edge lying in one of its
        faces (two boxes sharing a face plane) can be an edge of the parent
        (the re-entrant edge of an L made of three boxes).
        """
        key = float(h) if np.isscalar(h) else getattr(h, "h0", None)
        if key is not None and self._candidate_memo is not None and self._candidate_memo[0] == key:
            return self._candidate_memo[1]
        points, creases, curves = [], [np.empty((0, self.dim))], []
        for op in (self.a, self.b):
            if isinstance(op, _Binary) and op.crease_parts is not None:
                p, cuts, _, c = op._candidates(h)
                points += [p, cuts]
                creases.append(op.crease_samples(h))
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
        if key is not None:
            self._candidate_memo = (key, out)
        return out

    def _off_sheet(self, curve, other, tol, h):
        """``(pieces, ends)``: ``curve`` (an operand's, clipped) without its parts on a sheet.

        Where the curve lies in the other operand's surface (``|other| <=
        tol``) and the result is on one side of it only (:meth:`_two_sided`),
        it lies on a sheet of coinciding faces, which is no boundary: if the
        whole of that part is such, only the pieces strictly on the kept side
        stay, cut where ``other`` reaches the surface (new corners, ``ends``).
        """
        x = curve.at(np.linspace(0.0, 1.0, 65))
        n = max(8, int(np.ceil(CLIP_SAMPLES * curve.length / _h_values(h, x).min())))
        x = curve.at(np.linspace(0.0, 1.0, n + 1))
        on = np.pad(np.abs(other(x)) <= tol, 1, constant_values=True)
        on = on[1:-1] & on[:-2] & on[2:]  # not next to a sample off it: the probes reach there
        if not on.any() or self._two_sided(x[on], self._probed(x[on], h)).any():
            return [curve], np.empty((0, self.dim))
        return clipped(curve, other, lambda v: self.side * v < -tol, h)

    def _own(self, h):
        """``(points (k, d), curves)``: the operands' point features and cut points, and the pieces.

        Only those where the result's boundary is not smooth (:meth:`_bent`)
        and, for corners and curves, not flat out of the feature
        (:meth:`_flat`): an operand CSG's crease samples only need the bend.
        """
        if self.crease_parts is None:  # a blend: operand features near it are off the boundary
            return self._filter(np.vstack([self.a.feature_points(h), self.b.feature_points(h)])), []
        points, cuts, creases, curves = self._candidates(h)
        points = np.vstack([points[self._corner(points, h)], creases[self._bent(creases, h)]])
        cuts = cuts[self._corner(cuts, h)] if len(cuts) else cuts
        curves = [c for c in curves if self._on_bent(c, h)]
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
        """Points along the crease where the two operand surfaces cross (see :mod:`.creases`),
        where it is a sharp feature of the result (not inside faces that coincide, and
        with the result on both sides: not on a sheet of coinciding faces)."""
        x, ga, gb = crease_points(self.bbox, self.crease_parts, h, keep_away=own, gradients=True)
        if len(x) == 0:
            return x
        # the crease's tangent space: the last d - 2 right singular vectors of [ga; gb]
        tangents = np.linalg.svd(np.stack([ga, gb], axis=1))[2][:, 2:].transpose(0, 2, 1)
        probed = self._probed(x, h)
        return x[~self._flat(x, tangents, h, probed) & self._two_sided(x, probed)]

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
        return np.zeros((0, self.dim))


class SmoothUnion(_Smooth, Union):
    """Union blended over a radius: no crease where the operands meet."""


class SmoothIntersection(_Smooth, Intersection):
    """Intersection blended over a radius."""

    sign = -1.0


class SmoothDifference(_Smooth, Difference):
    """Difference blended over a radius."""

    sign = -1.0
