"""One metric code for every tool: the table row of a mesh, through ``ndmesh.quality``.

Cells are first oriented (TetGen and gmsh use the opposite orientation
convention from ndmesh; orientation is not quality) and unused vertices are
dropped. Every statistic then comes from :func:`ndmesh.quality.summary` and
the per-cell functions of :mod:`ndmesh.quality`; the geometric fidelity from
:mod:`validation.fidelity`.
"""

import numpy as np

Q_BINS = np.linspace(0.0, 1.0, 51)
ANGLE_BINS = np.linspace(0.0, 90.0, 91)
ROUND_OFF = 1e-12  # relative errors below this are round-off and count as 0


def prepared(points, cells):
    """``(Mesh, n_flipped)``: the mesh with positively oriented cells, unused points dropped."""
    from ndmesh.mesh import Mesh
    from ndmesh.simplices import compacted, oriented, signed_volumes

    points = np.asarray(points, dtype=np.float64)
    cells = np.asarray(cells, dtype=np.int64)
    flipped = int((signed_volumes(points, cells) < 0).sum())
    p, c = compacted(points, oriented(points, cells))
    return Mesh(p, c), flipped


def row(points, cells, *, h, exact_volume, fidelity_args):
    """Every statistic of one mesh, as a JSON-ready dict.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    h : float
        The case's target edge length (edge-length statistics).
    exact_volume : float
    fidelity_args : dict
        Keyword arguments of :func:`validation.fidelity.hausdorff` except the mesh.
    """
    from ndmesh import quality

    from .fidelity import hausdorff

    mesh, flipped = prepared(points, cells)
    s = quality.summary(mesh, h=h)
    q, lo, hi = (s.metrics[k] for k in ("radius_ratio", "min_dihedral_deg", "max_dihedral_deg"))
    volume = float(quality.signed_volume(mesh).sum())
    error = (volume - exact_volume) / exact_volume
    fid = hausdorff(mesh.points, mesh.boundary_facets(), **fidelity_args)
    scale = float(np.abs(mesh.points).max())
    fid = {k: (v if v > ROUND_OFF * scale else 0.0) for k, v in fid.items()}
    q_cells = quality.radius_ratio(mesh)
    lo_cells, _ = quality.min_max_dihedral(mesh)
    return {
        "vertices": s.n_vertices,
        "cells": s.n_cells,
        "q_min": q["min"],
        "q_p1": q["p1"],
        "q_mean": q["mean"],
        "eta_mean": s.metrics["mean_ratio"]["mean"],
        "dihedral_min": lo["min"],
        "dihedral_max": hi["max"],
        "below_10": s.counts["dihedral < 10°"],
        "volume_error": error if abs(error) > ROUND_OFF else 0.0,
        "hausdorff": fid["hausdorff"],
        "hausdorff_parts": fid,
        "inverted_after_orienting": s.n_inverted,
        "zero_volume": s.n_zero_volume,
        "flipped_orientation": flipped,
        "edge_length_over_h": {k: s.edge_length[k] for k in ("min", "mean", "max")},
        "hist": {
            "q": np.histogram(q_cells, Q_BINS)[0].tolist(),
            "dihedral": np.histogram(np.clip(lo_cells, 0, 90), ANGLE_BINS)[0].tolist(),
        },
    }
