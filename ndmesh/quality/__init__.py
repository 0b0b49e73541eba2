"""Mesh quality: per-cell measures, their statistics, and reports.

- :mod:`.measures`: per-cell radius ratio, mean ratio, dihedral angles, ...
  (the arithmetic is in :mod:`.cellmath`);
- :mod:`.statistics`: :func:`summary` of a mesh, the :class:`QualityReport`
  record and its text table;
- :mod:`.report`: rich tables, histograms and pictures (the ``viz`` extra).

The measures and the summary are importable from here:
``ndmesh.quality.radius_ratio(mesh)``, ``ndmesh.quality.summary(mesh)``.
"""

from .measures import (
    METRICS,
    RATIO_CAP,
    ZERO_VOLUME,
    cell_arrays,
    circumradius,
    dihedral_angles,
    edge_ratio,
    inradius,
    mean_ratio,
    metrics,
    min_max_dihedral,
    radius_edge_ratio,
    radius_ratio,
    regular_volume,
    signed_volume,
    simplex_metrics,
    simplex_min_max_dihedral,
)
from .statistics import THRESHOLDS, QualityReport, stats, summary, text_table

__all__ = [
    "METRICS",
    "RATIO_CAP",
    "ZERO_VOLUME",
    "QualityReport",
    "THRESHOLDS",
    "cell_arrays",
    "circumradius",
    "dihedral_angles",
    "edge_ratio",
    "inradius",
    "mean_ratio",
    "metrics",
    "min_max_dihedral",
    "radius_edge_ratio",
    "radius_ratio",
    "regular_volume",
    "signed_volume",
    "simplex_metrics",
    "simplex_min_max_dihedral",
    "stats",
    "summary",
    "text_table",
]
