"""Edge collapse: the result is a valid triangulation of the same domain, never worse."""

import warnings

import numpy as np
import pytest
from scipy.spatial import Delaunay

import ndmesh
from ndmesh.errors import ConvergenceWarning
from ndmesh.improve.slivers import RATIO
from ndmesh.improve.slivers.collapse import collapsed
from ndmesh.improve.slivers.stars import scores
from ndmesh.simplices import boundary_facets, facets, oriented, signed_volumes


def _sorted_rows(a):
    return {tuple(r) for r in np.sort(a, axis=1).tolist()}


def _conforming(cells):
    """Every facet in one or two cells, and no cell twice."""
    _, count = np.unique(np.sort(facets(cells), axis=1), axis=0, return_counts=True)
    return count.max() <= 2 and len(_sorted_rows(cells)) == len(cells)


def _crowded(d, seed):
    """Delaunay cells of jittered lattice points in a box plus one point next to a lattice point."""
    rng = np.random.default_rng(seed)
    axes = [np.arange(5.0)] * d
    x = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    inner = (x > 0).all(axis=1) & (x < 4).all(axis=1)
    x[inner] += 0.15 * rng.uniform(-1, 1, (int(inner.sum()), d))
    w = np.flatnonzero(inner)[len(np.flatnonzero(inner)) // 2]
    x = np.vstack([x, x[w] + 0.04 * rng.normal(size=d)])
    t = oriented(x, Delaunay(x).simplices)
    return x, t[signed_volumes(x, t) > 1e-9], len(x) - 1  # flat cells in the box's faces go


def _mesh_args(points, domain, h, error, budget):
    boundary = np.abs(domain.distance(points)) <= 1e-9 * h
    return {
        "boundary": boundary, "domain": domain, "size": lambda y: np.full(len(y), h),
        "ratio": RATIO, "error": error, "budget": budget,
    }


@pytest.mark.parametrize("d, seed", [(3, 0), (3, 1), (4, 0)])
def test_interior_collapse_keeps_the_triangulation(d, seed):
    x, t, extra = _crowded(d, seed)
    box = ndmesh.Box(np.zeros(d), np.full(d, 4.0))
    s = scores(x, t, RATIO)
    args = _mesh_args(x, box, 1.0, 0.0, 0.0)
    movable = ~args["boundary"]
    new, s2, count = collapsed(x, t, s, s < 10, movable=movable, **args)
    assert count >= 1
    assert (signed_volumes(x, new) > 0).all() and _conforming(new)
    assert np.isclose(signed_volumes(x, new).sum(), 4.0**d, rtol=1e-12)
    assert _sorted_rows(boundary_facets(new)) == _sorted_rows(boundary_facets(t))
    assert np.allclose(s2, scores(x, new, RATIO))
    assert len(np.unique(new)) < len(np.unique(t))  # a vertex went
    old = _sorted_rows(t)
    created = np.array([tuple(r) not in old for r in np.sort(new, axis=1).tolist()])
    assert s2.min() >= s.min() and s2[created].min() > s[(t == extra).any(axis=1)].min()


def _raw(domain, h, seed=0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return ndmesh.generate(domain, h, seed=seed, slivers=False)


def test_boundary_collapses_keep_a_cube_sharp_and_exact():
    cube = ndmesh.Box([0, 0, 0], [1, 1, 1])
    mesh = _raw(cube, 0.25)
    p, t = mesh.points, mesh.cells
    s = scores(p, t, RATIO)
    movable = np.arange(len(p)) >= mesh.info["n_fixed"]
    args = _mesh_args(p, cube, 0.25, 0.0, 0.0)
    new, _, count = collapsed(p, t, s, np.ones(len(t), bool), movable=movable, **args)
    assert count >= 1 and (signed_volumes(p, new) > 0).all() and _conforming(new)
    assert abs(signed_volumes(p, new).sum() - 1.0) <= 1e-12
    on_a_face = [
        any(np.ptp(f[:, k]) < 1e-12 and min(f[0, k], 1 - f[0, k]) < 1e-12 for k in range(3))
        for f in p[boundary_facets(new)]
    ]
    assert all(on_a_face)
    assert set(range(mesh.info["n_fixed"])) <= set(np.unique(new).tolist())  # corners stay


@pytest.mark.parametrize("budget", [0.0, np.inf])
def test_boundary_collapses_on_a_sphere_spend_only_the_volume_budget(budget):
    ball = ndmesh.Ball([0, 0, 0], 1.0)
    mesh = _raw(ball, 0.25)
    p, t = mesh.points, mesh.cells
    s = scores(p, t, RATIO)
    args = _mesh_args(p, ball, 0.25, -np.inf, budget)  # a ball's mesh holds too little volume
    new, _, count = collapsed(p, t, s, s < 20, movable=np.ones(len(p), bool), **args)
    assert (signed_volumes(p, new) > 0).all() and _conforming(new)
    lost = signed_volumes(p, t).sum() - signed_volumes(p, new).sum()
    on_sphere = args["boundary"][np.unique(boundary_facets(new))]
    assert on_sphere.all()
    if budget == 0:
        assert lost <= 1e-12
    else:
        assert count >= 1 and lost > 0  # the budget is what held them back


def test_new_boundary_facets_follow_the_surface_or_cut_no_deeper():
    from ndmesh.improve.slivers.collapse import _on_surface

    cube = ndmesh.Box([0, 0, 0], [1, 1, 1])
    # Triangles near the edge x = y = 1 (z along it): one in the face x = 1, and
    # three cutting the edge with a vertex 0.02, 0.05 and 0.1 in from it on y = 1.
    p = np.array([
        [1, 0.8, 0.2], [1, 0.8, 0.6], [1, 1, 0.4],
        [0.98, 1, 0.4], [0.95, 1, 0.4], [0.9, 1, 0.4], [1, 0.9, 0.2], [1, 0.9, 0.6],
    ])
    face, cut2, cut5, cut10 = [0, 1, 2], [6, 7, 3], [6, 7, 4], [6, 7, 5]
    ok = lambda new, old: _on_surface(p, np.array([new]), np.array(old, dtype=int).reshape(-1, 3), cube)
    assert ok(face, [])  # lies in a face: its normal is the surface's
    assert not ok(cut5, [])  # cuts the edge where the old facets did not
    assert ok(cut5, [cut10]) and ok(cut2, [cut5])  # no deeper than an old cut
    assert not ok(cut10, [cut5])


def test_a_collapse_that_would_pinch_the_boundary_is_refused():
    """Two cells that share only the edge 0-1 pinch the boundary there: four boundary
    facets through it (a collapse into a noise corner of the bunny left two such edges)."""
    from ndmesh.improve.slivers.collapse import _pinches

    apart = np.array([[0, 1, 2, 3], [0, 1, 4, 5]])
    assert _pinches(apart, 0) and _pinches(apart, 1)
    assert not _pinches(apart, 2) and not _pinches(apart[:1], 0)
    fan = np.array([[0, 1, 2, 3], [0, 1, 3, 4], [0, 1, 4, 5], [0, 1, 5, 2]])  # closed round 0-1
    assert not _pinches(fan, 0)
