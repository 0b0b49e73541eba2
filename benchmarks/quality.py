"""Worst-element benchmark: ndmesh's sliver removal next to gmsh+Netgen and TetGen.

Runs the cases of issue 4 with ndmesh (the DistMesh loop and the sliver stage
timed apart, seeds 0, 1, 2), and, when installed, gmsh (Delaunay + Netgen
optimizer) and TetGen (``pq1.2/10``, ``O7/7``, on gmsh's surface mesh of the
same shape) at a similar cell count, in the same run. Every metric comes from
:mod:`ndmesh.quality`. The peers' published figures (issue 4) are printed
next to them. Output: a markdown table on stdout and in
``benchmarks/quality-results.md``.

    PYTHONPATH=. python benchmarks/quality.py            # full (about 15 min)
    PYTHONPATH=. python benchmarks/quality.py --quick    # small cases, seed 0
"""

import argparse
import importlib.util
import math
import os
import platform
import sys
import tempfile
import warnings
from dataclasses import dataclass

import numpy as np

import ndmesh
from ndmesh import quality
from ndmesh.errors import ConvergenceWarning

BALL3 = 4 / 3 * math.pi


@dataclass(frozen=True)
class Case:
    name: str
    title: str
    make: object  # () -> Geometry
    h: float
    exact: float  # exact volume
    kind: str  # "smooth", "sharp" or "4-D": which targets apply
    peer_shape: str = None  # validation.cases shape for the live peers


def _spacetime_cylinder():
    ball = ndmesh.Implicit(
        lambda p: np.sqrt((p[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, 1.1]]
    )
    return ball & ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, 1])


def _smooth_csg():
    a, b = ndmesh.Ball([-0.4, 0, 0], 0.7), ndmesh.Ball([0.4, 0, 0], 0.7)
    return a.smooth_union(b, 0.2)


