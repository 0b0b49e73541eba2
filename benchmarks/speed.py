"""Speed benchmark: ndmesh's default pipeline against peers, as ratios, in one session.

    python -m benchmarks.speed            # all cases and the 20k-1M tet sweep
    python -m benchmarks.speed --quick    # small sizes, a minute or two
    python -m benchmarks.speed --no-sweep --peers gmsh-netgen,gmsh-hxt
    python -m benchmarks.speed --no-sweep --delaunay qhull,shull   # also with shull's Delaunay

Each ndmesh run happens in a fresh subprocess that reports its stage timings,
iteration and retriangulation counts, peak RSS, and the time of one
``scipy.spatial.Delaunay`` call on its final points (the floor ratio is the
total time over that). Peers run through ``validation``'s harness, with their
size parameter calibrated to ndmesh's cell count (±20 %); every tool runs
single-threaded. This machine is shared and noisy: read ratios, not seconds.
``--delaunay`` names the Delaunay codes to run ndmesh with (``Settings.delaunay_backend``;
the first is the reference row, 4-D cases use Qhull only).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STAGES = ("lattice", "delaunay", "forces", "projection", "finish", "odt", "slivers", "angles")
CASES = [("ball", 0.05, ("gmsh-netgen", "gmsh-hxt", "tetgen", "pytetwild")), ("disk", 0.02, ("gmsh-frontal",)),
         ("ball4", 0.2, ())]
QUICK = [("ball", 0.12, ("gmsh-netgen", "gmsh-hxt", "tetgen")), ("disk", 0.05, ("gmsh-frontal",)),
         ("ball4", 0.35, ())]
SWEEP = (0.08, 0.055, 0.04, 0.032, 0.027)  # unit ball: about 20k to 1.2M tetrahedra
QUICK_SWEEP = (0.2, 0.14, 0.1)


def backend(name):
    """The ``Settings.delaunay_backend`` callable called ``name`` (None for Qhull)."""
    if name == "qhull":
        return None
    if name == "shull":
        import shull  # GPL-3.0: imported here, never by ndmesh

        return lambda p: shull.Delaunay(p).simplices
    raise SystemExit(f"unknown Delaunay code {name!r}: qhull or shull")


def child(shape, h, delaunay="qhull"):
    """Run one ndmesh job in this process and print its measurements as JSON."""
    import resource
    import warnings

    from scipy.spatial import Delaunay

    import ndmesh
    from ndmesh.quality import dihedral_angles, radius_ratio
    from validation.cases import Case, domain

    case = Case(shape, h)
    dom = domain(case)
    settings = ndmesh.Settings.for_dim(dom.dim).replace(delaunay_backend=backend(delaunay))
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = ndmesh.generate(dom, h, settings=settings)
    total = time.perf_counter() - t0
    cpu = resource.getrusage(resource.RUSAGE_SELF)
    cpu = cpu.ru_utime + cpu.ru_stime
    t0 = time.perf_counter()
    Delaunay(mesh.points)
    floor = time.perf_counter() - t0
    angles = dihedral_angles(mesh.points, mesh.cells)
    out = {
        "shape": shape, "h": h, "delaunay": delaunay, "dim": mesh.dim, "points": len(mesh.points), "cells": len(mesh.cells),
        "total": total, "cpu": cpu, "delaunay_call": floor, "floor_ratio": total / floor,
        "timings": {k: mesh.info["timings"].get(k, 0.0) for k in STAGES},
        "iterations": mesh.info["iterations"], "retriangulations": mesh.info["retriangulations"],
        "sliver_delaunays": mesh.info.get("slivers", {}).get("delaunay_calls"),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "q_mean": float(radius_ratio(mesh.points, mesh.cells).mean()),
        "min_dihedral": float(angles.min()), "max_dihedral": float(angles.max()),
    }
    print(json.dumps(out))


def run_ndmesh(shape, h, timeout, delaunay="qhull"):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [ROOT, os.environ.get("PYTHONPATH")])))
    cmd = [sys.executable, "-m", "benchmarks.speed", "--child", shape, str(h), delaunay]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"shape": shape, "h": h, "delaunay": delaunay, "error": f"timeout after {timeout:g} s"}
    if proc.returncode:
        tail = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return {"shape": shape, "h": h, "delaunay": delaunay, "error": tail}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_peers(shape, h, peers, target, timeout):
    """Peer rows from validation's harness, calibrated to ``target`` cells."""
    from validation import harness
    from validation.cases import Case

    case = Case(shape, h)
    with tempfile.TemporaryDirectory(prefix="ndmesh-speed-") as work:
        result = harness.run_case(case, tools=list(peers), timeout=timeout, workdir=work)
    # The harness always meshes with ndmesh first (its count is the target):
    # keep that row too, as a second ndmesh timing in the same session.
    return [{**r, "label": "ndmesh (harness run)"} if r["tool"] == "ndmesh" else r for r in result["rows"]]


def _f(x, fmt):
    return "—" if x is None else format(x, fmt)


def _split(nd):
    t = nd["timings"]
    split = ", ".join(f"{k} {t[k]:.2f} s" for k in STAGES if t.get(k))
    return (f"{split}; {nd['iterations']} iterations, {nd['retriangulations']} "
            f"retriangulations; one Delaunay of the final points {nd['delaunay_call']:.2f} s, "
            f"floor ratio **{nd['floor_ratio']:.1f}**; peak RSS {nd['peak_rss_mb']:.0f} MB")


