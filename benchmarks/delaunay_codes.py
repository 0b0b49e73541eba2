"""Delaunay codes against Qhull on ndmesh's own point sets, in one process.

    python -m benchmarks.delaunay_codes                      # 3-D ball h=0.05, 4-D ball h=0.2
    python -m benchmarks.delaunay_codes --cases ball:0.12 --codes qhull,shull

The point sets are those the pipeline hands to the Delaunay code (the far
corners included): the loop's first one (the jittered lattice) and the final
triangulation's (boundary points on the sphere), recorded through
``Settings.delaunay_backend``. Each code that imports triangulates each set
twice (after a warm-up call on 50 random points, so that no import is
timed); the table gives the first call's seconds, its ratio to Qhull's in the
same run, and whether the cells tile the convex hull (volumes adding up to
the hull's), have empty circumspheres, and come out bit-identical the second
time. Codes: ``qhull`` (``scipy.spatial.Delaunay``, as ndmesh calls it),
``shull`` (GPL-3.0, 2-D/3-D), ``adaptive`` (adaptive-triangulation, BSD,
n-D), ``vtk`` (``vtkDelaunay3D``, BSD, 3-D, tolerance 0).
"""

import argparse
import os
import sys
import time
import warnings

import numpy as np
from scipy.spatial import ConvexHull, Delaunay, cKDTree


def _qhull(p):
    return Delaunay(p).simplices


def _shull(p):
    import shull

    return shull.Delaunay(p).simplices


def _adaptive(p):
    import adaptive_triangulation

    return np.array(sorted(adaptive_triangulation.Triangulation(p).simplices))


def _vtk(p):
    import vtk
    from vtk.util import numpy_support

    points = vtk.vtkPoints()
    points.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(p), deep=True))
    cloud = vtk.vtkPolyData()
    cloud.SetPoints(points)
    tetra = vtk.vtkDelaunay3D()
    tetra.SetInputData(cloud)
    tetra.SetTolerance(0.0)
    tetra.Update()
    return numpy_support.vtk_to_numpy(tetra.GetOutput().GetCells().GetConnectivityArray()).reshape(-1, 4)


CODES = {"qhull": (_qhull, (2, 3, 4)), "shull": (_shull, (2, 3)), "adaptive": (_adaptive, (2, 3, 4)),
         "vtk": (_vtk, (3,))}


def point_sets(shape, h):
    """``[(name, points)]``: the first and the last point set the pipeline triangulates."""
    import ndmesh
    from validation.cases import Case, domain

    seen = []

    def record(p):
        seen.append(p.copy())
        return Delaunay(p).simplices

    dom = domain(Case(shape, h))
    settings = ndmesh.Settings.for_dim(dom.dim).replace(delaunay_backend=record)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ndmesh.generate(dom, h, settings=settings, slivers=False)
    return [(f"{shape} h={h:g}, lattice", seen[0]), (f"{shape} h={h:g}, final", seen[-1])]


def properties(p, t):
    """``(tiles, empty)``: the cells fill the hull's volume; no point inside a circumsphere."""
    t = np.asarray(t, dtype=np.int64)
    X = p[t]
    v = np.linalg.det(X[:, 1:] - X[:, :1])
    hull = ConvexHull(p).volume
    from math import factorial

    tiles = abs(np.abs(v).sum() / factorial(p.shape[1]) - hull) <= 1e-9 * hull
    fat = np.abs(v) / factorial(p.shape[1]) > 1e-12 * hull
    A = 2 * (X[fat, 1:] - X[fat, :1])
    b = (X[fat, 1:] ** 2).sum(axis=2) - (X[fat, :1] ** 2).sum(axis=2)
    c = np.linalg.solve(A, b[..., None])[..., 0]
    r = np.sqrt(((X[fat, 0] - c) ** 2).sum(axis=1))
    empty = max(len(i) for i in cKDTree(p).query_ball_point(c, r * (1 - 1e-9))) == 0
    return bool(tiles), bool(empty)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.delaunay_codes", description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default="ball:0.05,ball4:0.2", help="shape:h pairs (validation case shapes)")
    ap.add_argument("--codes", default=",".join(CODES), help="comma-separated: " + ", ".join(CODES))
    args = ap.parse_args(argv)
    lines = [f"`python -m benchmarks.delaunay_codes {' '.join(argv if argv is not None else sys.argv[1:])}`".replace(" `", "`"),
             "", f"load average at the start: {', '.join(f'{x:.1f}' for x in os.getloadavg())}", "",
             "| points | n | code | seconds | Qhull's time / code's | cells | tiles the hull | empty spheres | identical again |",
             "|---|---|---|---|---|---|---|---|---|"]
    warm = np.random.default_rng(0).random((50, 4))
    for code in args.codes.split(","):  # imports and first-call setup outside the timings
        fn, dims = CODES[code]
        for d in dims:
            try:
                fn(warm[:, :d])
            except ImportError:
                break
    for case in args.cases.split(","):
        shape, h = case.split(":")
        for name, p in point_sets(shape, float(h)):
            base = None
            for code in args.codes.split(","):
                fn, dims = CODES[code]
                if p.shape[1] not in dims:
                    continue
                try:
                    t0 = time.perf_counter()
                    t = np.asarray(fn(p))
                    dt = time.perf_counter() - t0
                    again = np.array_equal(t, np.asarray(fn(p)))
                except ImportError:
                    continue
                except Exception as error:  # a code's own failure is a result
                    lines.append(f"| {name} | {len(p):,} | {code} | failed: {str(error).splitlines()[0]} | | | | | |")
                    continue
                base = dt if code == "qhull" else base
                tiles, empty = properties(p, t)
                ratio = f"{base / dt:.2f}" if base else "—"
                lines.append(f"| {name} | {len(p):,} | {code} | {dt:.3f} | {ratio} | {len(t):,} | {tiles} | {empty} | {again} |")
                print(lines[-1], file=sys.stderr, flush=True)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
