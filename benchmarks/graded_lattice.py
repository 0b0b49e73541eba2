"""Cost of the graded starting lattice: points built, distance evaluations, times.

For each case (a size graded from one point, 2-D, 3-D and 4-D) the starting
points are built once more with a counting copy of the domain (distance
evaluations and the largest single call, the lattice stage's own time), then
the whole mesh is generated (total time, vertices, the smallest dihedral
angle and the mean radius ratio ``q``).

    PYTHONPATH=. python -m benchmarks.graded_lattice
    PYTHONPATH=. python -m benchmarks.graded_lattice --cases ball-3d --seeds 0 1 2
    PYTHONPATH=. python -m benchmarks.graded_lattice --lattice-only --seeds 0 1 2
"""

import argparse
import time
import warnings

import numpy as np

import ndmesh
from ndmesh import quality
from ndmesh.distmesh import boundary2d, lattice
from ndmesh.errors import SizeError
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
    # a 20^3 box, 0.02 at its centre, 1 far away: 1e9 points in the full lattice at 0.02
    "box-spot-3d": lambda: (ndmesh.Box([0] * 3, [20] * 3),
                            lambda p: np.minimum(0.02 + 0.3 * np.linalg.norm(p - 10.0, axis=1), 1.0)),
}


class Counted:
    """A function of points that counts the points it is evaluated at."""

    def __init__(self, f):
        self.f, self.points = getattr(f, "distance", f), 0
        self.fh = getattr(f, "fh", None)  # a DomainSize's function, for graded.slope

    def __call__(self, p):
        self.points += len(p)
        return self.f(p)


def lattice_stage(domain, h, seed):
    """The lattice stage alone: ``(starting points, distance evaluations outside and inside
    the 2-D boundary's tracing, size evaluations, seconds)``."""
    size, h0, _ = as_size_function(h, domain, geps=1e-3)
    geps = 1e-3 * h0
    counter, sizes = Counted(domain), Counted(size)
    domain.distance = counter  # an instance attribute: Geometry.__call__ finds it
    traced = [0]
    trace = boundary2d.boundary_points

    def counted_trace(*args):
        before = counter.points
        out = trace(*args)
        traced[0] += counter.points - before
        return out

    boundary2d.boundary_points = counted_trace
    try:
        tic = time.perf_counter()
        lattice.checked_size(domain.bbox, h0, 5_000_000, **({"size": size} if _graded() else {}))
        p = lattice.initial_points(domain, sizes, h0, False, np.empty((0, domain.dim)), geps,
                                   np.random.default_rng(seed), 5_000_000)
        seconds = time.perf_counter() - tic
    finally:
        del domain.distance
        boundary2d.boundary_points = trace
    return p, counter.points - traced[0], traced[0], sizes.points, seconds


def _graded():
    import inspect

    return "size" in inspect.signature(lattice.checked_size).parameters


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=sorted(CASES), default=list(CASES))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--lattice-only", action="store_true", help="skip the whole mesh")
    args = parser.parse_args(argv)
    print("| case | seed | starting points | distance evaluations (2-D tracing) | size evaluations "
          "| lattice s | generate s | vertices | min dihedral | mean q |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.cases:
        for seed in args.seeds:
            domain, h = CASES[name]()
            try:
                p, evaluations, traced, sizes, seconds = lattice_stage(domain, h, seed)
            except SizeError as exc:
                print(f"| {name} | {seed} | refused: {str(exc)[:60]}... |", flush=True)
                continue
            row = f"| {name} | {seed} | {len(p):,} | {evaluations:,} ({traced:,}) | {sizes:,} | {seconds:.2f} "
            if args.lattice_only:
                print(row + "|", flush=True)
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                tic = time.perf_counter()
                mesh = ndmesh.generate(domain, h, seed=seed)
                total = time.perf_counter() - tic
            low = quality.min_max_dihedral(mesh)[0].min()
            q = quality.radius_ratio(mesh).mean()
            print(row + f"| {total:.1f} | {len(mesh.points):,} | {low:.1f}° | {q:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
