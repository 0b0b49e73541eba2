"""The quality summary of a mesh: :func:`summary`, the :class:`QualityReport` record, its text table.

Everything here needs only numpy; the rich table, the histograms and the
picture are in :mod:`ndmesh.quality.report`.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import NdmeshError
from ..mesh import Mesh
from .measures import _metric_arrays

THRESHOLDS = {"q": (0.1, 0.3), "small": (5, 10, 15), "large": (165,)}
STATS = ("min", "p1", "p5", "mean", "p95", "p99", "max")
_PERCENTILES = (1, 5, 95, 99)
_NAMES = {
    "radius_ratio": "radius ratio q",
    "mean_ratio": "mean ratio η",
    "min_dihedral_deg": "min dihedral °",
    "max_dihedral_deg": "max dihedral °",
    "edge_ratio": "edge ratio",
    "radius_edge_ratio": "radius–edge R/lmin",
    "edge_length": "edge length / h",
}

# Side-by-side tables show the tail that matters: large values are bad for these.
_SIDE_STATS = {
    key: ("min", "mean", "p95", "p99", "max")
    for key in ("max_dihedral_deg", "edge_ratio", "radius_edge_ratio")
} | {"edge_length": ("min", "p5", "mean", "p95", "max")}


def stats(values: ArrayLike) -> dict[str, float]:
    """``min, p1, p5, mean, p95, p99, max`` of a non-empty array, as a dict of floats."""
    v = np.asarray(values, dtype=np.float64)
    p1, p5, p95, p99 = np.percentile(v, _PERCENTILES)
    values = (v.min(), p1, p5, v.mean(), p95, p99, v.max())
    return {k: float(x) for k, x in zip(STATS, values)}


@dataclass(frozen=True)
class QualityReport:
    """Quality statistics of one mesh (made by :func:`ndmesh.quality.summary`).

    Attributes
    ----------
    metrics : dict of str to dict
        Per metric (``radius_ratio``, ``mean_ratio``, ``min_dihedral_deg``,
        ``max_dihedral_deg``, ``edge_ratio``, ``radius_edge_ratio``) the
        statistics ``min, p1, p5, mean, p95, p99, max`` over the cells.
    edge_length : dict
        The same statistics of the unique edge lengths divided by ``h``.
    h : float
        The mesh size they are divided by (see :func:`summary`).
    counts : dict of str to int
        Cells below the q and dihedral thresholds, e.g. ``"dihedral < 10°"``.
    n_inverted, n_zero_volume : int
        Cells with negative volume, and with (relatively) zero volume.
    """

    dim: int
    n_vertices: int
    n_cells: int
    n_boundary_facets: int
    total_volume: float
    h: float
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)
    edge_length: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    n_inverted: int = 0
    n_zero_volume: int = 0

    def to_dict(self) -> dict[str, Any]:
        """A plain dict of numbers and strings (JSON-ready)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> QualityReport:
        """The report back from :meth:`to_dict` (or parsed JSON)."""
        return cls(**data)

    def to_json(self, *, indent: int | None = 2) -> str:
        """The report as a JSON string."""
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def line(self) -> str:
        """One line: ``q min 0.31 mean 0.93 | dihedral min 21.4° max 148.2° | 0 cells < 10°``."""
        q, lo, hi = (
            self.metrics[k]
            for k in ("radius_ratio", "min_dihedral_deg", "max_dihedral_deg")
        )
        angle = "angle" if self.dim == 2 else "dihedral"
        bad = self.counts.get("dihedral < 10°", 0)
        return (
            f"q min {q['min']:.2f} mean {q['mean']:.2f} | {angle} min {lo['min']:.1f}° "
            f"max {hi['max']:.1f}° | {bad} cells < 10°"
        )

    def __str__(self) -> str:
        return text_table(self)


def _fmt(x):
    if isinstance(x, (int, np.integer)):
        return f"{x:,}"
    if x != 0 and (abs(x) >= 1e5 or abs(x) < 1e-3):
        return f"{x:.3g}"
    return f"{x:#.4g}" if abs(x) < 10 else f"{x:.1f}"


def _header(r):
    angle = "angles" if r.dim == 2 else "dihedrals"
    return [
        ("mesh", "dimension", r.dim),
        ("mesh", "vertices", r.n_vertices),
        ("mesh", "cells", r.n_cells),
        ("mesh", "boundary facets", r.n_boundary_facets),
        ("mesh", "total volume", r.total_volume),
        ("mesh", "mesh size h", r.h),
        ("cells", "inverted", r.n_inverted),
        ("cells", "zero volume", r.n_zero_volume),
        *(("cells", k.replace("dihedral", angle), v) for k, v in r.counts.items()),
    ]


def _metric_rows(r):
    rows = [(k, r.metrics[k]) for k in _NAMES if k in r.metrics]
    return rows + [("edge_length", r.edge_length)]


def _name(key, dim):
    name = _NAMES[key]
    return name.replace("dihedral", "angle") if dim == 2 else name


def _facts(r):
    """Mesh counts and threshold counts as a few short lines."""
    angle = "angle" if r.dim == 2 else "dihedral"
    small = [
        f"< {k.split('< ')[1]}: {v:,}" for k, v in r.counts.items() if "dihedral <" in k
    ]
    large = [
        f"> {k.split('> ')[1]}: {v:,}" for k, v in r.counts.items() if "dihedral >" in k
    ]
    q = [f"{k}: {v:,}" for k, v in r.counts.items() if k.startswith("q ")]
    return [
        (
            f"{r.dim}-D mesh: {r.n_vertices:,} vertices, {r.n_cells:,} cells, "
            f"{r.n_boundary_facets:,} boundary facets"
        ),
        (
            f"total volume {_fmt(r.total_volume)}, mesh size h {_fmt(r.h)}; "
            f"{r.n_inverted:,} inverted, {r.n_zero_volume:,} zero-volume cells"
        ),
        f"cells with {', '.join(q)}",
        f"cells with {angle} {', '.join(small + large)}",
    ]


def text_table(report: QualityReport) -> str:
    """A plain-text table of one report (what ``str(report)`` shows)."""
    width = 20
    lines = [f"{'metric':<{width}}" + "".join(f"{s:>10}" for s in STATS)]
    for key, st in _metric_rows(report):
        vals = "".join(f"{_fmt(st[s]):>10}" for s in STATS)
        lines.append(f"{_name(key, report.dim):<{width}}{vals}")
    rule = "-" * len(lines[0])
    return "\n".join([rule, *_facts(report), rule, *lines, rule])


def summary(mesh: Mesh, *, h: float | None = None) -> QualityReport:
    """Quality statistics of a mesh, as a :class:`QualityReport`.

    Parameters
    ----------
    mesh : Mesh
    h : float, optional
        The mesh size the edge lengths are divided by (the ``h`` of
        :func:`ndmesh.generate`); defaults to ``mesh.info["h"]`` when that
        is a number (``generate`` records it, ``.npz`` and ``.vtu`` files
        keep it), else the mean edge length.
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
