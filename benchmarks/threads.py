"""Do two cores pay? Thread speed-ups of the pipeline's heaviest kernels.

    python -m benchmarks.threads

ndmesh's time goes to Qhull (scipy.spatial.Delaunay) and to vectorised numpy
kernels (forces, the quality of many cells, the sliver stage's trial stars).
This script runs each kernel once serially and once split in two halves on
two threads, in the same process, and prints the speed-up. numpy and Qhull
release the GIL, so a speed-up near 2 would mean threads pay; the printed
ratios say whether they do on this machine.
"""

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import Delaunay

import ndmesh
from ndmesh import quality
from ndmesh.simplices import oriented


def _best(fn, repeat):
    times = []
    for _ in range(repeat):
        tic = time.perf_counter()
        fn()
        times.append(time.perf_counter() - tic)
    return min(times)


def _halves(fn, a, b):
    with ThreadPoolExecutor(2) as pool:
        list(pool.map(fn, [a, b]))


def kernels(n_points, seed):
    """``(name, serial job, (half A, half B, job on a half))`` for each kernel."""
    rng = np.random.default_rng(seed)
    p = rng.random((n_points, 3))
    t = oriented(p, Delaunay(p).simplices)
    half = len(t) // 2
    metrics = lambda c: quality.metrics(p, c)  # noqa: E731
    X = p[t]
    stars = lambda x: quality.min_max_dihedral(  # noqa: E731  (the sliver stage's trial-star kernel)
        x.reshape(-1, 3), np.arange(4 * len(x)).reshape(-1, 4)
    )
    q = rng.random((n_points // 2, 3))
    return [
        (f"quality.metrics, {len(t):,} tets", lambda: metrics(t), (t[:half], t[half:], metrics)),
        (f"trial-star dihedrals, {len(t):,} tets", lambda: stars(X), (X[:half], X[half:], stars)),
        (
            f"two Qhull calls of {len(q):,} points",
            lambda: [Delaunay(q), Delaunay(q)],
            (q, q, Delaunay),
        ),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=150_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"ndmesh {ndmesh.__version__}; numpy {np.__version__}; best of {args.repeat}")
    print("| kernel | serial (s) | two threads (s) | speed-up |")
    print("|---|---|---|---|")
    for name, serial, (a, b, job) in kernels(args.points, seed=0):
        t1 = _best(serial, args.repeat)
        t2 = _best(lambda: _halves(job, a, b), args.repeat)
        print(f"| {name} | {t1:.2f} | {t2:.2f} | {t1 / t2:.2f} |")


if __name__ == "__main__":
    main()
