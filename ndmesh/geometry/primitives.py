"""Primitive shapes with exact (or stated) signed distances.

Ball, Box, HalfSpace and Ellipsoid work in any dimension; Cylinder and Torus
are 3-D. All are negative inside and give analytic gradients.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import GeometryError
from .base import Geometry
from .features import Curve, samples
from .points import as_positive, as_unit, as_vector

#: Half-width of the bounding box given to unbounded shapes (HalfSpace).
UNBOUNDED = 1e6


def _norm(v):
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def _normalized(v, n, fallback):
    """Rows ``v / n`` where ``n > 0``, else the unit vector ``fallback``."""
    out = np.divide(v, n[:, None], out=np.zeros_like(v), where=n[:, None] > 0)
    out[n == 0] = fallback
    return out


def _box_distance(q):
    """Signed distance of a box in folded coordinates ``q = |x − c| − r``, ``(n,)``."""
    return _norm(np.maximum(q, 0)) + np.minimum(q.max(axis=1), 0)


def _box_gradient(q):
    """Gradient of :func:`_box_distance` with respect to ``q``, ``(n, k)``.

    Outside it points away from the nearest box point; inside (and on the
    boundary) it is the unit normal of the nearest face.
    """
    pos = np.maximum(q, 0)
    out = _norm(pos)
    g = np.divide(pos, out[:, None], out=np.zeros_like(pos), where=out[:, None] > 0)
    inside = np.flatnonzero(out == 0)
    g[inside, q[inside].argmax(axis=1)] = 1.0
    return g


def _perpendicular(axis):
    """Two unit vectors completing the unit ``axis (3,)`` to an orthonormal frame."""
    u = np.cross(axis, np.eye(3)[np.argmin(np.abs(axis))])
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


class Ball(Geometry):
    """The ball ``|x − c| < r`` in any dimension (exact distance).

    Examples
    --------
    >>> Ball([0, 0, 0], 1.0)(np.array([[0.0, 0, 0]]))
    array([-1.])
    """

    def __init__(self, center: ArrayLike, radius: float) -> None:
        self.center = as_vector(center, "center")
        self.radius = as_positive(radius, "radius")
        self.dim = self.center.size
        self.bbox = np.array([self.center - self.radius, self.center + self.radius])

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return _norm(p - self.center) - self.radius

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        v = p - self.center
        return _normalized(v, _norm(v), np.eye(self.dim)[0])


class Box(Geometry):
    """The axis-aligned box ``lower < x < upper`` (exact inside and outside).

    Its ``2**d`` vertices are corners; in 3-D and up its 1-D edges are sharp
    features sampled by :meth:`feature_points`.
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        lo = as_vector(lower, "lower")
        hi = as_vector(upper, "upper", lo.size)
        if not (hi > lo).all():
            raise GeometryError(f"Box needs lower < upper in every axis, got {lo} and {hi}")
        self.dim = lo.size
        self.bbox = np.array([lo, hi])
        self._c, self._r = (lo + hi) / 2, (hi - lo) / 2

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return _box_distance(np.abs(p - self._c) - self._r)

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        g = _box_gradient(np.abs(p - self._c) - self._r)
        return g * np.where(p >= self._c, 1.0, -1.0)

    def corners(self):
        return np.array(list(itertools.product(*self.bbox.T)), dtype=np.float64)

    def edges(self):
        """The ``d 2**(d-1)`` 1-D edges as end-point pairs, ``(k, 2, d)``."""
        lo, hi = self.bbox
        out = []
        for k in range(self.dim):
            others = [(lo[j], hi[j]) for j in range(self.dim) if j != k]
            for rest in itertools.product(*others):
                a = np.insert(np.array(rest, dtype=float), k, lo[k])
                b = np.insert(np.array(rest, dtype=float), k, hi[k])
                out.append((a, b))
        return np.array(out, dtype=np.float64).reshape(-1, 2, self.dim)

    def feature_points(self, h):
        """Corners, plus points along every 1-D edge at spacing ≈ ``h`` when d ≥ 3.

        Parameters
        ----------
        h : float or callable
            Target spacing, or ``h(points) -> (n,)``.

        Returns
        -------
        (k, d) float
        """
        return np.vstack([self.corners(), samples(self.sharp_curves(h), h, self.dim)])

    def sharp_curves(self, h):
        """The 1-D edges as :class:`~ndmesh.geometry.features.Curve` (none in 2-D)."""
        if self.dim < 3:  # the 1-D edges of a rectangle are its faces, not features
            return []
        return [
            Curve(lambda t, a=a, b=b: a + t[:, None] * (b - a), float(np.linalg.norm(b - a)))
            for a, b in self.edges()
        ]

    def sharp_faces(self):
        """The 2-faces in 4-D and up (where two of its (d-1)-faces meet)."""
        if self.dim < 4:
            return []
        lo, hi = self.bbox
        out = []
        for i, j in itertools.combinations(range(self.dim), 2):
            others = [k for k in range(self.dim) if k not in (i, j)]
            span = np.zeros((2, self.dim))
            span[0, i], span[1, j] = hi[i] - lo[i], hi[j] - lo[j]
            for fixed in itertools.product(*[(lo[k], hi[k]) for k in others]):
                origin = lo.copy()
                origin[others] = fixed
                out.append((origin, span))
        return out

    def point_features(self, h):
        return self.corners()


