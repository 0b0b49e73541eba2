"""Settings.delaunay_backend: a Delaunay code other than Qhull, checked, with Qhull as the fallback."""

import itertools
import logging

import numpy as np
import pytest
from extras import needs
from scipy.spatial import ConvexHull, Delaunay, cKDTree

import ndmesh
from ndmesh import Settings
from ndmesh.distmesh.delaunay import delaunay_cells
from ndmesh.quality import dihedral_angles, radius_ratio
from ndmesh.simplices import signed_volumes


def _points(kind, d, seed=0):
    """Random points (the first at the centre), or a lattice with points on a sphere (co-spherical,
    the loop's degenerate input)."""
    rng = np.random.default_rng(seed)
    if kind == "random":
        p = rng.random((400, d))
        p[0] = 0.5
        return p
    g = np.array(list(itertools.product(range(7), repeat=d)), float) / 6 * 1.2 - 0.6
    s = rng.normal(size=(200, d))
    return np.vstack([g, s / np.linalg.norm(s, axis=1)[:, None]])


def _assert_delaunay(p, t):
    """``t`` tiles the convex hull of ``p`` and no point lies inside a cell's circumsphere."""
    v = signed_volumes(p, t)
    hull = ConvexHull(p).volume
    assert np.abs(v).sum() == pytest.approx(hull, rel=1e-9)
    fat = np.abs(v) > 1e-9 * hull / len(t)
    X = p[t[fat]]
    A = 2 * (X[:, 1:] - X[:, :1])
    b = (X[:, 1:] ** 2).sum(axis=2) - (X[:, :1] ** 2).sum(axis=2)
    c = np.linalg.solve(A, b[..., None])[..., 0]
    r = np.sqrt(((X[:, 0] - c) ** 2).sum(axis=1))
    inside = cKDTree(p).query_ball_point(c, r * (1 - 1e-9))
    assert max(len(i) for i in inside) == 0


def _reordered(p):
    return Delaunay(p).simplices[::-1, ::-1]


@pytest.mark.parametrize("d", [2, 3, 4])
def test_the_backends_cells_are_taken_when_they_tile_the_hull(d):
    p = _points("random", d)
    np.testing.assert_array_equal(delaunay_cells(p, backend=_reordered), _reordered(p))


def _raises(p):
    raise RuntimeError("internal corruption")


def _one_lost(p):
    return Delaunay(p).simplices[1:]


def _one_twice(p):
    t = Delaunay(p).simplices
    return np.vstack([t, t[:1]])


def _transposed(p):
    return Delaunay(p).simplices.T


def _one_point_less(p):
    """A triangulation of the hull without point 0 (inside it): it tiles the hull."""
    keep = np.arange(1, len(p))
    return keep[Delaunay(p[1:]).simplices]


@pytest.mark.parametrize("backend", [_raises, _one_lost, _one_twice, _transposed, _one_point_less])
def test_qhull_takes_over_from_a_backend_that_fails_and_says_so(backend, caplog):
    p = _points("random", 3)
    with caplog.at_level(logging.WARNING, logger="ndmesh.distmesh.delaunay"):
        t = delaunay_cells(p, backend=backend)
    np.testing.assert_array_equal(t, Delaunay(p).simplices)
    assert "Qhull takes over" in caplog.text


def test_the_pipeline_calls_the_backend_for_every_triangulation():
    calls = []

    def counted(p):
        calls.append(len(p))
        return Delaunay(p).simplices

    s = Settings.for_dim(3).replace(delaunay_backend=counted)
    m = ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.3, settings=s, slivers=False)
    assert len(calls) >= m.info["retriangulations"] + 1
    assert (m.volumes() > 0).all()


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("kind", ["random", "lattice"])
def test_shull_gives_deterministic_delaunay_cells(kind, d):
    shull = needs("shull")
    p = _points(kind, d)
    t = delaunay_cells(p, backend=lambda q: shull.Delaunay(q).simplices)
    _assert_delaunay(p, t)
    np.testing.assert_array_equal(t, delaunay_cells(p, backend=lambda q: shull.Delaunay(q).simplices))


def test_the_ball_meshed_with_shull_meets_the_quality_bounds():
    shull = needs("shull")
    s = Settings.for_dim(3).replace(delaunay_backend=lambda q: shull.Delaunay(q).simplices)
    ball = ndmesh.Ball([0, 0, 0], 1.0)
    m = ndmesh.generate(ball, 0.15, settings=s)
    again = ndmesh.generate(ball, 0.15, settings=s)
    np.testing.assert_array_equal(m.cells, again.cells)
    np.testing.assert_array_equal(m.points, again.points)
    assert (m.volumes() > 0).all()
    assert dihedral_angles(m.points, m.cells).min() >= s.sliver_target - 0.1
    assert radius_ratio(m.points, m.cells).mean() > 0.9
    assert m.volumes().sum() == pytest.approx(4 / 3 * np.pi, rel=0.02)
