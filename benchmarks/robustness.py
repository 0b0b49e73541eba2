"""Robustness sweep: CSG shapes in 3-D and 4-D at a few sizes and seeds.

Each shape is meshed with the default pipeline; the table says whether it
raised, warned, left a cell inverted, a boundary ridge not shared by exactly
two boundary facets (a pinched or open boundary) or a boundary vertex off the surface,
and gives the worst dihedral angle, the cells under 10°, the mean radius
ratio and, where the exact volume is known, the volume error with and
without sliver removal (issue 4: it must not get worse). The shapes are not in issue 4's table; they are what a user of CSG
would try (box minus ball, ball cut by a half-space, space-time cylinder,
box cut by a ball). Output: markdown on stdout and in
``benchmarks/robustness-results.md``.

    PYTHONPATH=. python benchmarks/robustness.py          # about 13 min
"""

import argparse
import os
import platform
import sys
import time
import warnings
from math import gamma

import numpy as np
from scipy.integrate import quad

import ndmesh
from ndmesh import quality
from ndmesh.simplices import boundary_facets, open_ridges

Z3, Z4 = np.zeros(3), np.zeros(4)


def _spacetime():
    ball = ndmesh.Implicit(
        lambda p: np.sqrt((p[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, 1.1]]
    )
    return ball & ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, 1])


def _slices(d, r, a, b):
    """Volume of the part ``a < x_1 < b`` of a d-ball of radius ``r`` at the origin."""
    inner = np.pi ** ((d - 1) / 2) / gamma((d + 1) / 2)  # the unit (d-1)-ball
    return quad(lambda x: inner * max(r * r - x * x, 0.0) ** ((d - 1) / 2), a, b, epsabs=0)[0]


def _two_balls(d, r, c):
    """Volume of the union of two d-balls of radius ``r`` centred at ``±c`` on an axis."""
    return 2 * _slices(d, r, -r, r) - 2 * _slices(d, r, c, r)


SHAPES = [  # (name, geometry factory, sizes, exact volume or None)
    ("3-D cube ∩ ball r=1.2", lambda: ndmesh.Box(Z3, Z3 + 1) & ndmesh.Ball(Z3, 1.2), (0.1,), None),
    ("3-D box − cylinder", lambda: ndmesh.Box(Z3 - 1, Z3 + 1)
     - ndmesh.Cylinder([0, 0, -2], [0, 0, 1], 0.4, 4.0), (0.15, 0.1), 8 - np.pi * 0.16),  # z < 0
    ("3-D ball ∪ ball", lambda: ndmesh.Ball([-0.5, 0, 0], 0.8) | ndmesh.Ball([0.5, 0, 0], 0.8),
     (0.1,), _two_balls(3, 0.8, 0.5)),
    ("4-D box − ball r=0.5", lambda: ndmesh.Box(Z4 - 1, Z4 + 1) - ndmesh.Ball(Z4, 0.5),
     (0.3, 0.25), 16 - np.pi**2 / 2 * 0.5**4),
    ("4-D ball ∩ {t < 0.3}", lambda: ndmesh.Ball(Z4, 1.0)
     & ndmesh.HalfSpace([0, 0, 0, 1], 0.3), (0.25, 0.2), _slices(4, 1.0, -1.0, 0.3)),
    ("4-D ball ∪ ball", lambda: ndmesh.Ball(Z4 - [0.5, 0, 0, 0], 0.8)
     | ndmesh.Ball(Z4 + [0.5, 0, 0, 0], 0.8), (0.25,), _two_balls(4, 0.8, 0.5)),
    ("4-D 3-ball × [0, 1]", _spacetime, (0.3, 0.2), 4 / 3 * np.pi),
    ("4-D box [0,1]⁴ ∩ ball r=1.2", lambda: ndmesh.Box(Z4, Z4 + 1) & ndmesh.Ball(Z4, 1.2),
     (0.25,), None),
]


def run(make, h, seed, exact):
    """One row: what went wrong (if anything), the quality numbers, and the volume
    error against the exact volume with and without sliver removal."""
    tic = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            domain = make()
            mesh = ndmesh.generate(domain, h, seed=seed)
            raw = ndmesh.generate(domain, h, seed=seed, slivers=False) if exact else None
        except Exception as exc:  # noqa: BLE001 (a crash is a finding: report it, go on)
            return {"error": f"{type(exc).__name__}: {exc}"[:120], "seconds": time.perf_counter() - tic}
    lo, hi = quality.min_max_dihedral(mesh.points, mesh.cells)
    on = np.unique(boundary_facets(mesh.cells))
    return {
        "error": "",
        "warnings": len(caught),
        "cells": len(mesh.cells),
        "inverted": int((mesh.volumes() <= 0).sum()),
        "pinched": len(open_ridges(mesh.cells)),
        "off_surface": float(np.abs(domain.distance(mesh.points[on])).max() / h),
        "min_dih": float(lo.min()),
        "max_dih": float(hi.max()),
        "below_10": int((lo < 10).sum()),
        "q_mean": float(quality.radius_ratio(mesh.points, mesh.cells).mean()),
        "volume": None if raw is None else (
            mesh.volumes().sum() / exact - 1, raw.volumes().sum() / exact - 1
        ),
        "seconds": time.perf_counter() - tic,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument(
        "--out", default=os.path.join(os.path.dirname(__file__), "robustness-results.md")
    )
    args = parser.parse_args(argv)
    lines = [
        "# ndmesh robustness sweep: CSG shapes in 3-D and 4-D",
        "",
        (
            f"`PYTHONPATH=. python benchmarks/robustness.py` on {platform.machine()}, Python "
            f"{platform.python_version()}, numpy {np.__version__}. Default pipeline; 'off surface' "
            "is the largest |distance| of a boundary vertex, times h; the volume error is "
            "relative to the exact volume (where it has a closed form or a 1-D integral), with "
            "`slivers=False` in parentheses; the time includes that second run."
        ),
        "",
        (
            "| shape | h | seed | cells | raised / warned | inverted | bad ridges | off surface | min dihedral "
            "| max dihedral | < 10° | mean q | volume error (raw) | time (s) |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print("\n".join(lines))
    for name, make, sizes, exact in SHAPES:
        for h in sizes:
            for seed in args.seeds:
                r = run(make, h, seed, exact)
                if r["error"]:
                    row = f"| {name} | {h} | {seed} | | {r['error']} | | | | | | | | | {r['seconds']:.1f} |"
                else:
                    vol = "—" if r["volume"] is None else "{:+.2e} ({:+.2e}){}".format(
                        *r["volume"], " **worse**" if abs(r["volume"][0]) > abs(r["volume"][1]) else ""
                    )
                    row = (
                        f"| {name} | {h} | {seed} | {r['cells']} | {r['warnings']} warnings | "
                        f"{r['inverted']} | {r['pinched']} | {r['off_surface']:.0e} | {r['min_dih']:.1f}° | "
                        f"{r['max_dih']:.1f}° | {r['below_10']} | {r['q_mean']:.3f} | {vol} | "
                        f"{r['seconds']:.1f} |"
                    )
                print(row, flush=True)
                lines.append(row)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