CASES = [
    Case(
        "ball-h0.05",
        "unit ball, h=0.05",
        lambda: ndmesh.Ball([0, 0, 0], 1.0),
        0.05,
        BALL3,
        "smooth",
        "ball",
    ),
    Case(
        "ball-h0.1",
        "unit ball, h=0.1",
        lambda: ndmesh.Ball([0, 0, 0], 1.0),
        0.1,
        BALL3,
        "smooth",
        "ball",
    ),
    Case(
        "cube-h0.1",
        "cube [0,1]^3, h=0.1",
        lambda: ndmesh.Box([0, 0, 0], [1, 1, 1]),
        0.1,
        1.0,
        "sharp",
        "cube",
    ),
    Case(
        "cube-minus-ball-h0.1",
        "cube [-1,1]^3 minus ball r=0.5, h=0.1",
        lambda: ndmesh.Box([-1, -1, -1], [1, 1, 1]) - ndmesh.Ball([0, 0, 0], 0.5),
        0.1,
        8 - BALL3 / 8,
        "sharp",
        "cube-minus-ball",
    ),
    Case(
        "cylinder-h0.1",
        "cylinder r=0.5, height 1, h=0.1",
        lambda: ndmesh.Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0),
        0.1,
        math.pi * 0.25,
        "sharp",
    ),
    Case(
        "torus-h0.1",
        "torus R=1, r=0.4, h=0.1",
        lambda: ndmesh.Torus([0, 0, 0], 1.0, 0.4),
        0.1,
        2 * math.pi**2 * 0.16,
        "smooth",
        "torus",
    ),
    Case(
        "ball4-h0.2",
        "4-D unit ball, h=0.2",
        lambda: ndmesh.Ball(np.zeros(4), 1.0),
        0.2,
        math.pi**2 / 2,
        "4-D",
    ),
    Case(
        "shell4-h0.2",
        "4-D ball minus ball r=0.5, h=0.2",
        lambda: ndmesh.Ball(np.zeros(4), 1.0) - ndmesh.Ball(np.zeros(4), 0.5),
        0.2,
        math.pi**2 / 2 * (1 - 0.5**4),
        "4-D",
    ),
    Case(  # not in issue 4's table: a space-time domain whose rims are CSG creases
        "spacetime4-h0.25",
        "4-D space-time cylinder (unit 3-ball × [0,1], by CSG), h=0.25 (not in issue 4's table)",
        _spacetime_cylinder,
        0.25,
        4 / 3 * math.pi,
        "4-D",
    ),
    Case(  # not in issue 4's table: a space-time slab with sharp 2-faces and edges
        "box4-h0.25",
        "4-D box [0,1]^4, h=0.25 (not in issue 4's table)",
        lambda: ndmesh.Box(np.zeros(4), np.ones(4)),
        0.25,
        1.0,
        "4-D",
    ),
    Case(  # not in issue 4's table: the cube's edges end on the sphere at CSG corners
        "cube-and-ball-h0.1",
        "cube [0,1]^3 ∩ ball r=1.2 at the origin, h=0.1 (not in issue 4's table)",
        lambda: ndmesh.Box([0, 0, 0], [1, 1, 1]) & ndmesh.Ball([0, 0, 0], 1.2),
        0.1,
        0.7979645340118305,  # scipy.integrate.dblquad of min(1, sqrt(1.44 - x² - y²)), error 1e-13
        "sharp",
    ),
    Case(  # not in issue 4's table: flat 2-faces and a spherical hole
        "box4-minus-ball-h0.25",
        "4-D box [-1,1]^4 minus ball r=0.5, h=0.25 (not in issue 4's table)",
        lambda: ndmesh.Box(-np.ones(4), np.ones(4)) - ndmesh.Ball(np.zeros(4), 0.5),
        0.25,
        16 - math.pi**2 / 2 * 0.5**4,
        "4-D",
    ),
]
QUICK = [
    Case(
        "ball-h0.2",
        "unit ball, h=0.2",
        lambda: ndmesh.Ball([0, 0, 0], 1.0),
        0.2,
        BALL3,
        "smooth",
        "ball",
    ),
    Case(
        "cube-h0.25",
        "cube [0,1]^3, h=0.25",
        lambda: ndmesh.Box([0, 0, 0], [1, 1, 1]),
        0.25,
        1.0,
        "sharp",
        "cube",
    ),
    Case(
        "ball4-h0.4",
        "4-D unit ball, h=0.4",
        lambda: ndmesh.Ball(np.zeros(4), 1.0),
        0.4,
        math.pi**2 / 2,
        "4-D",
    ),
]
TARGETS = {  # issue 4: (min dihedral, max dihedral, mean q, smallest q)
    "smooth": (25.0, 150.0, 0.92, 0.3),
    "sharp": (20.0, None, 0.90, None),
    "4-D": (10.0, None, 0.85, None),
}
# Issue 4's peer figures on this machine: min dihedral °, mean q, wall time s.
PUBLISHED = {
    "ball-h0.05": {
        "gmsh + Netgen": (23.0, 0.876, 16.5),
        "pytetwild": (16.1, 0.900, 144),
        "CGAL (pygalmesh)": (12.4, 0.816, 16.7),
        "SeismicMesh": (10.0, 0.883, 29.6),
        "TetGen (q1.5/10)": (1.8, 0.842, 3.0),
        "pydistmesh": (0.2, 0.908, 240),
    },
    "ball-h0.1": {
        "gmsh + Netgen": (25.6, 0.865, None),
        "pytetwild": (17.8, 0.853, None),
        "CGAL (pygalmesh)": (12.7, 0.812, None),
        "SeismicMesh": (10.1, 0.888, None),
        "TetGen (q1.5/10)": (2.1, 0.834, None),
        "pydistmesh": (2.0, 0.907, None),
    },
    "cube-h0.1": {
        "gmsh + Netgen": (21.8, 0.836, None),
        "pytetwild": (22.2, 0.864, None),
        "CGAL (pygalmesh)": (12.7, 0.805, None),
        "SeismicMesh": (10.1, 0.853, None),
        "TetGen (q1.5/10)": (2.1, 0.824, None),
        "pydistmesh": (1.4, 0.891, None),
    },
    "cube-minus-ball-h0.1": {
        "gmsh + Netgen": (20.9, 0.858, None),
        "pytetwild": (18.6, 0.872, None),
        "CGAL (pygalmesh)": (12.1, 0.810, None),
        "SeismicMesh": (10.0, 0.856, None),
        "TetGen (q1.5/10)": (2.5, 0.831, None),
        "pydistmesh": (1.3, 0.905, None),
    },
    "ball4-h0.2": {"pydistmesh": (0.4, 0.790, 124)},
}


