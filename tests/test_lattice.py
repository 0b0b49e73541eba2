"""The starting lattice: density, nested sub-lattices and size thinning."""

import numpy as np
import pytest

from ndmesh.distmesh.lattice import lattice, thinned
from ndmesh.errors import SizeError


@pytest.mark.parametrize("d", [2, 3, 4])
def test_density_is_one_point_per_h_to_the_d(d):
    h0 = 0.1
    p = lattice(np.array([np.zeros(d), np.ones(d)]), h0, rng=np.random.default_rng(0), max_points=1e7)
    # Cell sides: hexagonal (h0, sqrt(3) h0) in 2-D, body-centred h0 2^(1/d) above.
    step = np.array([h0, np.sqrt(3) * h0]) if d == 2 else np.full(d, h0 * 2 ** (1 / d))
    K = 3  # a window of K cells per axis, offset by a quarter cell, holds 2 K^d points
    lo = step / 4 + step
    inside = ((p >= lo) & (p < lo + K * step)).all(axis=1)
    assert inside.sum() == 2 * K**d
    expected = 1 / h0**d if d > 2 else 2 / (np.sqrt(3) * h0**2)
    assert inside.sum() / np.prod(K * step) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("d", [2, 3])
def test_levels_are_nested_scaled_lattices(d):
    bbox = np.array([np.zeros(d), np.ones(d)])
    h0 = {2: 0.005, 3: 0.02}[d]
    p, lev = lattice(bbox, h0, rng=np.random.default_rng(0), max_points=1e7, with_levels=True)
    coarse = lattice(bbox, 2 * h0, rng=np.random.default_rng(0), max_points=1e7)
    inner = lambda x: x[(x > 0.2).all(axis=1) & (x < 0.8).all(axis=1)]  # noqa: E731
    # Level >= 1 points are the lattice at twice the spacing: same density.
    assert len(inner(p[lev >= 1])) == pytest.approx(len(inner(coarse)), rel=0.1)
    assert len(inner(p[lev >= 1])) == pytest.approx(len(inner(p)) / 2**d, rel=0.1)


@pytest.mark.parametrize("r", [0.0, 0.3, 1.0, 1.7])
def test_thinning_matches_the_size_on_average(r):
    d, n = 3, 200_000
    lev = np.random.default_rng(1).choice([0, 1, 2, 3], n, p=[1 - 1 / 8, 1 / 8 - 1 / 64, 1 / 64 - 1 / 512, 1 / 512])
    keep = thinned(np.full(n, 2.0**r), 1.0, lev, d, np.random.default_rng(2))
    assert keep.mean() == pytest.approx(2.0 ** (-d * r), rel=0.05)


def test_memory_guard_names_the_estimate():
    with pytest.raises(SizeError, match="max_points"):
        lattice(np.array([[0, 0, 0], [1, 1, 1.0]]), 1e-3, rng=np.random.default_rng(0), max_points=1e6)
