"""The edge-matrix arithmetic behind every cell metric (:mod:`ndmesh.quality`).

One batched inverse of each cell's edge matrix ``E`` (rows ``v_k - v_0``)
gives the barycentric gradients, from which the inradius, the circumradius
and the dihedral angles follow. :class:`_Cells` evaluates them for cells of
a mesh, :class:`_Simplices` for simplices given by coordinates; both work in
chunks so that temporaries stay small.
"""

import itertools
from functools import cached_property
from math import factorial

import numpy as np

from .. import linalg, simplices
from ..errors import NdmeshError
from ..simplices import regular_volume

ZERO_VOLUME = 1e-12  # |V| / (V_d l_max^d) at or below this: a zero-volume cell
# Edge ratio and radius–edge ratio of zero-volume cells, and the ceiling of both.
RATIO_CAP = 1e6
_CHUNK_FLOATS = 2**22  # about 32 MB per (chunk, d+1, d+1) temporary
_MIN_CHUNK = 1024


def _pairs(k):
    return np.array(list(itertools.combinations(range(k), 2)))


class _Cells:
    """Lazily computed geometry of one chunk of cells (internal).

    Arrays are coordinate-major, e.g. ``X[a, i]`` is coordinate ``a`` of
    vertex ``i`` for all cells, ``(m,)``: elementwise work then runs over long
    contiguous rows. Zero-volume cells get the identity as edge matrix, so the
    batched inverse never sees a singular matrix; their values are replaced.
    """

    def __init__(self, points, cells):
        self.points, self.cells = points, cells
        self.m, self.d = len(cells), points.shape[1]
        self.ij = _pairs(self.d + 1)

    @cached_property
    def X(self):
        X = np.ascontiguousarray(
            self.points[self.cells.T].transpose(2, 0, 1)
        )  # (d, d+1, m)
        if not np.isfinite(X).all():
            raise NdmeshError(
                "points contain NaN or inf; quality needs finite coordinates"
            )
        return X

    @cached_property
    def volume(self):
        return simplices.signed_volumes(self.points, self.cells)

    @cached_property
    def lengths2(self):
        """Squared edge lengths ``(d(d+1)/2, m)`` in ``combinations`` order."""
        X = self.X
        return np.stack([((X[:, i] - X[:, j]) ** 2).sum(axis=0) for i, j in self.ij])

    @cached_property
    def lmin_lmax(self):
        return np.sqrt(self.lengths2.min(axis=0)), np.sqrt(self.lengths2.max(axis=0))

    @cached_property
    def nonzero(self):
        """Cells whose volume is clearly non-zero (either orientation)."""
        scale = regular_volume(self.d) * self.lmin_lmax[1] ** self.d
        return np.abs(self.volume) > ZERO_VOLUME * scale

    @cached_property
    def valid(self):
        """Positively oriented cells of non-zero volume."""
        return self.nonzero & (self.volume > 0)

    @cached_property
    def gradients(self):
        """Barycentric gradients ``G[i, a]`` ``(d+1, d, m)``: ``∇λ_i`` per cell."""
        E = self.X[:, 1:] - self.X[:, :1]  # (a, k, m) = e_k[a]: entry (k, a) of row k = e_k
        if not self.nonzero.all():
            E = np.where(self.nonzero, E, np.eye(self.d)[:, :, None])
        G = np.empty((self.d + 1, self.d, self.m))
        G[1:] = linalg.inv_entrywise(E.transpose(1, 0, 2)).transpose(1, 0, 2)  # G[k+1, a] = (E^-1)[a, k]
        G[0] = -G[1:].sum(axis=0)
        return G

    @cached_property
    def grad_norms(self):
        return np.sqrt((self.gradients**2).sum(axis=1))  # (d+1, m)

    @cached_property
    def circumradius_nz(self):
        """``R`` from ``E x = ½|e_k|²``, ``x = Σ_k ∇λ_{k+1} ½|e_k|²`` (junk where zero)."""
        half = 0.5 * self.lengths2[: self.d]  # pairs (0, k) come first
        x = (self.gradients[1:] * half[:, None]).sum(axis=0)
        return np.sqrt((x**2).sum(axis=0))

    def inradius(self):
        return np.where(self.nonzero, 1.0 / self.grad_norms.sum(axis=0), 0.0)

    def circumradius(self):
        return np.where(self.nonzero, self.circumradius_nz, np.inf)

    def radius_ratio(self):
        rg = self.circumradius_nz * self.grad_norms.sum(axis=0)
        q = np.divide(self.d, rg, out=np.zeros(self.m), where=self.valid & (rg > 0))
        return np.minimum(q, 1.0)

    def mean_ratio(self):
        d, V = self.d, np.where(self.valid, self.volume, 0.0)
        total = np.maximum(self.lengths2.sum(axis=0), np.finfo(float).tiny)
        eta = d * (d + 1) / 2 * (V / regular_volume(d)) ** (2 / d) / total
        return np.minimum(eta, 1.0)

    def dihedral_cos(self):
        """Cosines ``(d(d+1)/2, m)``; bad cells get 1, …, 1, -1 (0°, …, 180°)."""
        G = self.gradients / self.grad_norms[:, None]
        cos = np.stack([-(G[i] * G[j]).sum(axis=0) for i, j in self.ij])
        bad = ~self.valid
        cos[:, bad] = 1.0
        cos[-1, bad] = -1.0
        return np.clip(cos, -1.0, 1.0, out=cos)

    def edge_ratio(self):
        lmin, lmax = self.lmin_lmax
        ok = (lmin > 0) & (lmax <= RATIO_CAP * lmin)
        return np.where(ok, lmax / np.where(ok, lmin, 1.0), RATIO_CAP)

    def radius_edge_ratio(self):
        lmin, R = self.lmin_lmax[0], self.circumradius_nz
        ok = self.nonzero & (R <= RATIO_CAP * lmin)
        return np.where(ok, R / np.where(ok, lmin, 1.0), RATIO_CAP)