def measure(points, cells, exact):
    """The table's numbers for one mesh (cells oriented first, as the peers differ)."""
    from ndmesh.simplices import compacted, oriented

    p, c = compacted(
        np.asarray(points, float), oriented(points, np.asarray(cells, np.int64))
    )
    q = quality.radius_ratio(p, c)
    lo, hi = quality.min_max_dihedral(p, c)
    volume = float(quality.signed_volume(p, c).sum())
    return {
        "cells": len(c),
        "min_dih": float(lo.min()),
        "max_dih": float(hi.max()),
        "q_mean": float(q.mean()),
        "q_min": float(q.min()),
        "below_10": int((lo < 10).sum()),
        "vol_err": (volume - exact) / exact,
    }


def run_ndmesh(case, seed):
    domain = case.make()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        raw = ndmesh.generate(domain, case.h, seed=seed, slivers=False)
        mesh = ndmesh.generate(domain, case.h, seed=seed)  # the default pipeline
    row = measure(mesh.points, mesh.cells, case.exact)
    before = measure(raw.points, raw.cells, case.exact)
    timings = mesh.info["timings"]
    stage = timings.get("odt", 0.0) + timings["slivers"]  # 4-D: ODT sweeps first
    row.update(
        t_loop=timings["total"] - stage,
        t_slivers=stage,
        raw_min=before["min_dih"],
        raw_q=before["q_mean"],
    )
    row["raw_vol_err"] = before["vol_err"]
    return row


def _installed(name):
    return importlib.util.find_spec(name) is not None


def _calibrated(tool, vcase, target_cells, surface):
    """Run a validation tool, rescaling its size parameter once toward ``target_cells``."""
    value = tool.initial(vcase, target_cells)
    out = tool.mesh(vcase, value, surface)
    ratio = len(out["cells"]) / target_cells
    if abs(ratio - 1) > 0.15:
        out = tool.mesh(vcase, tool.rescale(value, ratio), surface)
    return out


def run_peers(case, target_cells):
    """gmsh+Netgen and TetGen rows for ``case`` (those installed), via ``validation.tools``."""
    rows = {}
    if case.peer_shape is None:
        return rows
    from validation.cases import Case as VCase

    vcase = VCase(case.peer_shape, case.h)
    if _installed("gmsh"):
        from validation.tools import gmsh_netgen

        out = _calibrated(gmsh_netgen, vcase, target_cells, None)
        rows["gmsh Delaunay + Netgen (live)"] = {
            **measure(out["points"], out["cells"], case.exact),
            "t": out["seconds"],
        }
        if _installed("tetgen"):
            from validation.tools import surface, tetgen_tool

            shell = surface.make(vcase)
            out = _calibrated(tetgen_tool, vcase, target_cells, shell)
            label = f"TetGen {tetgen_tool.QUALITY} {tetgen_tool.OPTIMIZE} (live)"
            rows[label] = {
                **measure(out["points"], out["cells"], case.exact),
                "t": out["seconds"],
            }
    return rows


def _met(case, row):
    lo, hi, qm, qmin = TARGETS[case.kind]
    ok = row["min_dih"] >= lo and row["q_mean"] >= qm
    ok &= hi is None or row["max_dih"] <= hi
    ok &= qmin is None or row["q_min"] >= qmin
    ok &= abs(row["vol_err"]) <= abs(row["raw_vol_err"]) * (1 + 1e-9) + 1e-12
    return "yes" if ok else "**no**"


