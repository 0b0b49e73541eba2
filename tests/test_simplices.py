"""Properties of the simplex combinatorics: boundary facets and open ridges against a plain count."""

from collections import Counter

import numpy as np
import pytest
from scipy.spatial import Delaunay

from ndmesh.simplices import boundary_facets, cell_neighbors, facets, open_ridges


def holed_mesh(d, seed):
    """A Delaunay mesh of random points with 30 % of its cells removed (holes, pinches)."""
    rng = np.random.default_rng(seed)
    p = rng.random((120 if d < 4 else 50, d))
    c = Delaunay(p).simplices
    return c[rng.random(len(c)) < 0.7]


@pytest.mark.parametrize("d", [2, 3, 4])
@pytest.mark.parametrize("seed", [0, 1])
def test_boundary_facets_are_the_facets_counted_once_in_facet_order(d, seed):
    c = holed_mesh(d, seed)
    f = facets(c)
    count = Counter(map(frozenset, f.tolist()))
    once = [k for k, row in enumerate(f.tolist()) if count[frozenset(row)] == 1]
    b, own = boundary_facets(c, with_cells=True)
    assert np.array_equal(b, f[once])  # same facets, same order, same orientation
    assert np.array_equal(own, np.array(once) // (d + 1))
    assert np.array_equal(boundary_facets(c), b)
    nbr = cell_neighbors(c)
    assert np.array_equal(np.sort(np.flatnonzero(nbr.ravel() < 0)), once)


def test_boundary_facets_of_an_empty_mesh():
    b, own = boundary_facets(np.zeros((0, 3), dtype=np.int64), with_cells=True)
    assert b.shape == (0, 2) and own.shape == (0,)


@pytest.mark.parametrize("d", [2, 3, 4])
@pytest.mark.parametrize("seed", [0, 1])
def test_open_ridges_are_the_boundary_ridges_not_counted_twice(d, seed):
    c = holed_mesh(d, seed)
    count = Counter(
        frozenset(f) - {v} for f in map(frozenset, boundary_facets(c).tolist()) for v in f
    )
    expected = sorted(sorted(r) for r, k in count.items() if k != 2)
    got = open_ridges(c)
    assert got.shape[1] == d - 1
    assert sorted(got.tolist()) == expected
    assert len(expected) > 0  # the holes pinch somewhere: the check is not vacuous
    assert len(open_ridges(Delaunay(np.random.default_rng(seed).random((40, d))).simplices)) == 0
