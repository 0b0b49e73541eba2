"""Cost of the graded starting lattice: points built, distance evaluations, times.

For each case (a size graded from one point, 2-D, 3-D and 4-D) the starting
points are built once more with a counting copy of the domain (distance
evaluations and the largest single call, the lattice stage's own time), then
the whole mesh is generated (total time, vertices, the smallest dihedral
angle and the mean radius ratio ``q``).

    PYTHONPATH=. python -m benchmarks.graded_lattice
    PYTHONPATH=. python -m benchmarks.graded_lattice --cases ball-3d --seeds 0 1 2
"""

import argparse
import time
import warnings

import numpy as np

import ndmesh
from ndmesh import quality
from ndmesh.distmesh import lattice
from ndmesh.sizing import as_size_function, gradient_limited


def _ball(d, tip, h_max):
    ball = ndmesh.Ball(np.zeros(d), 1.0)
    top = np.zeros(d)
    top[-1] = 1.0
    return ball, gradient_limited([top], [tip], ball.bbox, h_max=h_max)


CASES = {  # name -> () -> (domain, size function)
    "ball-2d": lambda: _ball(2, 0.002, 0.1),
    "ball-3d": lambda: _ball(3, 0.01, 0.2),
    "ball-4d": lambda: _ball(4, 0.04, 0.35),
}


class Counted:
    """Counts the points a geometry's distance is evaluated at."""

    def __init__(self, domain):
        self.domain, self.points, self.calls = domain, 0, 0
        self.distance = domain.distance

    def __call__(self, p):
        self.points += len(p)
        self.calls += 1
        return self.distance(p)


def lattice_stage(domain, h, seed):
    """``(starting points, distance evaluations, seconds)`` of the lattice alone."""
    size, h0, _ = as_size_function(h, domain, geps=1e-3)
    geps = 1e-3 * h0
    counter = Counted(domain)
    domain.distance = counter  # an instance attribute: Geometry.__call__ finds it
    try:
        tic = time.perf_counter()
        lattice.checked_size(domain.bbox, h0, 5_000_000, **({"size": size} if _graded() else {}))
        p = lattice.initial_points(domain, size, h0, False, np.empty((0, domain.dim)), geps,
                                   np.random.default_rng(seed), 5_000_000)
        seconds = time.perf_counter() - tic
    finally:
        del domain.distance
    return p, counter.points, seconds


def _graded():
    import inspect

    return "size" in inspect.signature(lattice.checked_size).parameters


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=sorted(CASES), default=list(CASES))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    args = parser.parse_args(argv)
    print("| case | seed | starting points | distance evaluations | lattice s | generate s "
          "| vertices | min dihedral | mean q |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.cases:
        for seed in args.seeds:
            domain, h = CASES[name]()
            p, evaluations, seconds = lattice_stage(domain, h, seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tic = time.perf_counter()
                mesh = ndmesh.generate(domain, h, seed=seed)
                total = time.perf_counter() - tic
            low = quality.min_max_dihedral(mesh)[0].min()
            q = quality.radius_ratio(mesh).mean()
            print(f"| {name} | {seed} | {len(p):,} | {evaluations:,} | {seconds:.2f} | {total:.1f} "
                  f"| {len(mesh.points):,} | {low:.1f}° | {q:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
