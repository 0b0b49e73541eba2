"""ODT smoothing: circumcentres, the update's fixed points, and the 4-D pipeline."""

import itertools

import numpy as np
import pytest
from scipy.spatial import Delaunay

import ndmesh
from ndmesh import quality
from ndmesh.constraints import FIXED, FRAME, FREE, SLIDE, classified
from ndmesh.improve import odt
from ndmesh.simplices import boundary_facets, oriented, signed_volumes


@pytest.mark.parametrize("d", [2, 3, 4])
def test_circumcentre_is_equidistant_from_the_vertices(d):
    rng = np.random.default_rng(d)
    p = rng.random((30, d))
    t = oriented(p, Delaunay(p).simplices)
    c = odt.circumcentres(p, t)
    dist = np.sqrt(((p[t] - c[:, None]) ** 2).sum(axis=2))  # (m, d + 1)
    assert np.allclose(dist, dist[:, :1], rtol=1e-8)


@pytest.mark.parametrize("d", [2, 3, 4])
def test_symmetric_star_centre_is_its_own_target(d):
    # The centre of a point-symmetric cloud is the volume-weighted circumcentre
    # mean of its star: the (unique) Delaunay cells around it come in pairs ±τ.
    half = np.random.default_rng(d).uniform(-1, 1, (4 * d, d))
    p = np.vstack([np.zeros(d), half, -half])
    t = oriented(p, Delaunay(p).simplices)
    goal = odt.targets(p, t)
    assert np.allclose(goal[0], 0.0, atol=1e-9)


def test_sweep_moves_a_displaced_centre_back_and_keeps_the_rest():
    corners = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))
    p = np.vstack([[0.2, -0.1, 0.15], corners])
    t = oriented(p, Delaunay(p).simplices)
    box = ndmesh.Box([-1] * 3, [1] * 3)
    c = classified(p, t, box, np.arange(len(p)) > 0, lambda x: np.full(len(x), 1.0))
    assert (c.kind[1:] == FIXED).all() and c.kind[0] == FREE
    before = p.copy()
    q = odt.sweep(p, t, box, c, omega=0.7)
    assert np.array_equal(p, before)  # the input is not changed
    assert np.array_equal(q[1:], p[1:])  # only the interior vertex moved
    assert np.linalg.norm(q[0]) < np.linalg.norm(p[0])


def test_sliding_vertices_stay_on_the_surface():
    ball = ndmesh.Ball([0, 0, 0], 1.0)
    mesh = ndmesh.generate(ball, 0.35, slivers=False)
    p, t = mesh.points, mesh.cells
    on = np.zeros(len(p), dtype=bool)
    on[boundary_facets(t)] = True
    c = classified(p, t, ball, np.zeros(len(p), dtype=bool), lambda x: np.full(len(x), 0.35))
    assert (c.kind[on] == SLIDE).all() and c.untilted[on].mean() > 0.9
    q = odt.sweep(p, t, ball, c, omega=0.7)
    assert np.abs(ball(q[on])).max() < 1e-9
    assert not np.array_equal(q[on], p[on])  # they did slide


def test_four_d_pipeline_runs_odt_and_stays_valid():
    ball = ndmesh.Ball([0, 0, 0, 0], 1.0)
    mesh = ndmesh.generate(ball, 0.45, seed=1)
    assert mesh.info["timings"]["odt"] > 0
    assert mesh.info["odt"]["sweeps"] >= 1
    assert (mesh.volumes() > 0).all()
    bnd = np.unique(mesh.boundary_facets())
    assert np.abs(ball(mesh.points[bnd])).max() <= 1e-3 * 0.45
    raw = ndmesh.generate(ball, 0.45, seed=1, slivers=False)
    assert quality.radius_ratio(mesh).mean() > quality.radius_ratio(raw).mean()
    assert "odt" not in raw.info["timings"] and "odt" not in raw.info


def test_four_d_shell_volume_error_not_worse_than_without_sliver_removal():
    # The ODT sweeps slide boundary vertices, which moves the volume error;
    # sliver removal is told the volume from before them and wins it back.
    shell = ndmesh.Ball([0, 0, 0, 0], 1.0) - ndmesh.Ball([0, 0, 0, 0], 0.5)
    exact = np.pi**2 / 2 * (1 - 0.5**4)
    mesh = ndmesh.generate(shell, 0.3, seed=0)
    raw = ndmesh.generate(shell, 0.3, seed=0, slivers=False)
    assert mesh.info["odt"]["rounds"] >= 1
    assert abs(mesh.volumes().sum() - exact) <= abs(raw.volumes().sum() - exact)
    assert (shell(mesh.points[mesh.cells].mean(axis=1)) < 0).all()


