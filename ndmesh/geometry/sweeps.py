"""Sweeps of a lower-dimensional geometry: :class:`Extrusion` along an axis and
:class:`Revolution` about one.

Both keep the profile's distance exact: an extrusion is the intersection of
the profile's prism with a slab, two distances in orthogonal coordinates
that combine exactly; a revolution is the profile's distance at ``(r, z)``.
Their sharp features come from the profile's corners (``corners()`` and the
points where a 2-D CSG's operand boundaries cross) and, for an extrusion of
a 2-D profile, from the profile's boundary at the two caps: a polygon's
edges, or the zero contour traced by marching squares
(:func:`~.features.face_curves`) and cut at the corners.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from ..errors import GeometryError
from .base import Geometry
from .creases import crease_points
from .features import Curve, _h_values, face_curves, polyline, samples, tightened
from .points import as_vector
from .polygon import Polygon
from .primitives import _box_distance, _box_gradient, _normalized

MATCH = 0.5  # times h: a corner this close to a traced contour cuts it there
AXIS_TOL = 1e-9  # times the profile's size: a corner or an edge this close to r = 0 is on the axis
TRACE = 256  # marching-squares cells across a profile traced without an h (Revolution's walls)
_BLOCK = 1 << 20  # point-segment pairs handled per vectorised block


def _profile_of(profile, dims, who):
    if not isinstance(profile, Geometry):
        raise GeometryError(f"{who} needs a Geometry as its profile, got {type(profile).__name__}")
    if profile.dim not in dims:
        want = " or ".join(f"{k}-D" for k in dims)
        raise GeometryError(f"{who} needs a {want} profile, got a {profile.dim}-D geometry")
    return profile


def _axis_of(axis, dim, who):
    if not isinstance(axis, (int, np.integer)) or not 0 <= axis < dim:
        raise GeometryError(f"{who} axis must be an axis index 0 to {dim - 1}, got {axis!r}")
    return int(axis)


def profile_corners(profile, h):
    """The profile's corners ``(k, p)``: its ``corners()`` and the points where a CSG's
    operand boundaries cross (``crease_samples``: points in 2-D, crease samples in 3-D)."""
    pts = np.vstack([profile.corners(), profile.crease_samples(h)]).reshape(-1, profile.dim)
    return np.unique(pts, axis=0) if len(pts) else pts


def boundary_pieces(profile, corners, h):
    """The boundary of a 2-D ``profile`` as :class:`~.features.Curve` pieces from corner to corner.

    A :class:`~.polygon.Polygon` gives its edges; any other profile its zero
    contour, traced on a grid of about ``h / 4`` (:func:`~.features.face_curves`)
    and cut at the ``corners (k, 2)`` within ``MATCH · h`` of it. A contour
    without corners stays one closed curve. Points of a traced piece are
    Newton-projected onto the boundary.
    """
    if isinstance(profile, Polygon):
        v = profile.vertices
        return [polyline(np.array([a, b])) for a, b in zip(v, np.roll(v, -1, axis=0))]
    lo, hi = profile.bbox
    pad = 0.05 * (hi - lo)
    traced = face_curves(lo - pad, np.diag(hi - lo + 2 * pad), profile.distance, profile.gradient, h)
    out = []
    for c in traced:
        n = max(64, int(np.ceil(8 * c.length / _h_values(h, c.at(np.linspace(0, 1, 9))).min())))
        x = c.at(np.linspace(0.0, 1.0, n, endpoint=not c.closed))
        cut = []
        if len(corners):
            gap = np.linalg.norm(x[:, None] - corners[None], axis=2)  # (n, k)
            near = np.flatnonzero(gap.min(axis=0) <= MATCH * _h_values(h, corners))
            cut = sorted((int(gap[:, k].argmin()), k) for k in near)
        if not cut:
            out.append(_projected(profile, polyline(np.vstack([x, x[:1]]) if c.closed else x, c.closed)))
            continue
        if c.closed:  # start at the first corner and come back to it
            x = np.vstack([np.roll(x, -cut[0][0], axis=0), x[cut[0][0]:cut[0][0] + 1]])
            cut = [(i - cut[0][0], k) for i, k in cut] + [(len(x) - 1, cut[0][1])]
        else:
            cut = [(0, None)] + cut + [(len(x) - 1, None)]
        for (i, a), (j, b) in itertools.pairwise(cut):
            ends = [x[i:i + 1] if a is None else corners[a:a + 1], x[j:j + 1] if b is None else corners[b:b + 1]]
            piece = polyline(np.vstack([ends[0], x[i + 1:j], ends[1]]))
            if piece is not None:
                out.append(_projected(profile, piece))
    return out


def _projected(profile, curve):
    return Curve(lambda t: profile.project(curve.at(t)), curve.length, curve.closed)


def _segment_distance(x, a, b):
    """Distance from ``x (n, 2)`` to the nearest of the segments ``a-b`` (rows of ``(k, 2)``),
    and the unit vector from that nearest point to ``x``, ``(n,)`` and ``(n, 2)``."""
    e = b - a
    ee = np.maximum(np.einsum("ij,ij->i", e, e), 1e-300)
    dist, unit = np.empty(len(x)), np.empty_like(x)
    rows = max(1, _BLOCK // len(a))
    for s in range(0, len(x), rows):
        w = x[s:s + rows, None, :] - a[None]  # (n, k, 2)
        t = np.clip(np.einsum("nkj,kj->nk", w, e) / ee, 0.0, 1.0)
        off = w - t[..., None] * e[None]
        d2 = np.einsum("nkj,nkj->nk", off, off)
        j = d2.argmin(axis=1)
        r = np.arange(len(j))
        dist[s:s + rows] = np.sqrt(d2[r, j])
        unit[s:s + rows] = _normalized(off[r, j], dist[s:s + rows], [1.0, 0.0])
    return dist, unit


class Extrusion(Geometry):
    """A 2-D profile swept along a third axis into 3-D (or a 3-D one along a fourth).

    The distance combines the profile's signed distance ``s`` and the slab's
    ``t = |z − z_mid| − height / 2`` exactly: ``√(s² + t²)`` where both are
    positive, ``max(s, t)`` elsewhere, so it is exact where the profile's is.

    Features: the profile's corners at both caps are corners, the lines
    through them along the axis are sharp curves, and so are the two rims:
    the profile's boundary at each cap (a polygon's edges, or the traced
    contour of any other 2-D profile, see :func:`boundary_pieces`). A 3-D
    profile's sharp curves at the caps are sharp curves of the 4-D result,
    and its rims, 2-D surfaces there, are the crease of the prism and the
    slab (:attr:`crease_parts`): sampled as a CSG's crease, they slide along it.

    Parameters
    ----------
    profile : Geometry
        2-D (or 3-D) geometry: a :class:`~ndmesh.Polygon`, a 2-D ``Ball``, any CSG of them.
    height : float or (2,) float
        The extent along the axis: ``height`` gives ``[0, height]``, a pair ``(z0, z1)``.
    axis : int, optional
        The axis of the result the profile is swept along (the last by default);
        the profile's coordinates become the other axes, in order.

    Examples
    --------
    >>> prism = Extrusion(Polygon([[0, 0], [1, 0], [0, 1]]), 2.0)
    >>> prism(np.array([[0.25, 0.25, 1.0], [0.25, 0.25, 3.0]]))
    array([-0.25,  1.  ])
    """

    def __init__(self, profile: Geometry, height: float | tuple[float, float], *,
                 axis: int | None = None) -> None:
        self.profile = _profile_of(profile, (2, 3), "Extrusion")
        self.dim = profile.dim + 1
        self.axis = _axis_of(self.dim - 1 if axis is None else axis, self.dim, "Extrusion")
        z = as_vector(height, "Extrusion height")
        if z.size == 1:
            z = np.array([0.0, z[0]])
        if z.size != 2 or not z[1] > z[0]:
            raise GeometryError(f"Extrusion height must be a positive number or a pair z0 < z1, got {height!r}")
        self.z0, self.z1 = float(z[0]), float(z[1])
        self._mid, self._half = 0.5 * (z[0] + z[1]), 0.5 * (z[1] - z[0])
        self._others = [k for k in range(self.dim) if k != self.axis]
        self.bbox = self._embed(profile.bbox, z)

    def _embed(self, q, z):
        """Points ``(n, dim)`` from profile coordinates ``q (n, dim - 1)`` and heights ``z (n,)``."""
        out = np.empty((len(q), self.dim))
        out[:, self._others], out[:, self.axis] = q, z
        return out

    def _parts(self, p):
        q, z = p[:, self._others], p[:, self.axis]
        return q, z, np.column_stack([self.profile.distance(q), np.abs(z - self._mid) - self._half])

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return _box_distance(self._parts(p)[2])

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        q, z, st = self._parts(p)
        g = _box_gradient(st)
        return self._embed(g[:, :1] * self.profile.gradient(q), g[:, 1] * np.where(z >= self._mid, 1.0, -1.0))

    def patch_ids(self, p):
        """``(n,)`` int: 0 on the side, 1 on the cap at ``z0``, 2 on the cap at ``z1`` (nearest)."""
        _, z, st = self._parts(p)
        return np.where(st[:, 1] > st[:, 0], np.where(z > self._mid, 2, 1), 0)

    def _h_profile(self, h):
        """``h`` as the profile sees it: the smaller of its values at the two caps."""
        if not callable(h):
            return h
        return lambda q: np.minimum(*(_h_values(h, self._embed(q, np.full(len(q), z))) for z in (self.z0, self.z1)))

    def _capped(self, q):
        """Profile points ``(k, dim - 1)`` at both caps, ``(2k, dim)``."""
        return np.vstack([self._embed(q, np.full(len(q), z)) for z in (self.z0, self.z1)])

    def corners(self):
        return self._capped(self.profile.corners())

    def point_features(self, h):
        return self._capped(profile_corners(self.profile, self._h_profile(h)))

    def feature_points(self, h):
        own = np.vstack([self.point_features(h), samples(self.sharp_curves(h), h, self.dim)])
        return np.vstack([own, self._crease(h, own)])

    @property
    def crease_parts(self):
        """In 4-D, the prism's and the slab's distances and gradients (their crease is the
        rims, the profile's surface at both ends: ``crease_samples`` samples it); None in 3-D,
        where the rims are sharp curves."""
        if self.profile.dim == 2:
            return None

        def parts(x):
            q, z, st = self._parts(x)
            zero = np.zeros(len(x))
            up = np.where(z >= self._mid, 1.0, -1.0)
            return st[:, 0], st[:, 1], self._embed(self.profile.gradient(q), zero), self._embed(0 * q, up)

        return parts

    def _crease(self, h, own):
        if self.crease_parts is None:
            return np.empty((0, self.dim))
        return crease_points(self.bbox, self.crease_parts, h, keep_away=own)

    def crease_samples(self, h):
        own = np.vstack([self.point_features(h), samples(self.sharp_curves(h), h, self.dim)])
        return self._crease(h, own)

    def sharp_curves(self, h):
        """The lines through the profile's corners along the axis, and the rims at both caps."""
        hp = self._h_profile(h)
        corners = profile_corners(self.profile, hp)
        lines = [
            Curve(lambda t, c=c: self._embed(np.broadcast_to(c, (len(t), len(c))), self.z0 + t * (self.z1 - self.z0)),
                  self.z1 - self.z0)
            for c in corners
        ]
        rims = list(self.profile.sharp_curves(hp))
        if self.profile.dim == 2:
            rims += boundary_pieces(self.profile, corners, hp)
        capped = [
            Curve(lambda t, c=c, z=z: self._embed(c.at(t), np.full(len(t), z)), c.length, c.closed)
            for z in (self.z0, self.z1) for c in rims
        ]
        return lines + capped

    def __repr__(self):
        return f"Extrusion({self.profile!r}, ({self.z0:g}, {self.z1:g}), axis={self.axis})"


class Revolution(Geometry):
    """A 2-D profile in the ``(r, z)`` half-plane ``r ≥ 0`` revolved about the z axis into 3-D.

    The distance is the profile's at ``(√(x² + y²), z)``: exact for a profile
    with an exact distance, because the nearest point of the surface lies in
    the point's own meridian half-plane. Where the profile touches the axis
    along an edge, that edge is inside the solid: the points whose nearest
    profile point lies on the axis take the distance to the rest of the
    profile's boundary instead (a polygon's other edges, exact; for any other
    profile its traced contour, to within the tracing's chords).

    Features: each profile corner off the axis becomes a sharp circle, each
    corner on the axis a corner point (a cone's tip, a flat cap's centre).

    Parameters
    ----------
    profile : Geometry
        2-D geometry whose bbox lies in ``r ≥ 0`` (its first coordinate is r).
    axis : int, optional
        The axis of the result the profile is revolved about (2, z, by default);
        r is measured in the plane of the other two.

    Examples
    --------
    >>> can = Revolution(Polygon([[0, 0], [1, 0], [1, 2], [0, 2]]))
    >>> can(np.array([[0.0, 0.0, 1.0], [0.0, 3.0, 1.0]]))
    array([-1.,  2.])
    """

    def __init__(self, profile: Geometry, *, axis: int = 2) -> None:
        self.profile = _profile_of(profile, (2,), "Revolution")
        self.dim, self.axis = 3, _axis_of(axis, 3, "Revolution")
        (r0, z0), (r1, z1) = profile.bbox
        self._tol = AXIS_TOL * float(np.ptp(profile.bbox, axis=0).max())
        if r0 < -self._tol:
            raise GeometryError(
                f"Revolution needs a profile in the half-plane r >= 0 (its first coordinate), but "
                f"its bbox reaches r = {r0:g}: move it with .translated([{-r0:g}, 0]) or keep its "
                f"r >= 0 part with & Box([0, {z0:g}], [{r1:g}, {z1:g}])"
            )
        self._others = [k for k in range(3) if k != self.axis]
        self.bbox = np.empty((2, 3))
        self.bbox[:, self._others] = [[-r1], [r1]]
        self.bbox[:, self.axis] = [z0, z1]
        self._walls = self._off_axis_walls() if r0 <= self._tol else None

    def _embed(self, rz, unit):
        """Points ``(n, 3)`` at radius and height ``rz (n, 2)`` in the direction ``unit (n, 2)``."""
        out = np.empty((len(rz), 3))
        out[:, self._others], out[:, self.axis] = rz[:, :1] * unit, rz[:, 1]
        return out

    def _off_axis_walls(self):
        """The profile's boundary pieces off the axis as segments ``(a, b)``, each ``(k, 2)``."""
        step = float(np.ptp(self.profile.bbox, axis=0).max()) * 4 / TRACE
        pieces = boundary_pieces(self.profile, profile_corners(self.profile, step), step)
        x = [c.at(np.linspace(0.0, 1.0, 2 if isinstance(self.profile, Polygon) else TRACE)) for c in pieces]
        x = [c for c in x if c[:, 0].max() > 1e3 * self._tol]
        return np.vstack([c[:-1] for c in x]), np.vstack([c[1:] for c in x])

    def _parts(self, p, gradient=True):
        """``w (n, 2)``, ``r (n,)``, and the profile's distance ``(n,)`` and gradient ``(n, 2)`` at ``(r, z)``
        (the gradient None when not asked for and not needed)."""
        w = p[:, self._others]
        r = np.sqrt(np.einsum("ij,ij->i", w, w))
        rz = np.column_stack([r, p[:, self.axis]])
        d = self.profile.distance(rz)
        g = self.profile.gradient(rz) if gradient or self._walls is not None else None
        if self._walls is not None:  # inside, nearest the axis: the distance to the other walls
            fix = np.flatnonzero((d <= self._tol) & (rz[:, 0] - d * g[:, 0] <= 1e3 * self._tol))
            if len(fix):
                dist, unit = _segment_distance(rz[fix], *self._walls)
                d[fix], g[fix] = -dist, -unit
        return w, r, d, g

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._parts(p, gradient=False)[2]

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        w, r, _, g = self._parts(p)
        return self._embed(g, _normalized(w, r, [1.0, 0.0]))

    def _h_profile(self, h):
        """``h`` as the profile sees it: its values in the meridian half-plane of the first axis."""
        if not callable(h):
            return h
        return lambda rz: _h_values(h, self._embed(rz, np.tile([1.0, 0.0], (len(rz), 1))))

    def _split(self, corners):
        on = corners[:, 0] <= self._tol
        return corners[on], corners[~on]

    def _on_axis(self, rz):
        return self._embed(rz, np.zeros((len(rz), 2)))

    def corners(self):
        return self._on_axis(self._split(self.profile.corners())[0])

    def point_features(self, h):
        return self._on_axis(self._split(profile_corners(self.profile, self._h_profile(h)))[0])

    def feature_points(self, h):
        """The corners on the axis and the rims' samples, closer than ``h`` on tight rims (see features.SAG)."""
        rims = [samples([c], tightened(h, c.length / (2 * np.pi)), 3) for c in self.sharp_curves(h)]
        return np.vstack([self.point_features(h), *rims])

    def sharp_curves(self, h):
        """A closed circle through each profile corner off the axis."""
        off = self._split(profile_corners(self.profile, self._h_profile(h)))[1]

        def circle(t, c):
            a = 2 * np.pi * np.asarray(t)
            return self._embed(np.broadcast_to(c, (len(a), 2)), np.column_stack([np.cos(a), np.sin(a)]))

        return [Curve(lambda t, c=c: circle(t, c), 2 * np.pi * float(c[0]), closed=True) for c in off]

    def __repr__(self):
        return f"Revolution({self.profile!r}, axis={self.axis})"
