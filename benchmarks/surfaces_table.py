"""The markdown of the surface benchmark (:mod:`benchmarks.surfaces`) from its results.

``results`` is a list of ``(facts, rows)``, one per model: ``facts`` from
:func:`benchmarks.surfaces.model`, each row a run record with the measures
of :func:`benchmarks.surface_fidelity.measured`.
"""

import os
import platform

import numpy as np

from .surface_fidelity import SMOOTH, SPACING

SHOWN = 110  # characters of an error shown in the table


def _g(x, fmt):
    return "—" if x is None else ("∞" if x == float("inf") else format(x, fmt))


def _features(feat, h):
    if feat is None:
        return "— | — | —"
    false = "—" if "false_creases" not in feat else f"{feat['false_creases']} ({feat['false_to_input'] / h:.2f})"
    return (f"{feat['input_to_edges'] / h:.2f} | {_g(feat['hausdorff'] / h, '.2f')} "
            f"({_g(feat['input_to_mesh'] / h, '.2f')}, {_g(feat['mesh_to_input'] / h, '.2f')}) | {false}")


def _smooth(fid, h):
    return "—" if "smooth" not in fid else f"{fid['smooth'] / h:.3f} ({fid['smooth_area']:.0%})"


def row(facts, r):
    """One run as a table row."""
    h, diag = facts["h"], facts["diag"]
    head = f"| {facts['model']} | {r['tool']} "
    if r["status"] != "ok":
        error = r.get("error", "").replace(facts["path"] + ": ", "")
        error = error if len(error) <= SHOWN else error[:SHOWN] + " …"
        return (head + f"| {r['status']}: {error} | | | | | | | | | | | | "
                f"{_g(r.get('wall'), '.1f')} | {_g(r.get('rss_mb'), '.0f')} |")
    fid = r["fidelity"]
    valid = "✓" if r["valid"] else "✗ " + ", ".join(r["failed"])
    warned = f" ({len(r['info']['warnings'])} warnings)" if r["info"].get("warnings") else ""
    return (head + f"| ok{warned} | {r['cells']} (×{r['ratio']:.2f}) | {valid} | {r['min_dihedral']:.1f}° "
            f"| {r['q_mean']:.3f} | {r['volume_error']:+.1e} | {fid['hausdorff'] / h:.3f} "
            f"| {fid['hausdorff'] / diag:.1e} | {_smooth(fid, h)} | {_features(r['features'], h)} "
            f"| {r['seconds']:.1f} "
            f"| {r['rss_mb']:.0f} |")


def _span(values, fmt, unit=""):
    values = [v for v in values if v is not None]
    return f"{_g(min(values), fmt)}–{_g(max(values), fmt)}{unit}" if values else "—"


def summary(tool, results):
    """One tool's runs over every model as a table row."""
    pairs = [(facts["h"], r) for facts, rows in results for r in rows if r["tool"] == tool]
    ok = [(h, r) for h, r in pairs if r["status"] == "ok"]
    times = [r["seconds"] for _, r in ok]
    return (f"| {tool} | {len(pairs)} | {len(ok)} | {sum(r['valid'] for _, r in ok)} "
            f"| {_span([r['min_dihedral'] for _, r in ok], '.1f', '°')} "
            f"| {_span([r['q_mean'] for _, r in ok], '.3f')} "
            f"| {_span([abs(r['volume_error']) for _, r in ok], '.1e')} "
            f"| {_span([r['fidelity']['hausdorff'] / h for h, r in ok], '.3f')} "
            f"| {_span([r['fidelity'].get('smooth', float('nan')) / h for h, r in ok if 'smooth' in r['fidelity']], '.3f')} "
            f"| {_span([r['features']['input_to_edges'] / h for h, r in ok if r['features']], '.2f')} "
            f"| {_span([r['features']['hausdorff'] / h for h, r in ok if r['features']], '.2f')} "
            f"| {_span([r['features']['false_to_input'] / h for h, r in ok if r['features'] and 'false_creases' in r['features']], '.2f')} "
            f"| {_g(float(np.median(times)) if times else None, '.1f')} ({_span(times, '.1f')}) "
            f"| {_g(max((r['rss_mb'] for _, r in ok), default=None), '.0f')} |")


