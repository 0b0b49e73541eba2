"""Run every tool on every case, each run in its own subprocess, and measure the results.

ndmesh runs first; its cell count is the target of the other tools. Each
peer's size parameter starts from a calibrated guess and is rescaled by the
count ratio (``value ← rescale(value, cells / target)``) until the count is
within :data:`TOLERANCE` of the target or the runs are used up; the run
closest to the target is the one reported, and all runs are recorded.

A tool that is not installed, fails, crashes or exceeds its timeout becomes a
row with ``status`` ``"not installed"`` or ``"failed"`` and a reason. Nothing
a tool does aborts the run.
"""

import importlib.util
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import cases as _cases
from .measure import row as measure_row
from .tools import SURFACE_TOOLS, cells_per_volume, load

TOLERANCE = 0.2  # accepted relative difference of a peer's cell count from ndmesh's
_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_THREADS = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


def _environment():
    env = dict(os.environ, **_THREADS)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (_ROOT, os.environ.get("PYTHONPATH")) if p)
    return env


def run_job(job, *, timeout, workdir):
    """Run one worker job; returns ``(meta, arrays)`` where ``meta`` may hold ``error``."""
    path = os.path.join(workdir, os.path.basename(job["out"]) + ".job.json")
    with open(path, "w") as f:
        json.dump(job, f)
    cmd = [sys.executable, "-m", "validation.worker", path]
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, env=_environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return {"error": f"timeout after {timeout:g} s"}, None
    wall = time.perf_counter() - t0
    meta_path = job["out"] + ".json"
    if not os.path.exists(meta_path):
        if proc.returncode < 0:
            reason = f"crashed ({signal.Signals(-proc.returncode).name})"
        else:
            tail = err.decode(errors="replace").strip().splitlines()
            reason = f"exit status {proc.returncode}" + (f": {tail[-1]}" if tail else "")
        return {"error": reason}, None
    with open(meta_path) as f:
        meta = json.load(f)
    meta["wall_seconds"] = wall
    if "error" in meta:
        return meta, None
    with np.load(job["out"]) as z:
        arrays = {k: z[k] for k in z.files}
    return meta, arrays


def _failed(tool, status, reason, **extra):
    mod = load(tool)
    return {"tool": tool, "label": mod.LABEL, "license": mod.LICENSE, "status": status, "reason": reason, **extra}


def _installed(mod):
    return mod.PACKAGE is None or importlib.util.find_spec(mod.PACKAGE) is not None


def calibrate(case, tool, target, *, surface, timeout, max_runs, workdir):
    """Run ``tool`` until its cell count is near ``target``; the chosen run and all runs."""
    mod = load(tool)
    value = mod.initial(case, target)
    runs, best = [], None
    for k in range(max_runs):
        out = os.path.join(workdir, f"{case.name}-{tool}-{k}.npz")
        job = {"tool": tool, "case": {"shape": case.shape, "h": case.h}, "value": value, "surface": surface, "out": out}
        meta, arrays = run_job(job, timeout=timeout, workdir=workdir)
        if arrays is None:
            runs.append({"value": value, "error": meta["error"]})
            break
        n = len(arrays["cells"])
        ratio = n / target if target else 1.0
        runs.append({"value": value, "cells": n, "seconds": meta["seconds"]})
        if best is None or abs(math.log(max(ratio, 1e-9))) < abs(math.log(max(best[2], 1e-9))):
            best = (meta, arrays, ratio, value)
        if tool.startswith("ndmesh") or abs(ratio - 1) <= TOLERANCE or n == 0:
            break
        value = mod.rescale(value, ratio)
    return best, runs


