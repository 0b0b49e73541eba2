"""Measure what the validity gate's tolerances must allow, on the fingerprint cases.

For each case of :data:`benchmarks.fingerprints.CASES` and of :data:`STRESS`
(less exact geometries, unusual runs), and a few seeds, this
prints, over the local target size h(x) at each vertex,

- ``inside``: the largest ``domain.distance`` of all vertices / h (positive:
  outside),
- ``surface``: the largest ``|domain.distance|`` of boundary vertices / h,
- ``volume``: the smallest cell volume / regular volume of its rms edge,

which :mod:`ndmesh.checks` uses to set ``INSIDE_TOL``, ``SURFACE_TOL`` and
``VOLUME_TOL`` with a margin. Results: ``validity_tolerances-results.md``.

    python -m benchmarks.validity_tolerances [--seeds 0 1 2] [--cases disk ball]
"""

import argparse
import json
import os
import tempfile
import time
import warnings

import numpy as np

import ndmesh
from benchmarks.fingerprints import CASES
from ndmesh import checks, simplices


def _sphere_stl(tmp):
    """A closed triangulated sphere: the boundary of a coarse ball mesh."""
    path = os.path.join(tmp, "sphere.stl")
    ndmesh.write(path, ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.3))
    return ndmesh.Surface.from_file(path)


def _ellipsoid():
    """Not a signed distance: ``f = (x/a)^2 + (y/b)^2 + (z/c)^2 - 1``, central-difference gradient."""
    return ndmesh.Implicit(
        lambda p: (p[:, 0] / 1.0) ** 2 + (p[:, 1] / 0.7) ** 2 + (p[:, 2] / 0.5) ** 2 - 1,
        [[-1, -0.7, -0.5], [1, 0.7, 0.5]],
    )


def _ball_bad_gradient(factor, tilt):
    """The unit ball as an Implicit whose gradient is wrong: scaled, and tilted."""
    def gradient(p):
        return factor * (p + tilt * np.roll(p, 1, axis=1)) / np.linalg.norm(p, axis=1)[:, None]

    return ndmesh.Implicit(lambda p: np.linalg.norm(p, axis=1) - 1, [[-1] * 3, [1] * 3],
                           gradient=gradient)


# Beyond the fingerprints: less exact geometries and unusual runs.
# name -> (geometry factory taking a scratch folder, h, generate options)
STRESS = {
    "ellipsoid-implicit": (lambda tmp: _ellipsoid(), 0.15, {}),
    "grid-ball": (lambda tmp: ndmesh.Grid.from_geometry(ndmesh.Ball([0, 0, 0], 1.0), 0.1), 0.2, {}),
    "surface-sphere-stl": (_sphere_stl, 0.2, {}),
    "graded-ball": (
        lambda tmp: ndmesh.Ball([0, 0, 0], 1.0),
        lambda p: 0.08 + 0.2 * np.linalg.norm(p, axis=1),
        {},
    ),
    "ball-3-iterations": (lambda tmp: ndmesh.Ball([0, 0, 0], 1.0), 0.2, {"max_iter": 3}),
    "cube-minus-ball-raw": (
        lambda tmp: ndmesh.Box([-1, -1, -1], [1, 1, 1]) - ndmesh.Ball([0, 0, 0], 0.5),
        0.2,
        {"slivers": False},
    ),
    "implicit-gradient-1.5x": (lambda tmp: _ball_bad_gradient(1.5, 0.0), 0.15, {}),
    "implicit-gradient-tilted": (lambda tmp: _ball_bad_gradient(1.0, 0.3), 0.15, {}),
    "thin-slab": (lambda tmp: ndmesh.Box([0, 0, 0], [1, 1, 0.12]), 0.2, {}),
    "disk-coarse": (lambda tmp: ndmesh.Ball([0, 0], 1.0), 0.7, {}),
}


def _case(name):
    if name in STRESS:
        return STRESS[name]
    make, h, _ = CASES[name]
    return make, h, {}


def measure(name, seed):
    """The three ratios of case ``name`` meshed with ``seed``, as a dict."""
    make, h, options = _case(name)
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        domain = make(tmp)
        tic = time.perf_counter()
        mesh = ndmesh.generate(domain, h, seed=seed, **options)
        seconds = time.perf_counter() - tic
        hl = checks.local_size(mesh.points, h)
        dist = domain.distance(mesh.points) / hl
    bnd = np.unique(simplices.boundary_facets(mesh.cells))
    vol = simplices.signed_volumes(mesh.points, mesh.cells)
    ratio = vol / checks.reference_volumes(mesh.points, mesh.cells)
    return {
        "case": name,
        "seed": seed,
        "dim": mesh.dim,
        "points": len(mesh.points),
        "cells": len(mesh.cells),
        "inside": float(dist.max()),
        "surface": float(np.abs(dist[bnd]).max()),
        "volume": float(ratio.min()),
        "valid": checks.validity(mesh.points, mesh.cells, domain, h=h).valid,
        "seconds": round(seconds, 1),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=sorted({**CASES, **STRESS}),
                        default=list(CASES) + list(STRESS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--json", help="also write the rows to this file")
    args = parser.parse_args(argv)
    rows = []
    for seed in args.seeds:
        for name in args.cases:
            row = measure(name, seed)
            rows.append(row)
            print(
                f"{name:24s} seed {seed} {row['points']:6d} pts  inside {row['inside']:+.2e}"
                f"  surface {row['surface']:.2e}  volume {row['volume']:.2e}"
                f"  valid {row['valid']}  {row['seconds']:5.1f} s",
                flush=True,
            )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
