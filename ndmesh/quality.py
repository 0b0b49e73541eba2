"""Per-cell quality of simplex meshes in any dimension, and the mesh summary.

Everything comes from the edge matrix ``E`` of each cell (rows ``v_k - v_0``).
One batched inverse gives the barycentric gradients ``∇λ_i`` (rows of ``G``),
from which the inradius ``r = 1 / Σ|∇λ_i|`` and all dihedral angles
``cos θ_ij = -∇λ_i·∇λ_j / (|∇λ_i||∇λ_j|)`` follow; the same inverse solves
``E x = ½|e_k|²`` for the circumcentre offset ``x`` (``R = |x|``).

Conventions (see the README, "Quality"):

* ``radius_ratio`` is ``q = d·r/R`` in [0, 1], 1 for the regular simplex.
  VTK's ``radius_ratio`` is the inverse, ``1/q``.
* ``mean_ratio`` is ``η = [d(d+1)/2]·(|V|/V_d)^(2/d) / Σ l²`` in [0, 1].
* Inverted (negative volume) and zero-volume cells get ``q = η = 0`` and
  dihedral angles of 0° and 180°; no metric is ever NaN, none warns.
* A cell counts as zero-volume when ``|V| <= 1e-12 · V_d · l_max^d``.

Every function takes ``(points, cells)`` or a :class:`~ndmesh.mesh.Mesh`.
Large meshes are processed in chunks so that temporaries stay small.
"""

import itertools
from functools import cached_property
from math import factorial
from numbers import Real

import numpy as np

from . import linalg, simplices
from .simplices import regular_volume  # noqa: F401  (part of this module's API too)
from .errors import NdmeshError
from .report import THRESHOLDS, QualityReport, stats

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
        E = (self.X[:, 1:] - self.X[:, :1]).transpose(2, 1, 0)  # (m, k, a) = e_k[a]
        if not self.nonzero.all():
            E = np.where(self.nonzero[:, None, None], E, np.eye(self.d))
        G = np.empty((self.d + 1, self.d, self.m))
        G[1:] = linalg.inv(E).transpose(2, 1, 0)  # G[k+1, a] = (E^-1)[a, k]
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


def _per_cell(points, cells, method):
    parts = [getattr(chunk, method)() for chunk in _chunks(points, cells)]
    return np.concatenate(parts) if parts else np.zeros(0)


def signed_volume(points, cells=None):
    """Signed cell volumes ``(m,)`` (positive for positive orientation).

    Parameters
    ----------
    points : (n, d) float, or a Mesh
    cells : (m, d + 1) int
    """
    p, c = _as_arrays(points, cells)
    return simplices.signed_volumes(p, c)


def inradius(points, cells=None):
    """Inradius ``r = 1 / Σ|∇λ_i|`` ``(m,)``; 0 for zero-volume cells."""
    return _per_cell(points, cells, "inradius")


def circumradius(points, cells=None):
    """Circumradius ``(m,)`` from the linear solve; ``inf`` for zero-volume cells."""
    return _per_cell(points, cells, "circumradius")


def radius_ratio(points, cells=None):
    """Normalized radius ratio ``q = d·r/R`` ``(m,)`` in [0, 1] (1 = regular).

    Inverted and zero-volume cells give 0. This is the inverse of VTK's
    ``radius_ratio``.

    Parameters
    ----------
    points : (n, d) float, or a Mesh
    cells : (m, d + 1) int

    Examples
    --------
    >>> p = [[0, 0], [1, 0], [0.5, 3**0.5 / 2]]
    >>> round(float(radius_ratio(p, [[0, 1, 2]])[0]), 12)
    1.0
    """
    return _per_cell(points, cells, "radius_ratio")


def mean_ratio(points, cells=None):
    """Mean ratio (Knupp shape) ``η = [d(d+1)/2]·(|V|/V_d)^(2/d) / Σ l²`` ``(m,)``.

    In [0, 1], 1 for the regular simplex, 0 for inverted and zero-volume cells;
    VTK's ``aspect_frobenius`` is ``1/η`` and its tet ``shape`` is ``η``.
    """
    return _per_cell(points, cells, "mean_ratio")