def _models(results):
    lines = ["| model | triangles | surface checks | feature edges | h | h / diagonal | target cells | volume |",
             "|---|---:|---|---:|---:|---:|---:|---:|"]
    for facts, _ in results:
        if "error" in facts:
            lines.append(f"| {facts['model']} | | not measured, even with repair=True: "
                         f"{facts['error'][:SHOWN]} | | | | | |")
            continue
        note = facts["note"] + (f"; {facts['read']}" if facts["read"] else "")
        lines.append(f"| {facts['model']} | {facts['triangles']} | {note} | {facts['feature_edges']} "
                     f"| {facts['h']:.4g} | {facts['h'] / facts['diag']:.4f} | {facts['target']:.0f} "
                     f"| {facts['volume']:.6g} |")
    return lines


def table(results, *, command, tools):
    """The whole markdown page."""
    rule = ("the bounding-box diagonal / 30" if "--auto" in command
            else "(6·V / cells)^(1/3), the rule of `benchmarks.families`, for about the cells aimed at")
    lines = [
        "# Surface files: ndmesh, fTetWild, TetGen and gmsh at matched cell counts (issue 22)", "",
        f"`{command}` on {platform.machine()}, {os.cpu_count()} cores (shared with other work, so times "
        f"vary), Python {platform.python_version()}, numpy {np.__version__}; one run at a time, each in a "
        f"subprocess, one thread each. h: {rule}. ndmesh: `generate(Surface.from_file(path), h, "
        "strict=False)`; the peers mesh the file's triangles through `validation/tools` (fTetWild: ideal "
        "edge length, envelope 1e-3 of the diagonal; TetGen `-pq1.2/10 -O7/7` with a maximum volume, no "
        "hole points; gmsh Delaunay + Netgen optimizer, the input triangles kept), their size corrected "
        "once toward ndmesh's count (the count estimate where ndmesh has no mesh).", "",
        "Valid: `ndmesh.checks.validity` with the surface as the domain: cells positively oriented after "
        "one global turn, a closed boundary, vertices inside and boundary vertices on the surface within "
        "1e-3·h (ndmesh's own gate). Volume error: against `Surface.volume`, the signed volume of the "
        "faces that bound the solid (`Surface.solid_faces`: for dirty input, after the winding number "
        "has dropped the faces inside or outside it; a surface the mesher refuses after "
        "`repair=True`, as the models table says). Hausdorff: "
        "symmetric, between the mesh's boundary triangles and those faces, both sampled so that every "
        f"point lies within about h/{round(1 / SPACING)} of a sample, with exact point-to-triangle "
        "distances. Features (the surface's 30° feature edges): how far they are from the nearest "
        "boundary edge of the mesh (to edges), and their Hausdorff distance to the mesh's creases, its "
        "boundary edges sharper than 30° (input → mesh: a feature lost or rounded; mesh → input: a "
        "crease the input does not have); — where the input has none. Where smooth: the Hausdorff "
        f"distance over the samples whose closest input face, and those closest to the corners of the "
        f"mesh facet of the sample, have a curvature radius within h (creases included) of at least "
        f"{SMOOTH:g}·h (in brackets, the share of the input's area on such faces). False creases: mesh "
        "creases where the input's normals at the closest points of the two facets' centroids differ "
        "by less than 30° (in brackets, how far they reach from the features, / h). Time: reading the file and "
        "meshing (imports excluded); RSS: the worker's peak (VmHWM).", "",
        "## Models", "", *_models(results), "",
        "## Runs", "",
        "| model | tool | status | cells (× target) | valid | min dihedral | mean q | volume error "
        "| Hausdorff / h | Hausdorff / diagonal | Hausdorff where smooth / h | features to edges / h "
        "| features ↔ creases / h (in → mesh, mesh → in) | false creases | time (s) | peak RSS (MB) |",
        "|---|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|",
        *[row(facts, r) for facts, rows in results for r in rows], "",
        "## Per tool", "",
        "| tool | models | meshes | valid | min dihedral | mean q | abs volume error | Hausdorff / h "
        "| Hausdorff where smooth / h | features to edges / h | features ↔ creases / h "
        "| false creases / h | time (s): median (range) | peak RSS (MB) |",
        "|---|---:|---:|---:|---|---|---|---|---|---|---|---|---|---:|",
        *[summary(t, results) for t in tools],
    ]
    return "\n".join(lines) + "\n"