class HalfSpace(Geometry):
    """The half-space ``normal · x < offset`` (exact distance, any dimension).

    It is unbounded, so its ``bbox`` is ``±UNBOUNDED`` (tightened on the axis
    the normal is aligned with, if any). It is meant to be intersected with a
    bounded shape, ``Box(...) & HalfSpace(...)``, whose bbox the intersection
    then uses.
    """

    def __init__(self, normal: ArrayLike, offset: float) -> None:
        n = as_vector(normal, "normal")
        scale = float(np.linalg.norm(n))
        if scale == 0:
            raise GeometryError("HalfSpace normal must be a nonzero vector")
        self.normal = n / scale
        self.offset = float(as_vector(offset, "HalfSpace offset", 1)[0]) / scale
        self.dim = n.size
        box = np.array([np.full(self.dim, -UNBOUNDED), np.full(self.dim, UNBOUNDED)])
        axis = np.flatnonzero(np.abs(self.normal) == 1.0)
        if axis.size and abs(self.offset) < UNBOUNDED:
            k = axis[0]
            box[0 if self.normal[k] < 0 else 1, k] = self.offset * self.normal[k]
        self.bbox = box

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return p @ self.normal - self.offset

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.broadcast_to(self.normal, p.shape).copy()


def _ellipsoid_closest(y, a, *, iterations=200):
    """Nearest points on the ellipsoid of semi-axes ``a (d,)`` to ``y (n, d) >= 0``.

    The nearest point is ``x_i = a_i² y_i / (a_i² + t)`` with ``t`` the
    largest root of ``F(t) = Σ (a_i y_i / (a_i² + t))² − 1``, which is convex
    and decreasing to the right of its last pole: Newton's method started
    left of the root (where ``F ≥ 0``) climbs to it monotonically. When ``y``
    lies in the plane of the smallest axis deep inside, the root falls below
    ``−a_min²`` and the nearest points leave that plane (medial axis).
    """
    a2 = a * a
    nz = y > 0
    masked = np.where(nz, a2, np.inf)
    m = np.argmin(masked, axis=1)
    am2 = masked[np.arange(len(y)), m]  # the last pole of F is at -am2
    rows = np.flatnonzero(np.isfinite(am2))
    t = np.full(len(y), -np.inf)
    t[rows] = -am2[rows] + a[m[rows]] * y[rows, m[rows]]  # one term alone gives F = 0
    # Newton on the still-unconverged rows, kept as compact arrays. Zero
    # components get a far pole so that their (zero) terms stay finite.
    a2r = np.where(nz[rows], a2, 2 * a2.max() + am2[rows, None])
    ay2, tr, amr = (a * y[rows]) ** 2, t[rows], am2[rows]
    for _ in range(iterations):
        frac = ay2 / (a2r + tr[:, None]) ** 2
        step = (frac.sum(axis=1) - 1) / (-2 * (frac / (a2r + tr[:, None])).sum(axis=1))
        tr -= step
        t[rows] = tr
        go = np.abs(step) > 1e-15 * (np.abs(tr) + amr)
        if not go.any():
            break
        rows, a2r, ay2, tr, amr = rows[go], a2r[go], ay2[go], tr[go], amr[go]
    k = int(np.argmin(a))
    deg = t < -a2[k]
    t = np.maximum(t, -a2[k])
    s = a2 + t[:, None]
    x = np.divide(a2 * y, s, out=np.zeros_like(y), where=nz)
    rest = ((np.delete(x[deg], k, axis=1) / np.delete(a, k)) ** 2).sum(axis=1)
    x[deg, k] = a[k] * np.sqrt(np.clip(1 - rest, 0, None))
    return x