def dihedral_angles(points, cells=None):
    """All ``d(d+1)/2`` dihedral angles per cell in degrees, ``(m, d(d+1)/2)``.

    Column ``k`` is the angle between the facets opposite vertices ``i < j``,
    the ``k``-th pair of ``itertools.combinations(range(d + 1), 2)``. In 2-D
    these are the triangle's angles (at the third vertex); in 3-D the angle sits
    on the edge joining the two other vertices. Inverted and zero-volume cells
    get 0° in every column except the last, which is 180°.

    Parameters
    ----------
    points : (n, d) float, or a Mesh
    cells : (m, d + 1) int
    """
    parts = [
        np.degrees(np.arccos(ch.dihedral_cos().T)) for ch in _chunks(points, cells)
    ]
    if parts:
        return np.concatenate(parts)
    d = _as_arrays(points, cells)[0].shape[1]
    return np.zeros((0, d * (d + 1) // 2))


def min_max_dihedral(points, cells=None):
    """Minimum and maximum dihedral angle per cell in degrees, two ``(m,)`` arrays.

    Inverted and zero-volume cells give 0° and 180°.
    """
    return _min_max(_chunks(points, cells))


def simplex_min_max_dihedral(coords):
    """:func:`min_max_dihedral` of simplices given as coordinates ``(..., d + 1, d)``.

    Returns two arrays of shape ``coords.shape[:-2]``.
    """
    lo, hi = _min_max(_simplex_chunks(coords))
    lead = np.shape(coords)[:-2]
    return lo.reshape(lead), hi.reshape(lead)


def _min_max(chunks):
    lo, hi = [], []
    for chunk in chunks:
        cos = chunk.dihedral_cos()
        lo.append(np.degrees(np.arccos(cos.max(axis=0))))
        hi.append(np.degrees(np.arccos(cos.min(axis=0))))
    if not lo:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(lo), np.concatenate(hi)


def edge_ratio(points, cells=None):
    """Longest over shortest edge ``(m,)``, >= 1 (misses slivers); capped at 1e6."""
    return _per_cell(points, cells, "edge_ratio")


def radius_edge_ratio(points, cells=None):
    """Circumradius over shortest edge ``R/l_min`` ``(m,)`` (TetGen ``-q``, CGAL).

    Regular values: 0.577 (2-D), 0.612 (3-D), 0.632 (4-D). Zero-volume cells,
    and values above it, give ``RATIO_CAP`` (1e6).
    """
    return _per_cell(points, cells, "radius_edge_ratio")


METRICS = (
    "radius_ratio",
    "mean_ratio",
    "min_dihedral_deg",
    "max_dihedral_deg",
    "edge_ratio",
    "radius_edge_ratio",
    "volume",
)


def _all_metrics(chunk):
    lo_hi = chunk.dihedral_cos()
    return {
        "zero_volume": ~chunk.nonzero,
        "radius_ratio": chunk.radius_ratio(),
        "mean_ratio": chunk.mean_ratio(),
        "min_dihedral_deg": np.degrees(np.arccos(lo_hi.max(axis=0))),
        "max_dihedral_deg": np.degrees(np.arccos(lo_hi.min(axis=0))),
        "edge_ratio": chunk.edge_ratio(),
        "radius_edge_ratio": chunk.radius_edge_ratio(),
        "volume": chunk.volume,
    }


def metrics(points, cells=None):
    """Every per-cell metric in one pass: a dict of ``(m,)`` float64 arrays.

    Keys: ``radius_ratio``, ``mean_ratio``, ``min_dihedral_deg``,
    ``max_dihedral_deg``, ``edge_ratio``, ``radius_edge_ratio``, ``volume``.
    """
    return {k: v for k, v in _metric_arrays(points, cells).items() if k in METRICS}


def simplex_metrics(coords):
    """:func:`metrics` of simplices given as coordinates ``(m, d + 1, d)``."""
    parts = [_all_metrics(chunk) for chunk in _simplex_chunks(coords)]
    if not parts:
        return {k: np.zeros(0) for k in METRICS}
    return {k: np.concatenate([p[k] for p in parts]) for k in METRICS}


def _metric_arrays(points, cells):
    parts = [_all_metrics(chunk) for chunk in _chunks(points, cells)]
    if not parts:
        return {k: np.zeros(0) for k in (*METRICS, "zero_volume")}
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def cell_arrays(points, cells=None):
    """The per-cell arrays attached to VTU/NPZ files: a dict of ``(m,)`` float64.

    Keys: ``radius_ratio`` (ndmesh convention, 1 = ideal; VTK's is the inverse),
    ``mean_ratio``, ``min_dihedral_deg``, ``max_dihedral_deg``, ``volume``
    (signed).
    """
    m = metrics(points, cells)
    keys = (
        "radius_ratio",
        "mean_ratio",
        "min_dihedral_deg",
        "max_dihedral_deg",
        "volume",
    )
    return {k: m[k] for k in keys}


def summary(mesh, *, h=None):
    """Quality statistics of a mesh, as a :class:`QualityReport`.

    Parameters
    ----------
    mesh : Mesh
    h : float, optional
        Target edge length for the edge-length statistics; defaults to
        ``mesh.info["h"]`` when that is a number, else the mean edge length.
    """
    if not hasattr(mesh, "cells"):
        raise NdmeshError(f"summary needs a Mesh, got {type(mesh).__name__}")
    if len(mesh.cells) == 0:
        raise NdmeshError("the mesh has no cells; there is no quality to summarise")
    m = _metric_arrays(mesh.points, mesh.cells)
    zero = m.pop("zero_volume")
    e = mesh.edges()
    lengths = np.sqrt(((mesh.points[e[:, 0]] - mesh.points[e[:, 1]]) ** 2).sum(axis=1))
    if h is None:
        h = mesh.info.get("h")
        usable = (
            isinstance(h, Real) and not isinstance(h, bool) and np.isfinite(h) and h > 0
        )
        h = float(h) if usable else float(lengths.mean())
    elif not (isinstance(h, Real) and np.isfinite(h) and h > 0):
        raise NdmeshError(f"h must be a positive number, got {h!r}")
    q, lo, hi = m["radius_ratio"], m["min_dihedral_deg"], m["max_dihedral_deg"]
    counts = {f"q < {t:g}": int((q < t).sum()) for t in THRESHOLDS["q"]}
    counts |= {f"dihedral < {t:g}°": int((lo < t).sum()) for t in THRESHOLDS["small"]}
    counts |= {f"dihedral > {t:g}°": int((hi > t).sum()) for t in THRESHOLDS["large"]}
    return QualityReport(
        dim=mesh.dim,
        n_vertices=len(mesh.points),
        n_cells=len(mesh.cells),
        n_boundary_facets=len(mesh.boundary_facets()),
        total_volume=float(np.abs(m["volume"]).sum()),
        h=float(h),
        metrics={k: stats(v) for k, v in m.items() if k != "volume"},
        edge_length=stats(lengths / h),
        counts=counts,
        n_inverted=int((~zero & (m["volume"] < 0)).sum()),
        n_zero_volume=int(zero.sum()),
    )