class _Simplices(_Cells):
    """A chunk of simplices given by their vertex coordinates ``(m, d + 1, d)`` (internal).

    Same arithmetic as :class:`_Cells` (so the same bits), without the
    gather of points through cells: the sliver stage scores many trial
    simplices that exist only as coordinates.
    """

    def __init__(self, coords):
        self.coords = coords
        self.m, self.d = coords.shape[0], coords.shape[2]
        self.ij = _pairs(self.d + 1)

    @cached_property
    def X(self):
        X = np.ascontiguousarray(self.coords.transpose(2, 1, 0))  # (d, d+1, m)
        if not np.isfinite(X).all():
            raise NdmeshError("simplex coordinates contain NaN or inf")
        return X

    @cached_property
    def volume(self):
        return linalg.det(self.coords[:, 1:] - self.coords[:, :1]) / factorial(self.d)


def _simplex_chunks(coords):
    """Chunks of ``coords (..., d + 1, d)``, flattened to ``(m, d + 1, d)``."""
    coords = np.asarray(coords, dtype=np.float64)
    k, d = coords.shape[-2:]
    if k != d + 1 or d < 2:
        raise NdmeshError(f"simplex coordinates must have shape (..., d + 1, d), got {coords.shape}")
    flat = coords.reshape(-1, k, d)
    step = max(_MIN_CHUNK, _CHUNK_FLOATS // k**2)
    return [_Simplices(flat[start : start + step]) for start in range(0, len(flat), step)]


def _as_arrays(points, cells):
    if cells is None:
        if not hasattr(points, "cells"):
            raise NdmeshError("pass (points, cells) or a Mesh")
        points, cells = points.points, points.cells
    p = np.asarray(points, dtype=np.float64)
    c = np.asarray(cells)
    if p.ndim != 2 or p.shape[1] < 2 or c.ndim != 2 or c.shape[1] != p.shape[1] + 1:
        raise NdmeshError(
            f"quality needs points (n, d) with d >= 2 and cells (m, d + 1), "
            f"got {p.shape} and {c.shape}"
        )
    if c.size and c.dtype.kind not in "iu":
        raise NdmeshError(f"cells must be integer vertex indices, got dtype {c.dtype}")
    if c.size and (c.min() < 0 or c.max() >= len(p)):
        raise NdmeshError("cells refer to points that do not exist")
    return p, c


def _chunks(points, cells):
    p, c = _as_arrays(points, cells)
    step = max(_MIN_CHUNK, _CHUNK_FLOATS // (p.shape[1] + 1) ** 2)
    for start in range(0, len(c), step):
        yield _Cells(p, c[start : start + step])
