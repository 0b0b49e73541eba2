"""Mesh the validation cases with ndmesh and its peers and write the side-by-side report.

An alias of ``python -m validation``, run from the ndmesh source tree. The
``validation`` folder is not installed with ndmesh (it alone may import the
AGPL TetGen wrapper); it is imported only when the command runs, from the
current folder, never by ``import ndmesh``.
"""

import os
import sys


def add_args(parser):
    """The same options as ``python -m validation``."""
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


def run(args):
    """Run the validation; returns the exit status."""
    from ..errors import NdmeshError

    if os.path.isfile(os.path.join("validation", "cli.py")) and os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    try:
        from validation.cli import run_args
    except ModuleNotFoundError as exc:
        raise NdmeshError(
            "ndmesh compare runs the validation folder of the ndmesh source tree: run it there"
        ) from exc
    options = [f"--{k.replace('_', '-')}" for k in ("quick", "report_only") if getattr(args, k)]
    for key in ("cases", "tools"):
        if getattr(args, key):
            options += [f"--{key}", *getattr(args, key)]
    if args.timeout:
        options += ["--timeout", f"{args.timeout:g}"]
    if args.out:
        options += ["--out", args.out]
    command = " ".join(["ndmesh compare", *options])
    try:
        return run_args(args, command=command)
    except (ValueError, FileNotFoundError) as exc:
        raise NdmeshError(str(exc)) from exc