def run_tool(case, tool, target, *, surface, surface_error, timeout, max_runs, workdir, fidelity):
    """The measured row of one tool on one case."""
    mod = load(tool)
    if not _installed(mod):
        return _failed(tool, "not installed", f"not installed (pip install {mod.PACKAGE})")
    if tool in SURFACE_TOOLS and surface is None:
        return _failed(tool, "failed", f"no input surface: {surface_error}")
    best, runs = calibrate(case, tool, target, surface=surface, timeout=timeout, max_runs=max_runs, workdir=workdir)
    if best is None:
        return _failed(tool, "failed", runs[-1]["error"], runs=runs, parameter=mod.PARAMETER)
    meta, arrays, ratio, value = best
    try:
        measured = measure_row(arrays["points"], arrays["cells"], **fidelity)
    except Exception as exc:  # a mesh our metric code cannot read is a failure of that tool's output
        return _failed(tool, "failed", f"unmeasurable output: {type(exc).__name__}: {exc}", runs=runs)
    return {
        "tool": tool,
        "label": mod.LABEL,
        "license": mod.LICENSE,
        "status": "ok",
        "reason": "",
        "seconds": meta["seconds"],
        "parameter": mod.PARAMETER,
        "value": value,
        "cells_ratio": ratio,
        "options": meta.get("options", {}),
        "info": meta.get("info", {}),
        "runs": runs,
        **measured,
    }


def _fidelity_args(case):
    spacing = case.h / (2 if case.dim == 4 else 4)
    args = {"exact_samples": _cases.exact_surface_samples(case, spacing), "spacing": spacing}
    if case.shape == "nut":
        args["reference"] = _cases.read_nut()
    else:
        args["sdf"] = _cases.domain(case).distance
    return {"h": case.h, "exact_volume": _cases.exact_volume(case), "fidelity_args": args}


def run_case(case, *, tools=None, timeout=300.0, max_runs=3, workdir, progress=None):
    """Every tool of ``case``: a JSON-ready dict with the case, its surface and its rows."""
    say = progress or (lambda msg: None)
    tools = [t for t in case.tools if tools is None or t in tools or t == "ndmesh"]
    fidelity = _fidelity_args(case)
    result = {**case.to_dict(), "exact_volume": fidelity["exact_volume"], "rows": []}
    target = cells_per_volume(case.dim) * fidelity["exact_volume"] / case.h**case.dim
    surface = surface_error = None
    if any(t in SURFACE_TOOLS for t in tools):
        out = os.path.join(workdir, f"{case.name}-surface.npz")
        job = {"tool": "surface", "case": {"shape": case.shape, "h": case.h}, "out": out}
        meta, arrays = run_job(job, timeout=timeout, workdir=workdir)
        if arrays is None:
            surface_error = meta["error"]
        else:
            surface = out
            result["surface"] = {
                "vertices": len(arrays["points"]),
                "triangles": len(arrays["triangles"]),
                "enclosed_volume": _cases.enclosed_volume(arrays["points"], arrays["triangles"]),
                "options": meta["options"],
            }
    for tool in tools:
        say(f"{case.name}: {tool} ...")
        t0 = time.perf_counter()
        r = run_tool(
            case, tool, target, surface=surface, surface_error=surface_error,
            timeout=timeout, max_runs=max_runs, workdir=workdir, fidelity=fidelity,
        )
        if tool == "ndmesh" and r["status"] == "ok":
            target = r["cells"]
        result["rows"].append(r)
        state = r["reason"] or f"{r['cells']} cells, {r['seconds']:.1f} s"
        say(f"{case.name}: {tool} {state} ({time.perf_counter() - t0:.0f} s with measuring)")
    result["target_cells"] = int(round(target))
    for r in result["rows"]:
        if r["status"] == "ok":
            r["cells_ratio"] = r["cells"] / target
    return result


def run_all(selected, *, tools=None, timeout=300.0, max_runs=3, progress=None):
    """Run the selected cases; returns the list of case results."""
    with tempfile.TemporaryDirectory(prefix="ndmesh-validation-") as workdir:
        return [
            run_case(case, tools=tools, timeout=timeout, max_runs=max_runs, workdir=workdir, progress=progress)
            for case in selected
        ]