def test_without_inversions_reverts_only_the_vertices_of_inverted_cells():
    # A square fan around a centre vertex: moving the centre past an edge
    # inverts a triangle, so the centre goes back; a harmless move elsewhere stays.
    p = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [2, 0.5]], dtype=float)
    t = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [1, 5, 2]])
    assert (signed_volumes(p, t) > 0).all()
    new = p.copy()
    new[4] = [0.5, -0.2]  # below the edge 0-1: triangle (0, 1, 4) inverts
    new[5] = [2.1, 0.5]  # keeps (1, 5, 2) positive
    kept = odt.without_inversions(p, new, t)
    assert (signed_volumes(kept, t) > 0).all()
    assert np.array_equal(kept[4], p[4]) and np.array_equal(kept[5], new[5])
    assert np.array_equal(new[4], [0.5, -0.2])  # the input is not changed


def test_three_d_pipeline_runs_fixed_triangulation_odt():
    ball = ndmesh.Ball([0, 0, 0], 1.0)
    mesh = ndmesh.generate(ball, 0.3, seed=0)
    assert mesh.info["odt"]["sweeps"] >= 1 and not mesh.info["odt"]["retriangulated"]
    assert (mesh.volumes() > 0).all()


def _faces_through(p, lo, hi):
    """``(n,) int``: how many of the box's faces each point lies on."""
    return ((np.abs(p - lo) < 1e-9) | (np.abs(p - hi) < 1e-9)).sum(axis=1)


def test_four_d_box_vertices_move_within_their_2_face_and_edge_samples_along_the_edge():
    # At a 2-face the box's gradient picks one of its two faces, so the tangent
    # probes alone called such a vertex smooth (SLIDE); the inward probe finds
    # the other face. Edge samples given as ``along`` move along their edge.
    box = ndmesh.Box([0, 0, 0, 0], [1, 1, 1, 1])
    mesh = ndmesh.generate(box, 0.25, slivers=False)
    p, t = mesh.points, mesh.cells
    pinned = np.arange(len(p)) < mesh.info["n_fixed"]
    on = _faces_through(p, 0, 1)
    size = lambda x: np.full(len(x), 0.25)
    c = classified(p, t, box, pinned, size, along=pinned & (on == 3))
    assert (on == 2).any() and (c.kind[on == 2] == FRAME).all() and (c.dim[on == 2] == 2).all()
    edge = pinned & (on == 3)
    assert (c.kind[edge] == FRAME).mean() > 0.9 and (c.dim[edge & (c.kind == FRAME)] == 1).all()
    assert (c.kind[on == 4] == FIXED).all()
    fixed = classified(p, t, box, pinned, size)  # without ``along`` the samples stay
    assert (fixed.kind[edge] == FIXED).all()
    step = np.random.default_rng(0).normal(size=(int(edge.sum()), 4)) * 0.01
    q = ndmesh.constraints.moved(p, np.flatnonzero(edge), step, c, box)
    assert (_faces_through(q[edge], 0, 1) == 3).all()  # still on their edges
    along_edge = np.abs(p[edge] - 0.5) < 0.5  # the one coordinate that varies on the edge
    assert np.abs(q[edge] - p[edge])[~along_edge].max() < 1e-12
    assert (np.abs(q[edge] - p[edge])[along_edge] > 0).mean() > 0.9


def test_four_d_box_edge_samples_sliding_lifts_the_mean_quality():
    # The space-time slab [0, 1]^4 (issue 24): with its edge samples sliding
    # along the edges (Settings.slide_edges, off by default) the mean radius
    # ratio goes up at the same 15° minimum dihedral angle.
    box = ndmesh.Box([0, 0, 0, 0], [1, 1, 1, 1])
    fixed = ndmesh.generate(box, 0.25, seed=0)
    mesh = ndmesh.generate(box, 0.25, seed=0, settings=ndmesh.Settings.for_dim(4).replace(slide_edges=True))
    q, q_fixed = quality.radius_ratio(mesh).mean(), quality.radius_ratio(fixed).mean()
    assert q > q_fixed >= 0.757  # issue 24 measured 0.757
    assert quality.min_max_dihedral(fixed)[0].min() >= 15.0
    assert quality.min_max_dihedral(mesh)[0].min() >= 15.0
    assert mesh.info["valid"] and mesh.info["features"]["lost"] == 0
    assert abs(mesh.volumes().sum() - 1.0) < 1e-9  # the samples stay on the edges
