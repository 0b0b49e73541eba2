"""Mesh the validation cases with ndmesh and its peers; write REPORT.md, results.json, PNGs.

``python -m validation`` and ``ndmesh compare`` share these options:

``--quick`` (the small CI cases), ``--cases NAME ...`` (``ball-h0.1``
or a shape such as ``torus``), ``--tools NAME ...``, ``--out FOLDER``,
``--timeout SECONDS`` per run, ``--report-only`` (redraw REPORT.md and the
PNGs from ``results.json``).
"""

import argparse
import datetime
import importlib.metadata
import json
import os
import platform
import shlex
import sys
import time

DEFAULT_OUT = os.path.dirname(os.path.abspath(__file__))
PACKAGES = ("ndmesh", "tetgen", "pytetwild", "gmsh", "triangle", "numpy", "scipy", "pyvista", "meshio")


def add_args(parser):
    """The options of the validation run (shared with ``ndmesh compare``)."""
    parser.add_argument("--quick", action="store_true", help="small cases only (what CI runs)")
    parser.add_argument("--cases", nargs="+", metavar="NAME", help="case names (ball-h0.1) or shapes (torus)")
    parser.add_argument("--tools", nargs="+", metavar="NAME", help="peers to run (ndmesh always runs)")
    parser.add_argument(
        "--out",
        help="folder for REPORT.md, results.json and PNGs (default: validation/ for the full "
        "run, ./validation-quick with --quick, so a quick run never replaces the full report)",
    )
    parser.add_argument("--timeout", type=float, help="seconds per tool run (default 600, quick 60)")
    parser.add_argument("--report-only", action="store_true", help="redraw the report from results.json")
    return parser


def _version(name):
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        if name == "ndmesh":
            import ndmesh

            return ndmesh.__version__ + " (checkout)"
        return "not installed"


def _machine():
    cpu, ram = platform.processor() or "unknown CPU", float("nan")
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
        with open("/proc/meminfo") as f:
            ram = next(int(line.split()[1]) for line in f if line.startswith("MemTotal")) / 2**20
    except (OSError, StopIteration, ValueError):
        pass
    return {
        "cpu_count": os.cpu_count(),
        "cpu": cpu,
        "ram_gib": ram,
        "platform": platform.platform(),
        "python": platform.python_version(),
    }


def run_args(args, *, command):
    """Run the validation for parsed ``args``; returns the exit status."""
    from . import cases, harness, report
    from .tools import TOOLS

    out = os.path.abspath(args.out or ("validation-quick" if args.quick else DEFAULT_OUT))
    replaces_full = os.path.isdir(out) and os.path.samefile(out, DEFAULT_OUT)
    if args.quick and not args.report_only and replaces_full:
        raise ValueError(
            f"--quick would replace the full report in {DEFAULT_OUT}: give another --out "
            "(by default a quick run writes ./validation-quick)"
        )
    if args.report_only:
        with open(os.path.join(out, "results.json"), encoding="utf-8") as f:
            results = json.load(f)
        print(report.write(results, out))
        return 0
    selected = cases.select(args.cases, quick=args.quick)
    unknown = sorted(set(args.tools or ()) - set(TOOLS))
    if unknown:
        raise ValueError(f"unknown tools {unknown}; choose from {sorted(TOOLS)}")
    timeout = args.timeout or (60.0 if args.quick else 600.0)
    max_runs = 2 if args.quick else 3
    t0 = time.perf_counter()
    rows = harness.run_all(
        selected, tools=args.tools, timeout=timeout, max_runs=max_runs,
        progress=lambda msg: print(msg, file=sys.stderr, flush=True),
    )
    results = {
        "meta": {
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "command": command,
            "mode": "quick" if args.quick else "full",
            "timeout": timeout,
            "max_runs": max_runs,
            "tolerance": harness.TOLERANCE,
            "elapsed": time.perf_counter() - t0,
            "machine": _machine(),
            "versions": {name: _version(name) for name in PACKAGES},
        },
        "cases": rows,
    }
    print(report.write(results, out))
    if args.quick:
        print(f"quick run: the full report in {DEFAULT_OUT} is unchanged", file=sys.stderr)
    return 0


def main(argv=None, *, prog="python -m validation"):
    """Entry point of ``python -m validation``; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = add_args(argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0]))
    args = parser.parse_args(argv)
    try:
        return run_args(args, command=" ".join([prog, shlex.join(argv)]).strip())
    except (ValueError, FileNotFoundError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
