"""Signed distance sampled on a regular grid, cubic B-spline interpolated.

The samples are turned into tensor-product cubic B-spline coefficients once
(``scipy.ndimage.spline_filter`` after a cubic extrapolation of the data
beyond the grid edge, which keeps the boundary cells fourth-order), so the interpolant passes through every
sample, is C² and has an analytic gradient. Evaluation gathers the ``4**d``
coefficients around each point and contracts them axis by axis, vectorised
over blocks of points.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from ..errors import GeometryError
from .base import Geometry, check_bbox

_PAD = 8  # extrapolated samples per side before the spline prefilter
_BLOCK = 1 << 14  # points evaluated per vectorised block
_MAX_SAMPLES = 200_000_000  # memory guard of Grid.from_geometry


def _extrapolated(a, axis):
    """``a`` with ``_PAD`` cubic-extrapolated samples added at both ends of ``axis``."""
    x = -np.arange(1.0, _PAD + 1)  # ghost positions before nodes 0, 1, 2, 3
    lag = np.ones((_PAD, 4))
    for m, k in itertools.permutations(range(4), 2):
        lag[:, m] *= (x - k) / (m - k)
    a = np.moveaxis(a, axis, 0)
    head = np.tensordot(lag, a[:4], axes=(1, 0))[::-1]
    tail = np.tensordot(lag, a[::-1][:4], axes=(1, 0))
    return np.moveaxis(np.concatenate([head, a, tail]), 0, axis)


def _coefficients(values):
    """B-spline coefficients with one ghost layer per side, ``(n1 + 2, ...)``."""
    ext = values
    for axis in range(values.ndim):
        ext = _extrapolated(ext, axis)
    c = ndimage.spline_filter(ext, order=3, mode="mirror", output=np.float64)
    return np.ascontiguousarray(c[tuple(slice(_PAD - 1, _PAD + n + 1) for n in values.shape)])


def _weights(t):
    """Cubic B-spline weights of the 4 neighbours and their t-derivatives.

    ``t (n, d)`` in [0, 1] gives two ``(n, d, 4)`` arrays.
    """
    t2 = t * t
    t3 = t2 * t
    s = 1.0 - t
    w = np.empty(t.shape + (4,))
    w[..., 0] = s * s * s / 6
    w[..., 1] = 0.5 * t3 - t2 + 2 / 3
    w[..., 2] = -0.5 * t3 + 0.5 * t2 + 0.5 * t + 1 / 6
    w[..., 3] = t3 / 6
    dw = np.empty_like(w)
    dw[..., 0] = -0.5 * s * s
    dw[..., 1] = 1.5 * t2 - 2 * t
    dw[..., 2] = -1.5 * t2 + t + 0.5
    dw[..., 3] = 0.5 * t2
    return w, dw


def _contract(a, w):
    """Sum the last axis of ``a (n, ..., 4)`` against ``w (n, 4)``, ``(n, ...)``."""
    n = len(a)
    return np.matmul(a.reshape(n, -1, 4), w[:, :, None]).reshape(a.shape[:-1])


class Grid(Geometry):
    """A signed distance (negative inside) given by samples on a regular grid.

    Parameters
    ----------
    values : (n1, ..., nd) float
        Samples at the grid nodes ``lower + i * (upper - lower) / (n - 1)``;
        at least 4 per axis.
    bbox : (2, d) float
        ``[lower, upper]`` of the grid (first and last nodes).

    Notes
    -----
    Points outside the grid are clamped to it: the distance there is
    ``max(d(q), 0) + |p − q|`` with ``q`` the nearest grid point, so they are
    outside. Give the grid a margin of a few cells around the domain so that
    this is continuous. ``bbox`` is shrunk to the negative samples plus two
    cells; ``grid_bbox`` keeps the full grid.

    Examples
    --------
    >>> from ndmesh import Ball
    >>> g = Grid.from_geometry(Ball([0, 0], 1.0), 0.1)
    >>> bool(abs(g(np.array([[1.0, 0.0]]))[0]) < 1e-3)
    True
    """

    def __init__(self, values: ArrayLike, bbox: ArrayLike) -> None:
        try:
            v = np.array(values, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GeometryError("Grid values must be a numeric array") from exc
        self.grid_bbox = check_bbox(bbox)
        d = self.grid_bbox.shape[1]
        if v.ndim != d:
            raise GeometryError(f"Grid values must be a {d}-D array for a {d}-D bbox, got {v.shape}")
        if min(v.shape) < 4:
            raise GeometryError(f"Grid needs at least 4 samples per axis, got shape {v.shape}")
        if not np.isfinite(v).all():
            raise GeometryError("Grid values contain NaN or inf")
        neg = v < 0
        if not neg.any():
            raise GeometryError("Grid values have no negative sample: the domain is empty")
        self.dim, self.values = d, v
        self.values.flags.writeable = False
        n = np.array(v.shape)
        self.spacing = np.ptp(self.grid_bbox, axis=0) / (n - 1)
        coef = _coefficients(v)
        self._coef = coef.ravel()
        strides = np.array(coef.strides) // coef.itemsize
        self._offsets = np.array(list(itertools.product(range(4), repeat=d))) @ strides
        self._strides, self._n = strides, n
        lo, hi = np.empty(d, dtype=np.intp), np.empty(d, dtype=np.intp)
        for k in range(d):
            idx = np.flatnonzero(neg.any(axis=tuple(j for j in range(d) if j != k)))
            lo[k], hi[k] = max(idx[0] - 2, 0), min(idx[-1] + 2, n[k] - 1)
        self.bbox = self.grid_bbox[0] + np.array([lo, hi]) * self.spacing

    @classmethod
    def from_geometry(cls, geom: Geometry, shape_or_spacing: float | Sequence[int],
                      *, pad: int = 3) -> Grid:
        """Sample ``geom`` on a grid covering its bbox plus ``pad`` cells per side.

        Parameters
        ----------
        geom : Geometry
        shape_or_spacing : float, int or sequence of int
            A float is the grid spacing; an int or a tuple of ints the number
            of samples per axis (padding included).
        pad : int
            Extra cells outside ``geom.bbox`` on each side.

        Returns
        -------
        Grid
        """
        if not isinstance(geom, Geometry):
            raise GeometryError(f"from_geometry needs a Geometry, got {type(geom).__name__}")
        d, box = geom.dim, geom.bbox
        ext = np.ptp(box, axis=0)
        arg = np.asarray(shape_or_spacing)
        if arg.ndim == 0 and np.issubdtype(arg.dtype, np.floating):
            s = float(arg)
            if not (np.isfinite(s) and s > 0):
                raise GeometryError(f"grid spacing must be positive and finite, got {s}")
            n = np.ceil(ext / s - 1e-9).astype(np.int64) + 1 + 2 * pad
            step = np.full(d, s)
        elif np.issubdtype(arg.dtype, np.integer) and arg.ndim <= 1:
            n = np.broadcast_to(arg, (d,)).astype(np.int64) if arg.size in (1, d) else None
            if n is None or (n < 2 * pad + 4).any():
                raise GeometryError(
                    f"grid shape must be {d} integers >= {2 * pad + 4}, got {arg.tolist()}"
                )
            step = ext / (n - 1 - 2 * pad)
        else:
            raise GeometryError("shape_or_spacing must be a float spacing or integer shape")
        if np.prod(n.astype(float)) > _MAX_SAMPLES:
            raise GeometryError(f"a grid of shape {n.tolist()} is too large; use a coarser one")
        lower = box.mean(axis=0) - 0.5 * (n - 1) * step
        values = np.empty(int(np.prod(n)))
        for s in range(0, values.size, 1 << 20):
            idx = np.unravel_index(np.arange(s, min(s + (1 << 20), values.size)), n)
            values[s : s + len(idx[0])] = geom(lower + np.column_stack(idx) * step)
        return cls(values.reshape(n), [lower, lower + (n - 1) * step])

    def _interpolate(self, q, with_gradient):
        """Interpolant (and gradient) at points ``q (n, d)`` inside the grid."""
        value = np.empty(len(q))
        grad = np.empty(q.shape) if with_gradient else None
        for s in range(0, len(q), _BLOCK):
            u = (q[s : s + _BLOCK] - self.grid_bbox[0]) / self.spacing
            i0 = np.clip(np.floor(u).astype(np.intp), 0, self._n - 2)
            w, dw = _weights(u - i0)  # (m, d, 4)
            base = sum(i0[:, k] * self._strides[k] for k in range(self.dim))
            block = self._coef[base[:, None] + self._offsets]
            parts = {None: block.reshape((len(u),) + (4,) * self.dim)}
            for k in reversed(range(self.dim)):
                new = {key: _contract(a, w[:, k]) for key, a in parts.items()}
                if with_gradient:
                    new[k] = _contract(parts[None], dw[:, k])
                parts = new
            value[s : s + _BLOCK] = parts[None]
            if with_gradient:
                grad[s : s + _BLOCK] = np.column_stack([parts[k] for k in range(self.dim)])
        if with_gradient:
            grad /= self.spacing
        return value, grad

    def _clamped(self, p):
        q = np.clip(p, self.grid_bbox[0], self.grid_bbox[1])
        off = p - q
        return q, off, np.sqrt(np.einsum("ij,ij->i", off, off))

    def distance(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        q, _, out = self._clamped(p)
        d = self._interpolate(q, False)[0]
        o = out > 0
        d[o] = np.maximum(d[o], 0) + out[o]
        return d

    def gradient(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        q, off, out = self._clamped(p)
        d, g = self._interpolate(q, True)
        o = np.flatnonzero(out > 0)
        go = np.where((off[o] == 0) & (d[o] > 0)[:, None], g[o], 0.0)
        g[o] = go + off[o] / out[o, None]
        return g

    def __repr__(self):
        return f"Grid(shape={self.values.shape}, dim={self.dim})"