def table(case, rows, peers):
    lo, hi, qm, qmin = TARGETS[case.kind]
    goal = f"min ≥ {lo:g}°" + (f", max ≤ {hi:g}°" if hi else "") + f", mean q ≥ {qm:g}"
    goal += f", q ≥ {qmin:g}" if qmin else ""
    out = [
        f"### {case.title}  (targets: {goal}, volume error not worse)",
        "",
        "| mesher | cells | min dihedral | max dihedral | mean q | min q | < 10° | volume error | time (s) | targets |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for seed, r in rows.items():
        out.append(
            f"| ndmesh seed {seed} | {r['cells']} | {r['min_dih']:.1f}° (raw {r['raw_min']:.1f}°) "
            f"| {r['max_dih']:.1f}° | {r['q_mean']:.3f} (raw {r['raw_q']:.3f}) | {r['q_min']:.3f} "
            f"| {r['below_10']} | {r['vol_err']:+.2e} (raw {r['raw_vol_err']:+.2e}) "
            f"| {r['t_loop']:.1f} + {r['t_slivers']:.1f} | {_met(case, r)} |"
        )
    for label, r in peers.items():
        out.append(
            f"| {label} | {r['cells']} | {r['min_dih']:.1f}° | {r['max_dih']:.1f}° | {r['q_mean']:.3f} "
            f"| {r['q_min']:.3f} | {r['below_10']} | {r['vol_err']:+.2e} | {r['t']:.1f} | |"
        )
    for label, (dmin, qmean, sec) in PUBLISHED.get(case.name, {}).items():
        t = f"{sec:g}" if sec else ""
        out.append(
            f"| {label} (issue 4) | | {dmin:.1f}° | | {qmean:.3f} | | | | {t} | |"
        )
    return "\n".join(out) + "\n"


def _header(args):
    versions = []
    for name in ("numpy", "scipy", "gmsh", "tetgen"):
        if _installed(name):
            mod = __import__(name)
            versions.append(f"{name} {getattr(mod, '__version__', '?')}")
    return (
        "# ndmesh sliver removal: worst element vs gmsh+Netgen and TetGen\n\n"
        f"`PYTHONPATH=. python benchmarks/quality.py{' --quick' if args.quick else ''}` on "
        f"{platform.machine()} ({os.cpu_count()} cores, shared), Python {platform.python_version()}, "
        f"{', '.join(versions)}.\n\n"
        "ndmesh time is `DistMesh loop + sliver removal` of the default `ndmesh.generate` (in 4-D "
        "sliver removal starts with ODT sweeps); 'raw' is `generate(..., slivers=False)`. Live peers are calibrated once toward ndmesh's seed-0 cell count; the TetGen "
        "input surface is gmsh's surface mesh of the same shape at h. Every metric is computed "
        "by `ndmesh.quality` (q = d·r/R). Single runs on a shared machine: times are noisy.\n"
    )


def _write(path, text):
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small cases, seed 0 only")
    parser.add_argument(
        "--seeds", type=int, nargs="+", default=None, help="default 0 1 2 (quick: 0)"
    )
    parser.add_argument("--cases", nargs="+", default=None, help="case names to run")
    parser.add_argument(
        "--no-peers", action="store_true", help="skip the live gmsh and TetGen runs"
    )
    parser.add_argument(
        "--out",
        default=None,
        help="markdown output (default benchmarks/quality-results.md)",
    )
    args = parser.parse_args(argv)
    pool = QUICK if args.quick else CASES
    cases = [c for c in pool if args.cases is None or c.name in args.cases]
    seeds = args.seeds or ([0] if args.quick else [0, 1, 2])
    default = "quality-results-quick.md" if args.quick else "quality-results.md"
    out_path = args.out or os.path.join(
        os.path.dirname(os.path.abspath(__file__)), default
    )
    parts = [_header(args)]
    print(parts[0], flush=True)
    for case in cases:
        rows = {seed: run_ndmesh(case, seed) for seed in seeds}
        peers = {} if args.no_peers else run_peers(case, rows[seeds[0]]["cells"])
        parts.append(table(case, rows, peers))
        print(parts[-1], flush=True)
    _write(out_path, "\n".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
