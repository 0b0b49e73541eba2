"""Write ``results.json``, ``REPORT.md`` and one histogram PNG per case.

The report is made from the JSON alone, so ``python -m validation
--report-only`` can redraw it. Every file is written to a temporary name in
the output folder and then renamed.
"""

import json
import os

import numpy as np

from . import tables


def atomic_write(path, data):
    """Write the text ``data`` to ``path`` all or nothing (temp file beside it, then rename)."""
    from ndmesh.io.atomic import atomic_path

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(data)


def write_json(path, results):
    atomic_write(path, json.dumps(results, indent=1, ensure_ascii=False, default=plain) + "\n")


def plain(x):
    """JSON fallback for numpy scalars and arrays (anything else as text)."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


_STYLE = {  # ndmesh stands out: thick black; its sliver-free baseline dashed
    "ndmesh": {"color": "black", "linewidth": 2.4, "zorder": 5},
    "ndmesh-baseline": {"color": "0.45", "linewidth": 1.8, "linestyle": "--"},
}


def histogram_png(case, path):
    """Overlaid histograms of q and of the minimum dihedral angle, log count axis."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from .measure import ANGLE_BINS, Q_BINS

    fig = Figure(figsize=(11, 4), constrained_layout=True)
    axes = fig.subplots(1, 2)
    angle = "minimum angle" if case["dim"] == 2 else "minimum dihedral angle"
    for ax, key, bins, xlabel in ((axes[0], "q", Q_BINS, "radius ratio q"), (axes[1], "dihedral", ANGLE_BINS, f"{angle} per cell (°)")):
        for r in case["rows"]:
            if r.get("status") == "ok":
                counts = np.asarray(r["hist"][key], float)
                style = _STYLE.get(r["tool"], {"linewidth": 1.3})
                ax.stairs(np.where(counts > 0, counts, np.nan), bins, label=r["label"], baseline=None, **style)
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("cells")
        ax.set_xlim(bins[0], bins[-1])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle(case["title"])
    from ndmesh.io.atomic import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")


LICENSES = """\
**Licences.** TetGen is AGPL-3.0: only this `validation/` package imports it
(in `validation/tools/tetgen_tool.py`, run in a worker subprocess), never
`ndmesh/`. pytetwild (fTetWild) is MPL-2.0; gmsh is GPL-2.0-or-later;
Triangle is free for non-commercial use only. None of them is a dependency
of `ndmesh` itself; they are the optional `validate` extra."""

METHOD = """\
**Method.** Every tool runs in its own subprocess (one thread:
`OMP_NUM_THREADS=1`, gmsh `General.NumThreads=1`, pytetwild `num_threads=1`)
with a timeout; a tool that is missing, fails, crashes or times out is a row
saying so. ndmesh runs first with its defaults (`ndmesh.generate(domain, h)`);
each peer's size parameter is then calibrated so that its cell count is within
±20 % of ndmesh's (first guess, then rescaled by the count ratio, at most
{max_runs} runs; the run closest to ndmesh's count is reported, the percentage
next to the cell count is its difference). TetGen and pytetwild get the same
input surface (below each table: gmsh's surface mesh of the exact shape at
edge length h, every vertex on the exact surface; the nut: the file's
triangles); TetGen and Triangle are also given the point inside a hole. gmsh
builds the shape in its OCC kernel and meshes its own surface (the nut: the
STL's triangles, kept). Times are the
meshing call alone (gmsh: geometry and `generate`), single runs on a shared
2-core machine, so they are noisy.

All statistics come from one code, `ndmesh.quality`, after orienting every
cell positively (TetGen and pytetwild use the opposite orientation; that is
not a quality defect): radius ratio q = d·r/R (min, 1st percentile, mean),
mean ratio η, dihedral angles (2-D: the triangle angles), the cells with a
dihedral angle below 10°. The volume error is (V_mesh − V_exact)/V_exact
(the nut: against the volume enclosed by the input file). The Hausdorff
distance is symmetric: the larger of max |sdf| over dense samples of the
mesh's boundary facets (the nut: exact distance to the input triangles) and
the max over dense samples of the exact surface (corners and edges included)
of the exact distance to the mesh boundary. The best value of each column is
in bold."""


def markdown(results):
    """The whole REPORT.md text."""
    meta = results["meta"]
    m = meta["machine"]
    lines = [
        "# ndmesh validation: the same cases with ndmesh, TetGen, pytetwild, gmsh and Triangle",
        "",
        f"Generated {meta['date']} by `{meta['command']}` ({meta['mode']} mode, timeout {meta['timeout']:g} s "
        f"per run, {meta['elapsed']:.0f} s in all).",
        *(f"Cases {', '.join(u['cases'])} re-run {u['date']} by `{u['command']}`, all tools."
          for u in meta.get("updates", [])),
        "",
        f"Machine: {m['cpu_count']} CPUs ({m['cpu']}), {m['ram_gib']:.1f} GiB RAM, {m['platform']}, Python {m['python']}.",
        "",
        "| package | version |",
        "|---|---|",
        *(f"| {k} | {v} |" for k, v in meta["versions"].items()),
        "",
        LICENSES,
        "",
        METHOD.format(max_runs=meta["max_runs"]),
        "",
        "## Headline: min dihedral angle, mean q (time)",
        "",
    ]
    for dim in (3, 2, 4):
        table = tables.headline(results, dim)
        if table:
            lines += ["2-D (minimum triangle angle):" if dim == 2 else f"{dim}-D:", "", table, ""]
    losses = tables.losses(results)
    lines += ["## Where ndmesh does not win", ""]
    lines += [f"- **{col}**: {cases}" for col, cases in losses.items()] or ["- ndmesh wins every column of every case."]
    lines.append("")
    for case in results["cases"]:
        lines += [
            f"## {case['title']}",
            "",
            f"Exact volume {case['exact_volume']:.6g}; target {case['target_cells']:,} cells (ndmesh's count).",
            "",
            tables.case_table(case),
            "",
            *tables.verdict(case),
            "",
            f"![q and minimum dihedral angle histograms, {case['title']}]({case['name']}.png)",
            "",
            "Options used:",
            "",
            *tables.options_lines(case),
            "",
        ]
    return "\n".join(lines)


def write(results, out_dir, *, plots=True):
    """Write ``results.json``, the PNGs and ``REPORT.md`` into ``out_dir``; returns the report path."""
    os.makedirs(out_dir, exist_ok=True)
    write_json(os.path.join(out_dir, "results.json"), results)
    if plots:
        for case in results["cases"]:
            histogram_png(case, os.path.join(out_dir, f"{case['name']}.png"))
    path = os.path.join(out_dir, "REPORT.md")
    atomic_write(path, markdown(results))
    return path
