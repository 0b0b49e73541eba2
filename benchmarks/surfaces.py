"""Surface files meshed by ndmesh and its peers at matched cell counts (issue 22).

    PYTHONPATH=. python -m benchmarks.surfaces DIR [--models spot.obj ...]
        [--tools ndmesh pytetwild tetgen gmsh-netgen] [--timeout 300] [--quick] [--auto]
        [--out benchmarks/surfaces-results.md] [--render RESULTS.json] [--keep RESULTS.json]

Every ``.stl .ply .obj .off .vtk .vtp`` file in DIR is meshed by ndmesh with
its defaults (``ndmesh.generate(ndmesh.Surface.from_file(path), h)``, with
``strict=False`` so that a mesh its gate refuses is measured, not lost) at
the size rule of ``benchmarks.families``: h = (6·V / cells)^(1/3) for about
6,000 cells (1,500 with ``--quick``; ``--auto``: the bounding-box diagonal /
30, the h of ``ndmesh generate --h auto``, uniform: not its thin-part
grading). The peers then mesh the file's
triangles (exact duplicates merged) through the drivers in
``validation/tools``: fTetWild (pytetwild), TetGen (``-pq1.2/10 -O7/7``) and
gmsh (Delaunay + Netgen optimizer, input triangles kept). Each peer's size
parameter starts from the drivers' calibration and is corrected once by the
ratio of its cell count to ndmesh's (or to the estimate, when ndmesh made no
mesh) when they differ by more than 20 %; the run nearer the count is kept.

Every run is its own subprocess with a timeout, so a crash or a hang is a
result. It records the time of reading and meshing and its peak RSS
(``VmHWM``); the parent measures the mesh with
:mod:`benchmarks.surface_fidelity`. Output: markdown in
``benchmarks/surfaces-results.md`` (:mod:`benchmarks.surfaces_table`) and
the results beside it as JSON; ``--render JSON`` rewrites the markdown from
saved results; ``--keep JSON`` adds the saved rows of the tools not run
(``--tools ndmesh --keep benchmarks/surfaces-results.json`` re-runs ndmesh
beside the peers' saved rows; their count ratio is then to the new target).
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

from .families import CELLS_PER_VOLUME, QUICK, SURFACES
from .surface_fidelity import measured
from .surfaces_table import table

TOOLS = ("ndmesh", "pytetwild", "tetgen", "gmsh-netgen")
CELLS = 6_000  # the middle of the range benchmarks.families draws corpus sizes from
TOLERANCE = 0.2  # a peer's count within 20 % of the target is not corrected
AUTO_DIVISOR = 30  # --auto: the bbox diagonal over this (ndmesh generate --h auto)
WORKER_GB, PARENT_GB = 12, 8  # address-space caps of a run and of the measuring parent
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# -- in the worker subprocess ----------------------------------------------------------------
def _triangles(path):
    """The file's triangles with exactly coincident vertices merged (STL repeats them)."""
    from ndmesh.geometry.surface.read import read_triangles
    from ndmesh.geometry.surface.topology import merged_vertices

    return merged_vertices(*read_triangles(path))


def mesh(tool, path, value):
    """Mesh the file with ``tool`` at size parameter ``value``: ``(points, cells, info)``."""
    if tool == "ndmesh":
        import ndmesh

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            m = ndmesh.generate(ndmesh.Surface.from_file(path), value, strict=False)
        notes = sorted({f"{w.category.__name__}: {str(w.message).splitlines()[0]}" for w in caught})
        return m.points, m.cells, {"warnings": notes, "surface": m.info.get("surface", {}).get("note")}
    v, f = _triangles(path)
    if tool == "pytetwild":
        from validation.tools import tetwild_tool as t

        r = t.mesh(None, value, {"points": v, "triangles": f})
    elif tool == "tetgen":
        from validation.tools import tetgen_tool as t

        r = t.mesh(None, value, {"points": v, "triangles": f}, holes=np.zeros((0, 3)))
    elif tool == "gmsh-netgen":
        from validation.tools import gmsh_common

        r = gmsh_common.mesh_3d(None, value, algorithm3d=1, netgen=True, surface=(v, f))
    else:
        raise ValueError(f"unknown tool {tool!r}")
    return r["points"], r["cells"], {"options": r["options"]}


def peak_rss_mb():
    """This process's peak resident set, MB: ``VmHWM`` (``ru_maxrss`` after a fork counts the parent's)."""
    try:
        with open("/proc/self/status") as fh:
            return next(int(ln.split()[1]) for ln in fh if ln.startswith("VmHWM:")) / 1024
    except (OSError, StopIteration):
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def limit_memory(gb):
    """Cap this process's address space at ``gb`` GiB: a runaway is a MemoryError, not the
    OOM killer's choice on a shared machine."""
    import resource

    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    want = int(gb * (1 << 30))
    resource.setrlimit(resource.RLIMIT_AS, (want if hard == resource.RLIM_INFINITY else min(want, hard), hard))


