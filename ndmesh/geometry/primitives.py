"""Primitive shapes with exact (or stated) signed distances, in any dimension."""

import itertools

import numpy as np

from ..errors import GeometryError
from .base import Geometry


def _vector(v, name, dim=None):
    a = np.array(v, dtype=np.float64).reshape(-1)
    if a.size == 0 or (dim is not None and a.size != dim) or not np.isfinite(a).all():
        want = f"{dim} finite numbers" if dim else "a finite vector"
        raise GeometryError(f"{name} must be {want}, got {v!r}")
    return a


def _positive(x, name):
    x = float(x)
    if not np.isfinite(x) or x <= 0:
        raise GeometryError(f"{name} must be positive and finite, got {x}")
    return x


class Ball(Geometry):
    """The ball ``|x − c| < r`` in any dimension (exact distance).

    Examples
    --------
    >>> Ball([0, 0, 0], 1.0)(np.array([[0.0, 0, 0]]))
    array([-1.])
    """

    def __init__(self, center, radius):
        self.center = _vector(center, "center")
        self.radius = _positive(radius, "radius")
        self.dim = self.center.size
        self.bbox = np.array([self.center - self.radius, self.center + self.radius])

    def distance(self, p):
        return np.sqrt(((p - self.center) ** 2).sum(axis=1)) - self.radius

    def gradient(self, p):
        v = p - self.center
        n = np.sqrt((v**2).sum(axis=1))[:, None]
        return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


class Box(Geometry):
    """The axis-aligned box ``lower < x < upper`` (exact inside and outside).

    Its ``2**d`` vertices are corners (fixed mesh points).
    """

    def __init__(self, lower, upper):
        lo = _vector(lower, "lower")
        hi = _vector(upper, "upper", lo.size)
        if not (hi > lo).all():
            raise GeometryError(f"Box needs lower < upper in every axis, got {lo} and {hi}")
        self.dim = lo.size
        self.bbox = np.array([lo, hi])
        self._c, self._r = (lo + hi) / 2, (hi - lo) / 2

    def _q(self, p):
        return np.abs(p - self._c) - self._r

    def distance(self, p):
        q = self._q(p)
        outside = np.sqrt((np.maximum(q, 0) ** 2).sum(axis=1))
        return outside + np.minimum(q.max(axis=1), 0)

    def gradient(self, p):
        q = self._q(p)
        s = np.where(p >= self._c, 1.0, -1.0)
        pos = np.maximum(q, 0)
        n = np.sqrt((pos**2).sum(axis=1))[:, None]
        g = np.divide(pos, n, out=np.zeros_like(pos), where=n > 0)
        inside = n[:, 0] == 0
        k = q[inside].argmax(axis=1)
        g[inside] = 0
        g[np.flatnonzero(inside), k] = 1
        return g * s

    def corners(self):
        return np.array(list(itertools.product(*self.bbox.T)), dtype=np.float64)
