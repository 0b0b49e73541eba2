"""A simple polygon in 2-D with an exact signed distance."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import GeometryError
from .base import Geometry
from .points import distinct
from .tips import tip_groups, tip_points

_BLOCK = 1 << 20  # point-edge pairs handled per vectorised block


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def _segments_touch(a, b, c, d, tol):
    """Whether segments ``a-b`` and ``c-d`` (rows of ``(k, 2)`` arrays) meet."""
    e, f = b - a, d - c
    o1 = _cross(*e.T, *(c - a).T)
    o2 = _cross(*e.T, *(d - a).T)
    o3 = _cross(*f.T, *(a - c).T)
    o4 = _cross(*f.T, *(b - c).T)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)

    def on(o, x, s, t):  # x collinear with s-t and inside its bounding box
        lo, hi = np.minimum(s, t) - tol, np.maximum(s, t) + tol
        return (np.abs(o) <= tol) & ((x >= lo) & (x <= hi)).all(axis=1)

    return proper | on(o1, c, a, b) | on(o2, d, a, b) | on(o3, a, c, d) | on(o4, b, c, d)


def _check_simple(v):
    """Raise unless the closed polygon ``v (m, 2)`` has no self-intersection."""
    m = len(v)
    w = np.roll(v, -1, axis=0)
    scale = float(np.ptp(v, axis=0).max())
    tol = 1e-12 * scale**2
    rows = max(1, _BLOCK // m)
    for start in range(0, m, rows):
        i, j = np.meshgrid(np.arange(start, min(start + rows, m)), np.arange(m), indexing="ij")
        gap = (j - i) % m
        keep = (gap > 1) & (gap < m - 1) & (j > i)  # non-adjacent pairs, once each
        i, j = i[keep], j[keep]
        hit = _segments_touch(v[i], w[i], v[j], w[j], tol)
        if hit.any():
            k = np.flatnonzero(hit)[0]
            raise GeometryError(
                f"Polygon edges {i[k]} and {j[k]} intersect; the vertices must "
                "trace a simple (non-self-intersecting) polygon"
            )


class Polygon(Geometry):
    """A simple polygon in 2-D, vertices in either order (exact distance).

    The distance is the minimum over the edges of the point-segment distance,
    negative where the winding number is nonzero. The vertices are corners.

    Parameters
    ----------
    vertices : (m, 2) float
        At least 3 vertices; a repeated closing vertex is dropped.

    Examples
    --------
    >>> square = Polygon([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> square(np.array([[0.5, 0.5], [2.0, 0.5]]))
    array([-0.5,  1. ])
    """

    def __init__(self, vertices: ArrayLike) -> None:
        try:
            v = np.array(vertices, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GeometryError("Polygon vertices must be a numeric (m, 2) array") from exc
        if v.ndim != 2 or v.shape[1] != 2:
            raise GeometryError(f"Polygon vertices must have shape (m, 2), got {v.shape}")
        if not np.isfinite(v).all():
            raise GeometryError("Polygon vertices contain NaN or inf")
        if len(v) > 1 and (v[0] == v[-1]).all():
            v = v[:-1]
        if len(v) < 3:
            raise GeometryError(f"a Polygon needs at least 3 distinct vertices, got {len(v)}")
        e = np.roll(v, -1, axis=0) - v
        if (np.abs(e).max(axis=1) == 0).any():
            raise GeometryError("Polygon has repeated consecutive vertices (a zero-length edge)")
        area = 0.5 * _cross(*v.T, *np.roll(v, -1, axis=0).T).sum()
        if not abs(area) > 1e-14 * float(np.ptp(v, axis=0).max()) ** 2:
            raise GeometryError("Polygon has zero area: its vertices are collinear")
        _check_simple(v)
        self.vertices, self.dim = v, 2
        self.bbox = np.array([v.min(axis=0), v.max(axis=0)])
        self._e, self._ee = e, np.einsum("ij,ij->i", e, e)
        # Outward normals (used for the gradient of points exactly on an edge).
        n = np.column_stack([e[:, 1], -e[:, 0]]) / np.sqrt(self._ee)[:, None]
        self._normal = n if area > 0 else -n

    def _closest(self, p):
        """Offset to the nearest boundary point ``(n, 2)``, its edge, and insideness."""
        a, e, ee = self.vertices, self._e, self._ee
        diff = np.empty_like(p)
        edge = np.empty(len(p), dtype=np.intp)
        inside = np.empty(len(p), dtype=bool)
        rows = max(1, _BLOCK // len(a))
        for s in range(0, len(p), rows):
            q = p[s : s + rows]
            wx = q[:, :1] - a[:, 0]  # (n, m)
            wy = q[:, 1:] - a[:, 1]
            t = np.clip((wx * e[:, 0] + wy * e[:, 1]) / ee, 0.0, 1.0)
            dx, dy = wx - t * e[:, 0], wy - t * e[:, 1]
            j = np.argmin(dx * dx + dy * dy, axis=1)
            r = np.arange(len(q))
            diff[s : s + rows] = np.column_stack([dx[r, j], dy[r, j]])
            edge[s : s + rows] = j
            # Winding number: upward crossings left of the edge minus downward ones.
            ay, by = a[:, 1], a[:, 1] + e[:, 1]
            c = _cross(e[:, 0], e[:, 1], wx, wy)
            up = (ay <= q[:, 1:]) & (by > q[:, 1:]) & (c > 0)
            down = (by <= q[:, 1:]) & (ay > q[:, 1:]) & (c < 0)
            inside[s : s + rows] = up.sum(axis=1) != down.sum(axis=1)
        return diff, edge, inside

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        diff, _, inside = self._closest(p)
        return np.where(inside, -1.0, 1.0) * np.sqrt(np.einsum("ij,ij->i", diff, diff))

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        diff, edge, inside = self._closest(p)
        n = np.sqrt(np.einsum("ij,ij->i", diff, diff))
        g = np.divide(diff, n[:, None], out=np.zeros_like(diff), where=n[:, None] > 0)
        g *= np.where(inside, -1.0, 1.0)[:, None]
        g[n == 0] = self._normal[edge[n == 0]]
        return g

    def corners(self):
        return self.vertices.copy()

    def feature_points(self, h):
        """The corners, and the fixed fan of each corner sharper than 60° (:mod:`.tips`)."""
        pts = np.vstack([self.corners(), tip_points(self, h)])
        # A strip (or fan) that runs to the edges' ends ends on corners, or on another's points.
        return pts[distinct(pts, float(np.ptp(self.vertices, axis=0).max()))]

    def fixed_groups(self, h):
        """The fan and strip of each corner sharper than 60° (:func:`.tips.tip_groups`)."""
        return tip_groups(self, h)
