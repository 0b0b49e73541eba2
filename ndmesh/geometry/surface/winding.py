"""The generalised winding number of a triangle surface, fast.

The winding number ``w(p)`` is the sum of the signed solid angles of the
triangles seen from ``p``, over 4π (Jacobson, Kavan and Sorkine-Hornung
2013). It is 1 inside and 0 outside a closed outward surface, counts the
shells around ``p`` when they overlap or nest, and varies smoothly across
small holes, so ``w ≥ 1/2`` is a robust inside test where ray parity and
pseudonormals fail.

:class:`WindingNumber` evaluates it in time about ``log m`` per point, as
Barill et al. (2018) do: a bounding-sphere tree over the triangles, and for
a cluster whose sphere is far from ``p`` (distance above ``beta`` radii)
the first-order far-field term, the solid angle of a dipole: the cluster's
summed vector area ``N`` placed at its area centroid ``c`` gives
``N · (c − p) / |c − p|³``. Near clusters are opened, and the triangles of
near leaves are summed exactly (Van Oosterom and Strackee's formula). The
traversal is vectorised over all (point, cluster) pairs of a tree level.

When libigl's Python bindings are installed (``pip install libigl``, the
``fast`` extra; MPL-2.0), its C++ ``fast_winding_number`` (the same method,
second order) answers instead: about 40 times faster.
"""

import numpy as np

from ...errors import require
from .tree import ranges, split_order

_LEAF = 8  # triangles per leaf at most
_BETA = 2.5  # a cluster is far when its centre is beyond _BETA radii
_BLOCK = 1 << 14  # query points per traversal block
_FOUR_PI = 4 * np.pi


def solid_angles(p, corners):
    """Signed solid angle of each triangle seen from each point, row by row.

    Parameters
    ----------
    p : (k, 3) float
    corners : (k, 3, 3) float

    Returns
    -------
    (k,) float
        In steradians; positive when ``p`` is behind the triangle (on the
        side opposite to its right-hand normal).
    """
    r = corners - p[:, None, :]
    ln = np.linalg.norm(r, axis=2)
    a, b, c = r[:, 0], r[:, 1], r[:, 2]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (
        ln[:, 0] * ln[:, 1] * ln[:, 2]
        + np.einsum("ij,ij->i", a, b) * ln[:, 2]
        + np.einsum("ij,ij->i", b, c) * ln[:, 0]
        + np.einsum("ij,ij->i", c, a) * ln[:, 1]
    )
    return 2 * np.arctan2(det, den)


def _libigl(backend):
    """The ``igl`` module for ``backend``, or None for the numpy code."""
    if backend not in ("auto", "numpy", "libigl"):
        raise ValueError(f"backend must be 'auto', 'numpy' or 'libigl', got {backend!r}")
    if backend == "numpy":
        return None
    if backend == "libigl":
        return require("igl", "fast")
    try:
        import igl
    except ImportError:
        return None
    return igl if hasattr(igl, "fast_winding_number") else None


class WindingNumber:
    """Fast generalised winding number of a triangle surface.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Any triangles: open, self-intersecting or overlapping shells are fine.
    beta : float
        Far-field acceptance: a cluster counts as far beyond ``beta`` times
        its radius. Larger is more accurate and slower.
    backend : {"auto", "numpy", "libigl"}
        "auto" takes libigl when it can be imported.

    Examples
    --------
    >>> v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    >>> f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> w = WindingNumber(v, f)(np.array([[0.1, 0.1, 0.1], [2.0, 2.0, 2.0]]))
    >>> np.round(w, 6).tolist()
    [1.0, 0.0]
    """

    def __init__(self, vertices, faces, *, beta=_BETA, backend="auto"):
        self._igl = _libigl(backend)
        if self._igl is not None:
            self._v = np.ascontiguousarray(vertices, dtype=np.float64)
            self._f = np.ascontiguousarray(faces, dtype=np.int64)
            self.backend = "libigl"
            return
        self.backend = "numpy"
        corners = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
        area_vec = 0.5 * np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        area = np.linalg.norm(area_vec, axis=1)
        cen = corners.mean(axis=1)
        order, start, stop, left = split_order(cen, _LEAF)
        self.corners = corners[order]
        self.start, self.stop, self.left = start, stop, left
        area_vec, area, cen = area_vec[order], area[order], cen[order]
        k = len(start)
        # Per node sums via prefix sums over the permuted triangles.
        def ranged(x):
            c = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
            return c[stop] - c[start]
        self.dipole = ranged(area_vec)  # (k, 3) summed vector area
        weight = ranged(area)
        count = stop - start
        mean = ranged(cen) / count[:, None]
        safe = weight > 0
        self.center = np.where(safe[:, None], ranged(area[:, None] * cen) /
                               np.where(safe, weight, 1.0)[:, None], mean)
        # Radius: farthest corner of the node's triangles from its centre.
        node_of = np.repeat(np.arange(k), count)
        tri = np.concatenate([np.arange(s, e) for s, e in zip(start, stop)])
        far = np.linalg.norm(self.corners[tri] - self.center[node_of, None, :], axis=2).max(1)
        self.radius = np.zeros(k)
        np.maximum.at(self.radius, node_of, far)
        self.beta = float(beta)

    def __call__(self, points):
        """Winding numbers ``(n,)`` at ``points (n, 3)``."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self._igl is not None:
            if len(p) == 0:
                return np.empty(0)
            return np.asarray(self._igl.fast_winding_number(self._v, self._f,
                                                            np.ascontiguousarray(p)))
        out = np.empty(len(p))
        for s in range(0, len(p), _BLOCK):
            out[s : s + _BLOCK] = self._block(p[s : s + _BLOCK])
        return out

    def _block(self, p):
        n = len(p)
        total = np.zeros(n)
        pt = np.arange(n)
        node = np.zeros(n, dtype=np.int64)
        while len(pt):
            r = self.center[node] - p[pt]
            d = np.linalg.norm(r, axis=1)
            far = d > self.beta * self.radius[node]
            if far.any():
                dip = np.einsum("ij,ij->i", self.dipole[node[far]], r[far]) / d[far] ** 3
                total += np.bincount(pt[far], dip, minlength=n)
            near = ~far
            leaf = near & (self.left[node] < 0)
            if leaf.any():
                lp, ln = pt[leaf], node[leaf]
                count = self.stop[ln] - self.start[ln]
                owner = np.repeat(lp, count)
                tri = ranges(self.start[ln], count)
                total += np.bincount(owner, solid_angles(p[owner], self.corners[tri]), minlength=n)
            inner = near & (self.left[node] >= 0)
            pt = np.repeat(pt[inner], 2)
            node = np.repeat(self.left[node[inner]], 2) + np.tile([0, 1], int(inner.sum()))
        return total / _FOUR_PI