def worker(job_path):
    """Run one job file; write the mesh to ``out`` and the record to ``out + '.json'``."""
    limit_memory(WORKER_GB)
    with open(job_path) as fh:
        job = json.load(fh)
    out = job["out"]
    try:
        t0 = time.perf_counter()
        points, cells, info = mesh(job["tool"], job["path"], job["value"])
        record = {"seconds": time.perf_counter() - t0, "info": info}
        np.savez(out, points=np.asarray(points, float), cells=np.asarray(cells, np.int64))
    except Exception as exc:  # noqa: BLE001 (a mesher's failure is a result)
        first = (str(exc).strip().splitlines() or [""])[0]
        record = {"error": f"{type(exc).__name__}: {first}"[:240]}
    record["rss_mb"] = peak_rss_mb()
    with open(out + ".json", "w") as fh:
        json.dump(record, fh, default=str)
    return 0


# -- in the parent ---------------------------------------------------------------------------
def run(tool, path, value, *, timeout, workdir):
    """One run in a subprocess: ``(record, arrays or None)``; a timeout or a crash is a record."""
    out = os.path.join(workdir, f"{os.path.basename(path)}-{tool}-{value:.6g}.npz")
    job = os.path.join(workdir, "job.json")
    with open(job, "w") as fh:
        json.dump({"tool": tool, "path": path, "value": value, "out": out}, fh)
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, env.get("PYTHONPATH")) if p)
    tic = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "benchmarks.surfaces", "--worker", job], cwd=workdir,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return {"status": "timeout", "error": f"no mesh in {timeout:g} s", "value": value}, None
    wall = time.perf_counter() - tic
    if not os.path.exists(out + ".json"):
        tail = (err.decode(errors="replace").strip().splitlines() or [""])[-1]
        code = proc.returncode
        why = f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit {code}"
        return {"status": "crash", "error": f"{why}: {tail}"[:240], "value": value, "wall": wall}, None
    with open(out + ".json") as fh:
        record = dict(json.load(fh), value=value, wall=wall)
    if "error" in record:
        return dict(record, status="error"), None
    with np.load(out) as z:
        return dict(record, status="ok"), (z["points"], z["cells"])


def initial(tool, h, volume, target):
    """The first size parameter of a peer, from the calibration of its validation driver."""
    from validation.tools import gmsh_netgen, tetgen_tool, tetwild_tool

    return {"ndmesh": h, "pytetwild": tetwild_tool.FACTOR * h, "tetgen": tetgen_tool.FACTOR * volume / target,
            "gmsh-netgen": gmsh_netgen.FACTOR * h}[tool]


def rescale(tool, value, ratio):
    from validation.tools import gmsh_netgen, tetgen_tool, tetwild_tool

    drivers = {"pytetwild": tetwild_tool, "tetgen": tetgen_tool, "gmsh-netgen": gmsh_netgen}
    return drivers[tool].rescale(value, ratio)


def calibrated(tool, path, h, volume, target, *, timeout, workdir):
    """Run ``tool``, once more if its count is off ``target`` by over 20 %; the nearer run kept."""
    value, runs = initial(tool, h, volume, target), []
    while True:
        record, arrays = run(tool, path, value, timeout=timeout, workdir=workdir)
        runs.append((record, arrays))
        ratio = None if arrays is None else len(arrays[1]) / target
        if tool == "ndmesh" or len(runs) == 2 or not ratio or abs(ratio - 1) <= TOLERANCE:
            break
        value = rescale(tool, value, ratio)
    done = [r for r in runs if r[1] is not None]
    best = min(done, key=lambda r: abs(np.log(max(len(r[1][1]), 1) / target))) if done else runs[-1]
    tried = [{"value": r["value"], "status": r["status"], "cells": None if a is None else len(a[1])}
             for r, a in runs]
    return dict(best[0], tries=tried), best[1]


def reference(path):
    """The :class:`ndmesh.Surface` the meshes are measured against, and how it was read."""
    import ndmesh
    from ndmesh.errors import GeometryError

    try:
        return ndmesh.Surface.from_file(path), ""
    except GeometryError as exc:
        first = str(exc).split(": ", 1)[-1]
        return ndmesh.Surface.from_file(path, repair=True), f"measured after repair=True ({first.split(':')[0]})"


