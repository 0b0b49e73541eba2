"""4-D sliver removal: mean quality against time, the trade-off behind issue 4's 4-D shortfalls.

Issue 4 asks, in 4-D, for mean radius ratio q >= 0.85 and for sliver removal
costing at most as much as the DistMesh loop. Neither is met by the default;
this sweep shows how they pull against each other. It meshes the 4-D unit
ball and the ball minus a ball (r = 0.5) at h = 0.2 with three settings of
the stages after the loop, passed as ``ndmesh.Settings``:

* ``default``: 8 ODT rounds of 2 sweeps, sliver aim 15°, one polish sweep;
* ``short``: 2 ODT rounds of 3 sweeps, aim 15°, no polish;
* ``bare``: no ODT, aim 10° (the issue's bound), no polish.

For each it prints the mean q, the worst dihedral angle, the loop time and
the ratio (ODT + sliver stage) / loop, per seed. Output: markdown on stdout
and in ``benchmarks/tradeoff_4d-results.md``.

    PYTHONPATH=. python benchmarks/tradeoff_4d.py        # about 3 min
"""

import argparse
import os
import platform
import sys

import numpy as np

import ndmesh
from ndmesh import quality
from ndmesh.settings import Settings

Z4 = np.zeros(4)
SHAPES = [
    ("4-D unit ball", lambda: ndmesh.Ball(Z4, 1.0)),
    ("4-D ball minus ball r=0.5", lambda: ndmesh.Ball(Z4, 1.0) - ndmesh.Ball(Z4, 0.5)),
]
DEFAULT = Settings.for_dim(4)
SETTINGS = {
    "default": DEFAULT,
    "short": DEFAULT.replace(odt_rounds=2, odt_sweeps=3, polish_sweeps=0),
    "bare": DEFAULT.replace(stages=("slivers",), polish_sweeps=0, sliver_target=10.0),
}


def run(make, setting, seed, h=0.2):
    """One mesh with the Settings named ``setting``."""
    mesh = ndmesh.generate(make(), h, seed=seed, settings=SETTINGS[setting])
    t = mesh.info["timings"]
    after = t.get("odt", 0.0) + t["slivers"]
    loop = t["total"] - after
    return {
        "q": float(quality.radius_ratio(mesh.points, mesh.cells).mean()),
        "min": mesh.info["slivers"]["min_dihedral_after"],
        "loop": loop,
        "after": after,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument(
        "--out",
        default=os.path.join(os.path.dirname(__file__), "tradeoff_4d-results.md"),
    )
    args = parser.parse_args(argv)
    lines = [
        "# 4-D sliver removal: mean quality against time (issue 4)",
        "",
        (
            f"`PYTHONPATH=. python benchmarks/tradeoff_4d.py` on {platform.machine()} "
            f"({os.cpu_count()} cores, shared), Python {platform.python_version()}, numpy {np.__version__}. "
            "Targets: mean q >= 0.85, (ODT + sliver stage) / loop <= 1, min dihedral >= 10°. "
            "Single runs on a shared machine: times are noisy."
        ),
        "",
        "| shape | setting | seed | mean q | min dihedral | loop (s) | ODT + slivers (s) | ratio |",
        "|---|---|---|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    for title, make in SHAPES:
        for setting in SETTINGS:
            for seed in args.seeds:
                r = run(make, setting, seed)
                row = (
                    f"| {title} | {setting} | {seed} | {r['q']:.3f} | {r['min']:.1f}° | "
                    f"{r['loop']:.1f} | {r['after']:.1f} | {r['after'] / r['loop']:.2f} |"
                )
                print(row, flush=True)
                lines.append(row)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
