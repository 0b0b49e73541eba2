"""Make the assets of docs/quality.md: the 3-D ball report, histograms and picture.

Run from the repository root::

    python docs/make_quality_report.py            # ball report -> docs/quality-ball*
    python docs/make_quality_report.py --timing   # also time summary() on ~1M tets

Writes ``docs/quality-ball.txt`` (the ``ndmesh quality`` table),
``docs/quality-ball.json``, ``docs/quality-ball-hist.png`` and
``docs/quality-ball.png``.
"""

import argparse
import contextlib
import io
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

import ndmesh
from ndmesh.cli import main


def ball_report():
    """Mesh the unit ball at h = 0.1 and run ``ndmesh quality`` on it."""
    start = time.perf_counter()
    mesh = ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.1)
    elapsed = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        mesh.write("ball.npz")
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            rc = main(["quality", "ball.npz", "--json", os.path.join(HERE, "quality-ball.json"),
                       "--plot", os.path.join(HERE, "quality-ball-hist.png"),
                       "--picture", os.path.join(HERE, "quality-ball.png")])  # fmt: skip
    if rc:
        raise SystemExit(f"ndmesh quality failed with status {rc}")
    table = "\n".join(
        line.rstrip()
        for line in out.getvalue().splitlines()
        if not line.startswith("wrote ")
    )
    with open(os.path.join(HERE, "quality-ball.txt"), "w", encoding="utf-8") as f:
        f.write(table + "\n")
    print(table)
    print(f"generate: {len(mesh.cells)} tetrahedra in {elapsed:.1f} s")


def timing():
    """Time ``summary()`` on a Delaunay mesh of a jittered 56³ lattice (~1.17M tets)."""
    from scipy.spatial import Delaunay

    from ndmesh.quality import summary
    from ndmesh.simplices import oriented

    rng = np.random.default_rng(1)
    g = np.stack(np.meshgrid(*[np.arange(56.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    p = g + rng.uniform(-0.3, 0.3, g.shape)
    start = time.perf_counter()
    mesh = ndmesh.Mesh(p, oriented(p, Delaunay(p).simplices))
    print(
        f"{len(mesh.cells)} tetrahedra; scipy Delaunay took {time.perf_counter() - start:.1f} s"
    )
    for _ in range(3):
        wall, cpu = time.perf_counter(), time.process_time()
        summary(mesh)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        print(f"summary(): {wall:.2f} s wall, {cpu:.2f} s CPU")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--timing", action="store_true", help="also time summary() on ~1M tets"
    )
    args = parser.parse_args()
    ball_report()
    if args.timing:
        timing()
