"""Quality pictures and tables that need the viz extra: rich tables, histograms, pictures.

Each imports its library when called (``pip install 'ndmesh[viz]'``). Files
are written to a temporary name in the target folder and then renamed, so no
half-written file remains.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import NdmeshError, require
from ..mesh import Mesh
from .statistics import (
    _SIDE_STATS,
    STATS,
    THRESHOLDS,
    QualityReport,
    _facts,
    _fmt,
    _header,
    _metric_rows,
    _name,
)

if TYPE_CHECKING:  # rich loads when a table is made
    import rich.table

PathLike = str | os.PathLike[str]


def rich_table(
    reports: Sequence[QualityReport], labels: Sequence[str] | None = None
) -> rich.table.Table:
    """A ``rich.table.Table`` for one report, or several side by side.

    One report gives rows of metrics and columns of statistics; several give
    one column per report (labelled by ``labels``) so meshes can be compared.
    """
    rich_table_mod = require("rich.table", "viz")
    reports = list(reports)
    labels = list(labels) if labels else [f"mesh {i + 1}" for i in range(len(reports))]
    if len(reports) == 1:
        return _rich_single(rich_table_mod.Table, reports[0], labels[0])
    table = rich_table_mod.Table(title="ndmesh quality", show_lines=False)
    table.add_column("")
    for label in labels:
        table.add_column(label, justify="right")
    head = [_header(r) for r in reports]
    for i, (section, name, _) in enumerate(head[0]):
        table.add_row(
            name,
            *(_fmt(h[i][2]) for h in head),
            end_section=i + 1 < len(head[0]) and head[0][i + 1][0] != section,
        )
    table.add_section()
    rows = [_metric_rows(r) for r in reports]
    for i, (key, _) in enumerate(rows[0]):
        shown = _SIDE_STATS.get(key, ("min", "p1", "p5", "mean", "max"))
        for j, s in enumerate(shown):
            table.add_row(
                f"{_name(key, reports[0].dim)} {s}",
                *(_fmt(r[i][1][s]) for r in rows),
                end_section=j == len(shown) - 1,
            )
    return table


def _rich_single(Table, report, label):
    table = Table(
        title=f"ndmesh quality: {label}",
        caption="\n".join(_facts(report)),
        caption_justify="left",
    )
    table.add_column("metric")
    for s in STATS:
        table.add_column(s, justify="right")
    for key, st in _metric_rows(report):
        table.add_row(_name(key, report.dim), *(_fmt(st[s]) for s in STATS))
    return table


def _atomic(path, save):
    """Call ``save(tmp_path)`` on a temp file beside ``path``, then rename it."""
    from ..io.atomic import atomic_path

    with atomic_path(os.fspath(path)) as tmp:
        save(tmp)


def write_text(path: PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""

    def save(tmp):
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)

    _atomic(path, save)


def histograms(
    path: PathLike,
    arrays: Sequence[dict[str, NDArray[np.float64]]],
    labels: Sequence[str] | None = None,
    *,
    bins: int = 50,
) -> None:
    """Save histograms of q and of the min and max dihedral angles to ``path``.

    Parameters
    ----------
    path : str or Path
        Image file (``.png``, ``.svg``, ``.pdf``).
    arrays : list of dict
        One :func:`ndmesh.quality.cell_arrays` dict per mesh; several are
        overlaid and labelled.
    labels : list of str, optional
    bins : int
        Bins per histogram. The count axis is logarithmic so that a handful of
        slivers stays visible; dotted lines mark q = 0.1, 0.3 and 10°, 165°.
    """
    require("matplotlib", "viz")
    from matplotlib.figure import Figure

    arrays = list(arrays)
    labels = list(labels) if labels else [f"mesh {i + 1}" for i in range(len(arrays))]
    panels = [
        ("radius_ratio", "radius ratio q (1 = regular)", (0.0, 1.0)),
        ("min_dihedral_deg", "min dihedral angle per cell (°)", (0.0, 180.0)),
        ("max_dihedral_deg", "max dihedral angle per cell (°)", (0.0, 180.0)),
    ]
    fig = Figure(figsize=(13, 4), layout="constrained")
    for ax, (key, title, span) in zip(fig.subplots(1, 3), panels):
        edges = np.linspace(*span, bins + 1)
        for a, label in zip(arrays, labels):
            ax.hist(
                np.clip(a[key], *span),
                bins=edges,
                histtype="step",
                linewidth=1.5,
                label=f"{label} (n={len(a[key]):,})",
            )
        for t in THRESHOLDS["q"] if key == "radius_ratio" else (10, 165):
            ax.axvline(t, color="0.6", linestyle=":", linewidth=1)
        ax.set_yscale("log")
        ax.set_ylim(bottom=0.5)  # a single cell still shows
        ax.set_xlim(*span)
        ax.set_xlabel(title)
        ax.set_ylabel("cells")
        ax.grid(True, which="major", alpha=0.3)
    fig.axes[0].legend(loc="upper left", fontsize="small")
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".") or "png"
    _atomic(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=110))


def picture(
    path: PathLike,
    mesh: Mesh,
    arrays: dict[str, NDArray[np.float64]] | None = None,
    *,
    worst: float = 0.002,
    window_size: tuple[int, int] = (1200, 900),
) -> None:
    """Save an off-screen pyvista picture of a 3-D (or 2-D) mesh, coloured by q.

    A 3-D mesh is clipped through the middle (the cells with centres at
    ``x < centre`` are kept whole) in front of its faint outline; the worst
    ``worst`` fraction of all cells by radius ratio (at least one) is drawn in
    red wherever it lies.

    Parameters
    ----------
    path : str or Path
        ``.png`` file.
    mesh : Mesh
    arrays : dict, optional
        :func:`ndmesh.quality.cell_arrays` of ``mesh``, if already computed.
    """
    pv = require("pyvista", "viz")
    if mesh.dim not in (2, 3):
        raise NdmeshError(
            f"pictures are for 2-D and 3-D meshes; this mesh is {mesh.dim}-D"
        )
    if arrays is None:
        from .measures import cell_arrays

        arrays = cell_arrays(mesh)
    q = np.asarray(arrays["radius_ratio"])
    grid = mesh.to_pyvista()
    grid.cell_data["radius_ratio"] = q
    n_bad = max(1, round(worst * len(q)))
    order = np.argsort(q, kind="stable")
    bad = grid.extract_cells(order[:n_bad])
    quiet = getattr(pv, "vtk_verbosity", None)  # pyvista >= 0.45
    # VTK logs a harmless "bad X server connection" before it falls back to EGL.
    with quiet("off") if quiet else contextlib.nullcontext():
        plotter = pv.Plotter(
            off_screen=True, window_size=list(window_size), lighting="three lights"
        )
        shown = grid
        if mesh.dim == 3:
            shown = grid.clip(normal="x", origin=mesh.points.mean(axis=0), crinkle=True)
            outline = grid.extract_surface(algorithm="dataset_surface")
            plotter.add_mesh(outline, color="lightgrey", opacity=0.12)
        plotter.add_mesh(
            shown,
            scalars="radius_ratio",
            cmap="viridis",
            clim=(0, 1),
            show_edges=True,
            edge_color="#303030",
            line_width=0.5,
            scalar_bar_args={
                "title": "radius ratio q",
                "vertical": True,
                "position_x": 0.86,
                "position_y": 0.2,
            },
        )
        plotter.add_mesh(
            bad,
            color="red",
            show_edges=True,
            edge_color="black",
            line_width=2,
            label=f"worst {n_bad} {'cell' if n_bad == 1 else 'cells'} (q <= {q[order[n_bad - 1]]:.2f})",
        )
        plotter.add_legend(bcolor="white", size=(0.3, 0.06), loc="upper left")
        plotter.view_xy()
        if mesh.dim == 3:
            plotter.camera.azimuth = 40
            plotter.camera.elevation = 25
        plotter.reset_camera()
        plotter.camera.zoom(1.25)
        try:
            _atomic(path, plotter.screenshot)
        finally:
            plotter.close()
