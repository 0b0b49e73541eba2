"""Per-cell quality of simplex meshes in any dimension.

Everything comes from the edge matrix ``E`` of each cell (rows ``v_k - v_0``).
One batched inverse gives the barycentric gradients ``∇λ_i`` (rows of ``G``),
from which the inradius ``r = 1 / Σ|∇λ_i|`` and all dihedral angles
``cos θ_ij = -∇λ_i·∇λ_j / (|∇λ_i||∇λ_j|)`` follow; the same inverse solves
``E x = ½|e_k|²`` for the circumcentre offset ``x`` (``R = |x|``).

Conventions (see docs/quality.md):

* ``radius_ratio`` is ``q = d·r/R`` in [0, 1], 1 for the regular simplex.
  VTK's ``radius_ratio`` is the inverse, ``1/q``.
* ``mean_ratio`` is ``η = [d(d+1)/2]·(|V|/V_d)^(2/d) / Σ l²`` in [0, 1].
* Inverted (negative volume) and zero-volume cells get ``q = η = 0`` and
  dihedral angles of 0° and 180°; no metric is ever NaN, none warns.
* A cell counts as zero-volume when ``|V| <= 1e-12 · V_d · l_max^d``.

Every function takes ``(points, cells)`` or a :class:`~ndmesh.mesh.Mesh`.
Large meshes are processed in chunks so that temporaries stay small; the
arithmetic itself is in :mod:`ndmesh.cellmath`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import simplices
from ..mesh import Mesh
from ..simplices import regular_volume  # noqa: F401  (part of this module's API too)
from . import cellmath
from .cellmath import _as_arrays, _chunks, _simplex_chunks

ZERO_VOLUME, RATIO_CAP = cellmath.ZERO_VOLUME, cellmath.RATIO_CAP  # part of this module's API

Points = Mesh | ArrayLike  # (n, d) float points, or a Mesh (then cells is None)
PerCell = NDArray[np.float64]  # (m,) one value per cell


def _per_cell(points, cells, method):
    parts = [getattr(chunk, method)() for chunk in _chunks(points, cells)]
    return np.concatenate(parts) if parts else np.zeros(0)


def signed_volume(points: Points, cells: ArrayLike | None = None) -> PerCell:
    """Signed cell volumes ``(m,)`` (positive for positive orientation).

    Parameters
    ----------
    points : (n, d) float, or a Mesh
    cells : (m, d + 1) int
    """
    p, c = _as_arrays(points, cells)
    return simplices.signed_volumes(p, c)


def inradius(points: Points, cells: ArrayLike | None = None) -> PerCell:
    """Inradius ``r = 1 / Σ|∇λ_i|`` ``(m,)``; 0 for zero-volume cells."""
    return _per_cell(points, cells, "inradius")


def circumradius(points: Points, cells: ArrayLike | None = None) -> PerCell:
    """Circumradius ``(m,)`` from the linear solve; ``inf`` for zero-volume cells."""
    return _per_cell(points, cells, "circumradius")


def radius_ratio(points: Points, cells: ArrayLike | None = None) -> PerCell:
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


def mean_ratio(points: Points, cells: ArrayLike | None = None) -> PerCell:
    """Mean ratio (Knupp shape) ``η = [d(d+1)/2]·(|V|/V_d)^(2/d) / Σ l²`` ``(m,)``.

    In [0, 1], 1 for the regular simplex, 0 for inverted and zero-volume cells;
    VTK's ``aspect_frobenius`` is ``1/η`` and its tet ``shape`` is ``η``.
    """
    return _per_cell(points, cells, "mean_ratio")


def dihedral_angles(points: Points, cells: ArrayLike | None = None) -> NDArray[np.float64]:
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


def min_max_dihedral(points: Points, cells: ArrayLike | None = None) -> tuple[PerCell, PerCell]:
    """Minimum and maximum dihedral angle per cell in degrees, two ``(m,)`` arrays.

    Inverted and zero-volume cells give 0° and 180°.
    """
    return _min_max(_chunks(points, cells))


def simplex_min_max_dihedral(coords: ArrayLike) -> tuple[PerCell, PerCell]:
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


def edge_ratio(points: Points, cells: ArrayLike | None = None) -> PerCell:
    """Longest over shortest edge ``(m,)``, >= 1 (misses slivers); capped at 1e6."""
    return _per_cell(points, cells, "edge_ratio")


def radius_edge_ratio(points: Points, cells: ArrayLike | None = None) -> PerCell:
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


def _all_metrics(chunk, keys=None):
    """The metrics of one chunk (those in ``keys`` only, if given)."""
    want = set(METRICS) | {"zero_volume"} if keys is None else set(keys)
    out = {}
    if "zero_volume" in want:
        out["zero_volume"] = ~chunk.nonzero
    if "radius_ratio" in want:
        out["radius_ratio"] = chunk.radius_ratio()
    if "mean_ratio" in want:
        out["mean_ratio"] = chunk.mean_ratio()
    if {"min_dihedral_deg", "max_dihedral_deg"} & want:
        lo_hi = chunk.dihedral_cos()
        out["min_dihedral_deg"] = np.degrees(np.arccos(lo_hi.max(axis=0)))
        out["max_dihedral_deg"] = np.degrees(np.arccos(lo_hi.min(axis=0)))
    if "edge_ratio" in want:
        out["edge_ratio"] = chunk.edge_ratio()
    if "radius_edge_ratio" in want:
        out["radius_edge_ratio"] = chunk.radius_edge_ratio()
    if "volume" in want:
        out["volume"] = chunk.volume
    return out


def metrics(points: Points, cells: ArrayLike | None = None) -> dict[str, PerCell]:
    """Every per-cell metric in one pass: a dict of ``(m,)`` float64 arrays.

    Keys: ``radius_ratio``, ``mean_ratio``, ``min_dihedral_deg``,
    ``max_dihedral_deg``, ``edge_ratio``, ``radius_edge_ratio``, ``volume``.
    """
    return {k: v for k, v in _metric_arrays(points, cells).items() if k in METRICS}


def simplex_metrics(coords: ArrayLike, keys: Iterable[str] = METRICS) -> dict[str, PerCell]:
    """:func:`metrics` of simplices given as coordinates ``(m, d + 1, d)``.

    ``keys`` (a subset of :data:`METRICS`) limits the work to those metrics.
    """
    parts = [_all_metrics(chunk, keys) for chunk in _simplex_chunks(coords)]
    if not parts:
        return {k: np.zeros(0) for k in keys}
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def _metric_arrays(points, cells):
    parts = [_all_metrics(chunk) for chunk in _chunks(points, cells)]
    if not parts:
        return {k: np.zeros(0) for k in (*METRICS, "zero_volume")}
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def cell_arrays(points: Points, cells: ArrayLike | None = None) -> dict[str, PerCell]:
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