def model(path, *, tools, cells, auto, timeout, workdir, say):
    """Every tool on one file: the model's facts and one row per tool."""
    from ndmesh.errors import NdmeshError

    path = os.path.abspath(path)
    try:
        surface, how = reference(path)
    except NdmeshError as exc:  # not a solid even after repair: nothing to measure against
        return {"model": os.path.basename(path), "error": str(exc).replace(path + ": ", "")}, []
    volume = surface.volume
    diag = float(np.linalg.norm(np.ptp(surface.bbox, axis=0)))
    h = diag / AUTO_DIVISOR if auto else float((CELLS_PER_VOLUME[3] * volume / cells) ** (1 / 3))
    facts = {"model": os.path.basename(path), "path": path, "triangles": len(surface.faces), "h": h,
             "diag": diag, "volume": volume, "note": surface.report["note"], "read": how,
             "feature_edges": len(surface.feature_edges), "estimate": CELLS_PER_VOLUME[3] * volume / h**3}
    target, rows = facts["estimate"], []
    for tool in tools:
        tic = time.perf_counter()
        record, arrays = calibrated(tool, path, h, volume, target, timeout=timeout, workdir=workdir)
        if arrays is not None:
            try:
                record.update(measured(*arrays, surface, h=h))
            except Exception as exc:  # noqa: BLE001 (an unreadable output is the tool's failure)
                record.update(status="unmeasurable", error=f"{type(exc).__name__}: {exc}"[:240])
        if tool == "ndmesh" and record.get("cells"):
            target = record["cells"]
        rows.append(dict(record, tool=tool))
        say(f"{facts['model']}: {tool} {record['status']} {record.get('cells', record.get('error', ''))} "
            f"({time.perf_counter() - tic:.0f} s)")
    facts["target"] = target
    for r in rows:
        if r.get("cells"):
            r["ratio"] = r["cells"] / target
    return facts, rows


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", help="a folder of surface files")
    parser.add_argument("--models", nargs="+", help="file names (or stems) in the folder; default: all")
    parser.add_argument("--tools", nargs="+", default=list(TOOLS), choices=TOOLS)
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per run")
    parser.add_argument("--quick", action="store_true", help=f"about {QUICK} cells instead of {CELLS}")
    parser.add_argument("--auto", action="store_true", help="h = bounding-box diagonal / 30")
    parser.add_argument("--out", default=os.path.join(ROOT, "benchmarks", "surfaces-results.md"),
                        help="the markdown; the results go beside it as .json")
    parser.add_argument("--render", metavar="JSON", help="write the markdown of saved results, run nothing")
    parser.add_argument("--keep", metavar="JSON", help="add the saved rows of the tools not run")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return worker(args.worker)
    if args.render:
        with open(args.render, encoding="utf-8") as fh:
            saved = json.load(fh)
        return _write(args.out, saved["results"], saved["command"], saved["tools"], save=False)
    if not args.folder:
        parser.error("give a folder of surface files")
    files = sorted(f for f in os.listdir(args.folder) if f.lower().endswith(SURFACES))
    if args.models:
        files = [f for f in files if f in args.models or os.path.splitext(f)[0] in args.models]
    tools = ["ndmesh"] + [t for t in args.tools if t != "ndmesh"]  # ndmesh sets the target count
    say = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    with tempfile.TemporaryDirectory(prefix="ndmesh-surfaces-") as workdir:
        results = [model(os.path.join(args.folder, f), tools=tools, cells=QUICK if args.quick else CELLS,
                         auto=args.auto, timeout=args.timeout, workdir=workdir, say=say) for f in files]
    command = " ".join(["PYTHONPATH=. python -m benchmarks.surfaces", *argv])
    if args.keep:
        results, tools, command = kept(results, tools, command, args.keep)
    return _write(args.out, results, command, tools, save=True)


def kept(results, tools, command, path):
    """``results`` with the saved rows of ``path`` for the tools not run, and the tools and command."""
    with open(path, encoding="utf-8") as fh:
        saved = json.load(fh)
    old = {facts["model"]: rows for facts, rows in saved["results"]}
    others = [t for t in saved["tools"] if t not in tools]
    merged = []
    for facts, rows in results:
        extra = [dict(r) for r in old.get(facts["model"], []) if r["tool"] in others]
        for r in extra:
            if r.get("cells") and facts.get("target"):
                r["ratio"] = r["cells"] / facts["target"]
        merged.append((facts, rows + extra))
    note = f"{command} (the rows of {', '.join(others)} kept from: {saved['command']})" if others else command
    return merged, tools + others, note


def _write(out, results, command, tools, *, save):
    text = table(results, command=command, tools=tools)
    with open(out, "w", encoding="utf-8") as fh:
        fh.write(text)
    if save:
        with open(os.path.splitext(out)[0] + ".json", "w", encoding="utf-8") as fh:
            json.dump({"command": command, "tools": tools, "results": results}, fh, indent=1, default=str)
    print(text)
    return 0


if __name__ == "__main__":
    if "--worker" not in sys.argv:
        limit_memory(PARENT_GB)
    sys.exit(main())