class Ellipsoid(Geometry):
    """The ellipsoid ``Σ ((x − c)_k / a_k)² < 1`` in any dimension (exact distance).

    The nearest boundary point comes from a vectorised, monotone Newton
    solve of the Lagrange condition (see :func:`_ellipsoid_closest`), so the
    distance and gradient are exact up to rounding and one projection step
    lands on the surface.
    """

    def __init__(self, center: ArrayLike, semi_axes: ArrayLike) -> None:
        self.center = as_vector(center, "center")
        self.dim = self.center.size
        self.semi_axes = as_vector(semi_axes, "semi_axes", self.dim)
        if not (self.semi_axes > 0).all():
            raise GeometryError(f"semi_axes must be positive, got {self.semi_axes.tolist()}")
        self.bbox = np.array([self.center - self.semi_axes, self.center + self.semi_axes])

    def _parts(self, p):
        v = p - self.center
        y = np.abs(v)
        x = _ellipsoid_closest(y, self.semi_axes)
        inside = ((y / self.semi_axes) ** 2).sum(axis=1) < 1
        sign = np.where(inside, -1.0, 1.0)
        return v, y, x, sign

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        _, y, x, sign = self._parts(p)
        return sign * _norm(y - x)

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        # The unit normal at the nearest point, inside and outside alike: the
        # offset to it is parallel, but within rounding of the surface its
        # direction is noise.
        v, _, x, _ = self._parts(p)
        normal = x / self.semi_axes**2
        return normal / _norm(normal)[:, None] * np.where(v >= 0, 1.0, -1.0)


class Cylinder(Geometry):
    """A capped 3-D cylinder (exact distance inside and outside).

    Parameters
    ----------
    center : (3,) float
        Midpoint of the axis segment.
    axis : (3,) float
        Axis direction (normalised here).
    radius, height : float
        Radius and full length along the axis.

    Notes
    -----
    The distance is the 2-D box distance in (radial, axial) coordinates. The
    two rim circles are sharp features sampled by :meth:`feature_points`.
    """

    def __init__(self, center: ArrayLike, axis: ArrayLike, radius: float, height: float) -> None:
        self.center = as_vector(center, "center", 3)
        self.axis = as_unit(axis, "axis", 3)
        self.radius = as_positive(radius, "radius")
        self.height = as_positive(height, "height")
        self.dim = 3
        ext = 0.5 * self.height * np.abs(self.axis) + self.radius * np.sqrt(
            np.clip(1 - self.axis**2, 0, None)
        )
        self.bbox = np.array([self.center - ext, self.center + ext])
        self._frame = _perpendicular(self.axis)

    def _parts(self, p):
        v = p - self.center
        z = v @ self.axis
        w = v - z[:, None] * self.axis
        r = _norm(w)
        q = np.column_stack([r - self.radius, np.abs(z) - 0.5 * self.height])
        return z, w, r, q

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return _box_distance(self._parts(p)[3])

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        z, w, r, q = self._parts(p)
        gq = _box_gradient(q)
        e_r = _normalized(w, r, self._frame[0])
        e_z = np.where(z >= 0, 1.0, -1.0)[:, None] * self.axis
        return gq[:, :1] * e_r + gq[:, 1:] * e_z

    def feature_points(self, h):
        """Points on the two rim circles at spacing ≈ ``h``, ``(k, 3)``."""
        return samples(self.sharp_curves(h), h, 3)

    def sharp_curves(self, h):
        """The two rim circles, closed :class:`~ndmesh.geometry.features.Curve`."""
        u, v = self._frame
        rims = []
        for side in (-0.5, 0.5):
            c = self.center + side * self.height * self.axis

            def circle(t, c=c):
                a = 2 * np.pi * t[:, None]
                return c + self.radius * (np.cos(a) * u + np.sin(a) * v)

            rims.append(Curve(circle, 2 * np.pi * self.radius, closed=True))
        return rims

    def point_features(self, h):
        return np.empty((0, 3))


class Torus(Geometry):
    """A 3-D ring torus around the z axis through ``center`` (exact distance).

    Parameters
    ----------
    center : (3,) float
    major_radius : float
        Distance from the axis to the centre of the tube.
    minor_radius : float
        Tube radius, smaller than ``major_radius``.
    """

    def __init__(self, center: ArrayLike, major_radius: float, minor_radius: float) -> None:
        self.center = as_vector(center, "center", 3)
        self.major_radius = as_positive(major_radius, "major_radius")
        self.minor_radius = as_positive(minor_radius, "minor_radius")
        if self.minor_radius >= self.major_radius:
            raise GeometryError(
                f"Torus needs minor_radius < major_radius, got {self.minor_radius} "
                f">= {self.major_radius}"
            )
        self.dim = 3
        R, r = self.major_radius, self.minor_radius
        ext = np.array([R + r, R + r, r])
        self.bbox = np.array([self.center - ext, self.center + ext])

    def _parts(self, p):
        v = p - self.center
        rho = _norm(v[:, :2])
        q = np.column_stack([rho - self.major_radius, v[:, 2]])
        return v, rho, q, _norm(q)

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._parts(p)[3] - self.minor_radius

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        v, rho, q, n = self._parts(p)
        e_r = np.zeros_like(v)
        e_r[:, :2] = _normalized(v[:, :2], rho, [1.0, 0.0])
        gq = _normalized(q, n, [1.0, 0.0])
        return gq[:, :1] * e_r + gq[:, 1:] * np.array([0.0, 0.0, 1.0])
