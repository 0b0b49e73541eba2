"""Any level set ``f(x) = 0`` (negative inside) as a geometry."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import GeometryError
from .base import Geometry, check_bbox
from .features import Curve, _h_values, polyline, samples, size_key, tightened
from .implicit_features import detected, newton, scale
from .points import as_points, kd_tree, spaced

_FD_STEP = np.finfo(float).eps ** (1 / 3)
TWINS = 0.3  # times h: found corners closer than this are one


class Implicit(Geometry):
    """The domain ``f(x) < 0`` for a vectorised function ``f``.

    The distance is the first-order estimate ``f / |∇f|`` (exact for a true
    signed distance, scale invariant otherwise) and the gradient the unit
    normal ``∇f / |∇f|``, so the Newton projection ``p -= d ∇d / |∇d|²`` is
    exactly Newton's method on ``f``. Where ``|∇f|`` vanishes the estimate is
    capped at the bounding-box diagonal (sign kept) and the gradient is 0.

    Parameters
    ----------
    f : callable
        ``f(points (n, d)) -> (n,)``, negative inside.
    bbox : (2, d) float
        ``[lower, upper]`` box containing the domain.
    gradient : callable, optional
        ``gradient(points (n, d)) -> (n, d)``, the gradient of ``f``. Central
        differences with step ``eps^(1/3)`` times the box size by default.
    corners : (k, d) float, optional
        Sharp corners of the surface: they are fixed mesh vertices.
    edges : list of (k_i, d) float, optional
        Sharp edges as polylines on the surface (closed when the last point
        equals the first): sampled at spacing about h as fixed mesh vertices,
        their end points corners. Given corners or edges are the features:
        nothing is looked for.
    features : {"auto", None}, default "auto"
        ``"auto"`` finds the sharp features from ``f`` at each mesh size h
        when no ``corners`` or ``edges`` are given (2-D and 3-D; see
        :mod:`.implicit_features`): creases where the gradient jumps (edges),
        points where three or more sheets meet or, in 2-D, two (corners), and
        singular points where ``∇f`` vanishes on the surface (cusps, a
        cone's apex). On a smooth surface it finds nothing and costs a few
        per cent of the mesh's time. ``None`` looks for nothing, and the
        mesh rounds sharp features off; so does a 4-D shape, for which no
        search is made (give its ``corners`` and ``edges``).

    Examples
    --------
    >>> disk = Implicit(lambda p: (p**2).sum(axis=1) - 1, [[-1, -1], [1, 1]])
    >>> disk(np.array([[0.5, 0.0]]))
    array([-0.75])
    """

    def __init__(self, f: Callable[[NDArray[np.float64]], ArrayLike], bbox: ArrayLike, *,
                 gradient: Callable[[NDArray[np.float64]], ArrayLike] | None = None,
                 corners: ArrayLike | None = None, edges: Sequence[ArrayLike] | None = None,
                 features: str | None = "auto") -> None:
        if not callable(f):
            raise GeometryError(f"Implicit needs a callable f(points) -> (n,), got {f!r}")
        if gradient is not None and not callable(gradient):
            raise GeometryError("Implicit gradient must be a callable (points) -> (n, d)")
        self.f, self._user_gradient = f, gradient
        self.bbox = check_bbox(bbox)
        self.dim = self.bbox.shape[1]
        extent = np.ptp(self.bbox, axis=0)
        self._step = _FD_STEP * float(extent.max())
        self._cap = float(np.linalg.norm(extent))
        d = self.dim
        if not (features is None or (isinstance(features, str) and features == "auto")):
            raise GeometryError(f'Implicit features must be None or "auto", got {features!r}')
        given = corners is not None or edges is not None
        self.auto = features == "auto" and not given and d in (2, 3)
        self._memo = None  # (constant size, (points, curves)) found at it
        self._corners = np.empty((0, d)) if corners is None else as_points(corners, d, "corners")
        self._edges = [] if edges is None else [_polyline(e, d) for e in edges]
        ends = [e.at(np.array([0.0, 1.0])) for e in self._edges if not e.closed]
        self._points = np.unique(np.vstack([self._corners, *ends]), axis=0) if ends else self._corners

    def _f(self, p):
        raw = np.asarray(self.f(p))
        if raw.dtype.kind not in "fiu":
            raise GeometryError(
                f"the implicit function returned {raw.dtype} values; it must return real numbers, "
                "negative inside (a boolean inside test is not a distance)"
            )
        v = raw.astype(np.float64)
        if v.shape != (len(p),):
            raise GeometryError(
                f"the implicit function returned shape {v.shape}, expected ({len(p)},): "
                f"it must map (n, {self.dim}) points to (n,) values"
            )
        if not np.isfinite(v).all():
            i = int(np.flatnonzero(~np.isfinite(v))[0])
            what = "NaN" if np.isnan(v[i]) else f"{v[i]:+}"
            raise GeometryError(
                f"the implicit function returned {what} at {p[i].tolist()}: it must be finite "
                "everywhere in the bounding box"
            )
        return v

    def _user_grad(self, p):
        g = np.asarray(self._user_gradient(p), dtype=np.float64)
        if g.shape != p.shape:
            raise GeometryError(
                f"the implicit gradient returned shape {g.shape}, expected {p.shape}"
            )
        return g

    def _f_and_grad(self, p):
        """``f (n,)`` and ``∇f (n, d)``, from one call of ``f`` when differencing."""
        n, d = p.shape
        if self._user_gradient is not None:
            return self._f(p), self._user_grad(p)
        shifts = self._step * np.vstack([np.zeros(d), np.eye(d), -np.eye(d)])
        v = self._f((p[None, :, :] + shifts[:, None, :]).reshape(-1, d)).reshape(2 * d + 1, n)
        return v[0], ((v[1 : d + 1] - v[d + 1 :]) / (2 * self._step)).T

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        f, g = self._f_and_grad(p)
        gn = np.sqrt(np.einsum("ij,ij->i", g, g))
        d = np.sign(f) * self._cap
        ok = np.abs(f) < self._cap * gn  # also False for NaN, which stays NaN in d
        d[ok] = f[ok] / gn[ok]
        return d

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        g = self._user_grad(p) if self._user_gradient is not None else self._f_and_grad(p)[1]
        gn = np.sqrt(np.einsum("ij,ij->i", g, g))[:, None]
        return np.divide(g, gn, out=np.zeros_like(g), where=gn > 0)

    def _features(self, h):
        """``(points (k, d), curves)``: the given features, or those found at ``h``."""
        if not self.auto:
            return self._points, self._edges
        key = size_key(h)
        if self._memo is None or self._memo[0] != key:
            corners, lines = detected(self, h)
            curves = [_polyline(x, self.dim, onto=self._onto) for x in lines]
            points = np.vstack([corners, *[x[[0, -1]] for x in lines if not np.array_equal(x[0], x[-1])]])
            h0 = scale(self, h)  # twins (a corner and chain ends on it) are one, the corner first
            keep = spaced(points, TWINS * _h_values(h, points)) if len(points) else np.zeros(0, dtype=np.int64)
            twins, points = np.delete(points, keep, axis=0), points[keep]
            gap = kd_tree(points).query(twins)[0] if len(twins) else np.zeros(0)  # kept below gap / TWINS
            self._memo = (key, (points, curves), [_radius(x, h0) for x in lines], (twins, gap))
        return self._memo[1]

    def merged_features(self, h):
        """Found corners closer than ``TWINS·h`` to another (a chain's end on a corner,
        within rounding, is the corner), and the size below which they stay apart."""
        if not self.auto:
            return super().merged_features(h)
        self._features(h)
        twins, gap = self._memo[3]
        far = gap > 1e-6 * _h_values(h, twins)
        return twins[far], gap[far] / TWINS

    def _onto(self, x):
        return newton(self, x, 4)

    def corners(self):
        """The given corners, or (``features="auto"``) those found at the last size asked."""
        if self.auto:
            return self._memo[1][0] if self._memo is not None else np.empty((0, self.dim))
        return self._points

    def point_features(self, h):
        return self._features(h)[0]

    def sharp_curves(self, h):
        return list(self._features(h)[1])

    def feature_points(self, h):
        points, curves = self._features(h)
        if not self.auto:
            return np.vstack([points, samples(curves, h, self.dim)])
        # found curves are sampled closer where they bend tightly (chords sag by 0.04 h);
        # a sample within TWINS·h of a corner (a chain's end beside it) is the corner
        along = [samples([c], tightened(h, r), self.dim) for c, r in zip(curves, self._memo[2])]
        out = np.vstack([points, *along])
        return out[spaced(out, TWINS * _h_values(h, out))] if len(out) else out

    def __repr__(self):
        return f"Implicit({getattr(self.f, '__name__', 'f')}, dim={self.dim})"


def _radius(x, h):
    """The smallest radius of curvature of the polyline ``x (k, d)``, from the circles
    through its consecutive points at least h/10 apart (inf for a straight one)."""
    a, b, c = x[:-2], x[1:-1], x[2:]
    ab, bc, ca = (np.linalg.norm(u, axis=1) for u in (b - a, c - b, a - c))
    cross = np.linalg.norm(np.cross(b - a, c - a), axis=-1) if x.shape[1] == 3 else np.zeros(len(a))
    ok = (ab > 0.1 * h) & (bc > 0.1 * h) & (cross > 0)
    return float((ab * bc * ca / (2 * np.where(ok, cross, 1.0)))[ok].min()) if ok.any() else np.inf


def _polyline(points, d, onto=None):
    """An edge ``(k, d)`` as a :class:`~.features.Curve`, closed if it ends where it starts;
    ``onto`` maps the points along its chords onto the surface."""
    x = as_points(points, d, "an edge's points")
    if len(x) < 2:
        raise GeometryError(f"an edge needs at least 2 points, got {len(x)}")
    closed = bool(np.allclose(x[0], x[-1]))
    curve = polyline(x, closed=closed)
    if curve is None:
        raise GeometryError("an edge has zero length: its points coincide")
    if onto is not None:
        return Curve(lambda t: onto(curve.at(t)), curve.length, closed)
    return curve