def case_table(nd, peers, others=()):
    """The case's table: ndmesh's reference run, its runs with ``others`` Delaunay codes, the peers."""
    lines = [
        f"### {nd['shape']}, h={nd['h']:g} ({nd.get('cells', 0):,} cells)", "",
        "| tool | cells | time (s) | ndmesh time / tool time | min dihedral | mean q |",
        "|---|---|---|---|---|---|",
        f"| ndmesh (benchmark run) | {nd['cells']:,} | {nd['total']:.2f} | 1.00 | "
        f"{nd['min_dihedral']:.1f}° | {nd['q_mean']:.3f} |",
    ]
    for o in others:
        lines.append(
            f"| ndmesh, {o['delaunay']} Delaunay | {o['cells']:,} | {o['total']:.2f} | {nd['total'] / o['total']:.2f} | "
            f"{o['min_dihedral']:.1f}° | {o['q_mean']:.3f} |"
        )
    for r in peers:
        if r["status"] != "ok":
            lines.append(f"| {r['label']} | — | — | — | {r['reason']} | — |")
            continue
        lines.append(
            f"| {r['label']} | {r['cells']:,} | {r['seconds']:.2f} | {nd['total'] / r['seconds']:.2f} | "
            f"{r['dihedral_min']:.1f}° | {r['q_mean']:.3f} |"
        )
    if others:
        ratios = ", ".join(f"{o['delaunay']} {nd['cpu'] / o['cpu']:.2f}" for o in others)
        lines += ["", f"CPU seconds (the process's, import included): {nd['delaunay']} {nd['cpu']:.1f}, "
                      + ", ".join(f"{o['delaunay']} {o['cpu']:.1f}" for o in others)
                      + f"; {nd['delaunay']}'s CPU time over each: {ratios}."]
    lines += ["", f"ndmesh stages: {_split(nd)}.", ""]
    lines += [f"ndmesh with {o['delaunay']}'s Delaunay: {_split(o)}.\n" for o in others]
    return lines


def sweep_table(rows):
    ok = [r for r in rows if "error" not in r]
    lines = ["### Growth: unit ball, default pipeline", "",
             "| h | tets | time (s) | µs per tet | floor ratio | peak RSS (MB) | bytes per tet | min dihedral |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['h']:g} | failed: {r['error']} | | | | | | |")
            continue
        lines.append(
            f"| {r['h']:g} | {r['cells']:,} | {r['total']:.1f} | {1e6 * r['total'] / r['cells']:.1f} | "
            f"{r['floor_ratio']:.1f} | {r['peak_rss_mb']:.0f} | {1048576 * r['peak_rss_mb'] / r['cells']:.0f} | "
            f"{r['min_dihedral']:.1f}° |"
        )
    if len(ok) >= 2:
        x = [math.log(r["cells"]) for r in ok]
        y = [math.log(r["total"]) for r in ok]
        n, mx, my = len(x), sum(x) / len(x), sum(y) / len(y)
        slope = sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)
        per = [r["total"] / r["cells"] for r in ok]
        lines += ["", f"log-log slope of time against tets: **{slope:.2f}**; time per tet varies by "
                      f"**{max(per) / min(per):.2f}×** over the sweep ({n} sizes)."]
    return lines + [""]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.speed", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small sizes")
    ap.add_argument("--no-sweep", action="store_true", help="skip the 20k-1M tet growth sweep")
    ap.add_argument("--peers", help="comma-separated peer tools (default per case; '' for none)")
    ap.add_argument("--cases", help="comma-separated shapes to run (ball, disk, ball4; default all)")
    ap.add_argument("--timeout", type=float, default=900.0, help="per run, seconds")
    ap.add_argument("--out", default=os.path.join(ROOT, "benchmarks", "speed-results.md"))
    ap.add_argument("--delaunay", default="qhull", help="comma-separated Delaunay codes: qhull, shull (default qhull)")
    ap.add_argument("--child", nargs=3, metavar=("SHAPE", "H", "DELAUNAY"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child[0], float(args.child[1]), args.child[2])
        return 0
    codes = args.delaunay.split(",")
    lines = [f"## Speed ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores)", "",
             f"`python -m benchmarks.speed{' '.join([''] + (argv if argv is not None else sys.argv[1:]))}`",
             "", f"load average at the start: {', '.join(f'{x:.1f}' for x in os.getloadavg())}", ""]
    for shape, h, default_peers in QUICK if args.quick else CASES:
        if args.cases and shape not in args.cases.split(","):
            continue
        print(f"ndmesh {shape} h={h} ...", file=sys.stderr, flush=True)
        nd = run_ndmesh(shape, h, args.timeout, codes[0])
        others = [] if shape == "ball4" else [run_ndmesh(shape, h, args.timeout, c) for c in codes[1:]]
        for o in others:
            if "error" in o:
                lines += [f"### {shape}, h={h:g}: ndmesh with {o['delaunay']} failed: {o['error']}", ""]
        others = [o for o in others if "error" not in o]
        if "error" in nd:
            lines += [f"### {shape}, h={h:g}: ndmesh failed: {nd['error']}", ""]
            continue
        peers = default_peers if args.peers is None else [p for p in args.peers.split(",") if p]
        rows = []
        if peers:
            print(f"peers {', '.join(peers)} ...", file=sys.stderr, flush=True)
            rows = run_peers(shape, h, peers, nd["cells"], args.timeout)
        lines += case_table(nd, rows, others)
    if not args.no_sweep:
        sweep = []
        for h in QUICK_SWEEP if args.quick else SWEEP:
            print(f"sweep h={h} ...", file=sys.stderr, flush=True)
            sweep.append(run_ndmesh("ball", h, args.timeout, codes[0]))
        lines += sweep_table(sweep)
    text = "\n".join(lines)
    print(text)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text + "\n")
    os.replace(tmp, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
