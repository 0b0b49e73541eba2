"""The 2-D flip repair gives the restricted Delaunay triangulation of moved points."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

import ndmesh
from ndmesh.distmesh import delaunay, flips2d
from ndmesh.simplices import cell_neighbors, signed_volumes


def square_mesh(seed, k=12):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, k + 1)
    g = np.stack(np.meshgrid(s, s), -1).reshape(-1, 2)
    inner = (g > 0).all(axis=1) & (g < 1).all(axis=1)
    g[inner] += 0.2 / k * (rng.random((inner.sum(), 2)) - 0.5)
    t = Delaunay(g).simplices
    t[signed_volumes(g, t) < 0, :2] = t[signed_volumes(g, t) < 0, 1::-1]
    return g, t, inner


def as_set(cells):
    return set(map(tuple, np.sort(cells, axis=1)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_vertex_moved_into_a_neighbour_cell_is_repaired(seed):
    p, t, inner = square_mesh(seed)
    dist = ndmesh.Box([0, 0], [1, 1]).distance
    rng = np.random.default_rng(seed)
    v = rng.choice(np.flatnonzero(inner))
    c = np.flatnonzero((t == v).any(axis=1))[0]
    u, w = t[c][t[c] != v]  # move v just across its opposite edge u-w
    q = p.copy()
    mid = (p[u] + p[w]) / 2
    q[v] = mid + 0.15 * (mid - p[v])
    assert (signed_volumes(q, t) <= 0).any()
    r = flips2d.retriangulated(q, t, dist, 1e-6)
    assert r is not None
    assert (signed_volumes(q, r) > 0).all()
    assert as_set(r) == as_set(delaunay.inside_simplices(q, dist, 1e-6, h=1 / 12))
    assert np.array_equal(t, square_mesh(seed)[1])  # input unchanged


def test_cells_outside_the_domain_are_dropped():
    p, t, inner = square_mesh(3)
    dist = (ndmesh.Box([0, 0], [1, 1]) - ndmesh.Ball([1, 1], 0.3)).distance
    r = flips2d.retriangulated(p, t, dist, 1e-6)
    assert len(r) < len(t)
    assert (dist(p[r].mean(axis=1)) < -1e-6).all()
    assert (signed_volumes(p, r) > 0).all()


def test_neighbors_match_cell_neighbors():
    p, t, _ = square_mesh(4)
    t = t[np.random.default_rng(4).random(len(t)) < 0.8]
    assert np.array_equal(flips2d._neighbors(t, len(p)), cell_neighbors(t))
