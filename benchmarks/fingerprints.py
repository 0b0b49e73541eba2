"""Fingerprints: a hash of the mesh of each of a dozen cases, 2-D to 4-D.

A change that only moves code must keep every fingerprint; a change of
behaviour says in its commit which fingerprints changed and why. The cases
cover the paper's loop in each dimension, uniform and graded sizes, CSG
(with a transform), an implicit shape, a surface file with sharp edges, and
a seed other than 0. Each fingerprint is the SHA-256 of the mesh's point
coordinates (float64) and cells (int64), so it is exact to the last bit.

    python -m benchmarks.fingerprints            # compare with fingerprints.json
    python -m benchmarks.fingerprints --write    # record the current ones
    python -m benchmarks.fingerprints --cases disk ball

Exit status 1 when a fingerprint differs from the recorded one.
"""

import argparse
import hashlib
import json
import os
import sys
import tempfile
import time
import warnings

import numpy as np

import ndmesh

HERE = os.path.dirname(os.path.abspath(__file__))
RECORD = os.path.join(HERE, "fingerprints.json")


def _cube_stl(path):
    """A unit cube as an ASCII STL, each face split into 2 x 2 squares (48 facets)."""
    tris = []
    for axis in range(3):
        for side in (0.0, 1.0):
            u, v = [k for k in range(3) if k != axis]
            for i in range(2):
                for j in range(2):
                    quad = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        x = np.zeros(3)
                        x[axis], x[u], x[v] = side, (i + di) / 2, (j + dj) / 2
                        quad.append(x)
                    a, b, c, d = quad
                    tris += [(a, b, c), (a, c, d)]
    with open(path, "w") as f:
        f.write("solid cube\n")
        for t in tris:
            f.write(" facet normal 0 0 0\n  outer loop\n")
            for x in t:
                f.write(f"   vertex {x[0]:.1f} {x[1]:.1f} {x[2]:.1f}\n")
            f.write("  endloop\n endfacet\n")
        f.write("endsolid cube\n")
    return path


def _torus():
    R, r = 1.0, 0.4
    return ndmesh.Implicit(
        lambda p: np.hypot(np.hypot(p[:, 0], p[:, 1]) - R, p[:, 2]) - r,
        [[-1.5, -1.5, -0.5], [1.5, 1.5, 0.5]],
    )


def _spacetime_cylinder():
    ball = ndmesh.Implicit(
        lambda p: np.sqrt((p[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, 1.1]]
    )
    return ball & ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, 1])


def _surface(tmp):
    return ndmesh.Surface.from_file(_cube_stl(os.path.join(tmp, "cube.stl")))


# name -> (geometry factory taking a scratch folder, h, seed)
CASES = {
    "disk": (lambda tmp: ndmesh.Ball([0, 0], 1.0), 0.1, 0),
    "square-hole": (lambda tmp: ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.4), 0.1, 0),
    "polygon-graded": (
        lambda tmp: ndmesh.Polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]),
        lambda p: 0.04 + 0.15 * np.linalg.norm(p - [1.0, 1.0], axis=1),
        0,
    ),
    "ball": (lambda tmp: ndmesh.Ball([0, 0, 0], 1.0), 0.2, 0),
    "ball-seed1": (lambda tmp: ndmesh.Ball([0, 0, 0], 1.0), 0.25, 1),
    "cube": (lambda tmp: ndmesh.Box([0, 0, 0], [1, 1, 1]), 0.2, 0),
    "cube-minus-ball": (
        lambda tmp: ndmesh.Box([-1, -1, -1], [1, 1, 1]) - ndmesh.Ball([0, 0, 0], 0.5), 0.2, 0,
    ),
    "translated-csg": (
        lambda tmp: (ndmesh.Box([0, 0, 0], [1, 1, 1]) - ndmesh.Ball([1, 1, 1], 0.5)).translated(
            [0.3, -0.2, 0.1]
        ),
        0.2,
        0,
    ),
    "cylinder": (lambda tmp: ndmesh.Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0), 0.15, 0),
    "torus-implicit": (lambda tmp: _torus(), 0.15, 0),
    "surface-cube-stl": (_surface, 0.25, 0),
    "ball-4d": (lambda tmp: ndmesh.Ball([0, 0, 0, 0], 1.0), 0.35, 0),
    "box-minus-ball-4d": (
        lambda tmp: ndmesh.Box([-1] * 4, [1] * 4) - ndmesh.Ball([0] * 4, 0.5), 0.45, 0,
    ),
    "spacetime-cylinder-4d": (lambda tmp: _spacetime_cylinder(), 0.4, 0),
}


def fingerprint(mesh):
    """SHA-256 (hex, 16 digits) of ``points (n, d) float64`` then ``cells (m, d+1) int64``."""
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(mesh.points, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(mesh.cells, dtype=np.int64).tobytes())
    return digest.hexdigest()[:16]


def run(name, **generate_options):
    """The mesh of case ``name`` (warnings kept quiet) and its fingerprint."""
    make, h, seed = CASES[name]
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = ndmesh.generate(make(tmp), h, seed=seed, **generate_options)
    return mesh, fingerprint(mesh)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=sorted(CASES), help="only these cases")
    parser.add_argument("--write", action="store_true", help=f"record the fingerprints in {RECORD}")
    args = parser.parse_args(argv)
    recorded = {}
    if os.path.exists(RECORD):
        with open(RECORD) as f:
            recorded = json.load(f)
    names = args.cases or list(CASES)
    changed = 0
    for name in names:
        tic = time.perf_counter()
        mesh, fp = run(name)
        old = recorded.get(name)
        status = "new" if old is None else ("same" if old == fp else "CHANGED")
        changed += status == "CHANGED"
        print(f"{name:24s} {fp}  {status:7s} {len(mesh.points):6d} points {len(mesh.cells):7d} cells"
              f"  {time.perf_counter() - tic:5.1f} s", flush=True)
        recorded[name] = fp
    if args.write:
        with open(RECORD, "w") as f:
            json.dump({k: recorded[k] for k in CASES if k in recorded}, f, indent=1)
            f.write("\n")
        print(f"written: {RECORD}")
        return 0
    if changed:
        print(f"{changed} of {len(names)} fingerprints changed")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
