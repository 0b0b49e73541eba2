"""Properties of the 2-D polish: flips restore Delaunay, the polish never hurts."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

import ndmesh
from ndmesh.improve import polish2d as triangles
from ndmesh.simplices import boundary_facets, signed_volumes


def square_points(seed, k=16):
    """The unit square's rim and a jittered interior grid, spacing 1/k."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, k + 1)
    rim = np.unique(np.vstack([np.c_[s, 0 * s], np.c_[s, 0 * s + 1], np.c_[0 * s, s], np.c_[0 * s + 1, s]]), axis=0)
    g = np.stack(np.meshgrid(s[1:-1], s[1:-1]), -1).reshape(-1, 2)
    return np.vstack([rim, g + 0.3 / k * (rng.random(g.shape) - 0.5)]), len(rim)


def as_set(cells):
    return set(map(tuple, np.sort(cells, axis=1)))


@pytest.mark.parametrize("seed", [0, 1])
def test_flips_restore_the_delaunay_triangulation(seed):
    p, nrim = square_points(seed)
    t = Delaunay(p).simplices
    t[signed_volumes(p, t) < 0, :2] = t[signed_volumes(p, t) < 0, 1::-1]
    q = p.copy()
    q[nrim:] += 0.01 * np.random.default_rng(seed + 10).standard_normal((len(p) - nrim, 2))
    assert (signed_volumes(q, t) > 0).all()  # still a valid mesh, no longer Delaunay
    f, nflips = triangles.flipped(q, t)
    assert nflips > 0
    assert (signed_volumes(q, f) > 0).all()
    assert as_set(f) == as_set(Delaunay(q).simplices)
    assert triangles.flipped(q, f)[1] == 0
    assert as_set(boundary_facets(f)) == as_set(boundary_facets(t))


def test_polish_raises_the_min_angle_and_keeps_the_boundary():
    p, nrim = square_points(3)
    t = Delaunay(p).simplices
    t[signed_volumes(p, t) < 0, :2] = t[signed_volumes(p, t) < 0, 1::-1]
    movable = ~triangles.boundary_vertices(len(p), t)
    before = triangles.min_angles(p, t)
    p0 = p.copy()
    q, c, info = triangles.angle_polish(p, t, movable)
    assert np.array_equal(p, p0)  # input unchanged
    after = triangles.min_angles(q, c)
    assert info["min_after"] == pytest.approx(after.min())
    assert after.min() > before.min() + 1
    assert (signed_volumes(q, c) > 0).all()
    assert np.array_equal(q[~movable], p[~movable])


def test_min_angles_of_known_triangles():
    p = np.array([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2], [0, 1.0]])
    assert triangles.min_angles(p, np.array([[0, 1, 2]]))[0] == pytest.approx(60)
    assert triangles.min_angles(p, np.array([[0, 1, 3]]))[0] == pytest.approx(45)
    assert triangles.min_angles(p, np.array([[0, 3, 1]]))[0] == 0  # inverted


SHAPES = {
    "disk": (ndmesh.Ball([0, 0], 1.0), 0.1),
    "square-hole": (ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.5), 0.1),
    "L": (ndmesh.Polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]), 0.1),
    "graded": (ndmesh.Ball([0, 0], 1.0), lambda x: 0.04 + 0.15 * np.sqrt((x**2).sum(axis=1))),
}


@pytest.fixture(scope="module", params=sorted(SHAPES))
def shape_mesh(request):
    domain, h = SHAPES[request.param]
    return domain, h, ndmesh.generate(domain, h)


def test_generated_2d_meshes_have_angles_above_40(shape_mesh):
    domain, h, m = shape_mesh
    a = triangles.min_angles(m.points, m.cells)
    assert a.min() >= 40
    info = m.info["angles"]
    assert info["min_after"] >= info["min_before"]
    assert "angles" in m.info["timings"]
    assert (m.volumes() > 0).all()
    assert (domain(m.points[m.cells].mean(axis=1)) < 0).all()  # no cell left in a hole


def test_generated_2d_boundary_on_the_boundary_and_corners_kept(shape_mesh):
    domain, h, m = shape_mesh
    h0 = h if np.isscalar(h) else 0.04
    bv = np.unique(m.boundary_facets())
    assert np.abs(domain(m.points[bv])).max() <= 1e-3 * h0
    for c in domain.corners():
        assert np.min(np.linalg.norm(m.points - c, axis=1)) < 1e-12


def test_polish_is_deterministic_and_switched_by_slivers():
    g = ndmesh.Ball([0, 0], 1.0)
    a, b = ndmesh.generate(g, 0.15, seed=2), ndmesh.generate(g, 0.15, seed=2)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)
    off = ndmesh.generate(g, 0.15, seed=2, slivers=False)
    assert "angles" not in off.info
    assert triangles.min_angles(a.points, a.cells).min() >= triangles.min_angles(off.points, off.cells).min()
