"""Extrusion and Revolution: exact distances and gradients, features, and their meshes."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import ndmesh
from benchmarks.families_sweeps import feature_gaps
from ndmesh import quality
from ndmesh.simplices import signed_volumes

PENTAGON = ndmesh.Polygon([[0, 0], [1, 0], [1, 1], [0.5, 0.4], [0, 1]])
RECT = ndmesh.Polygon([[0, 0], [1, 0], [1, 2], [0, 2]])  # on the axis: a solid cylinder
HALF_DISK = ndmesh.Ball([0, 0], 1.0) & ndmesh.Box([0, -2], [2, 2])  # revolved: a ball


def box_points(g, n, seed, pad=0.3):
    lo, hi = g.bbox
    return lo - pad + np.random.default_rng(seed).random((n, g.dim)) * (hi - lo + 2 * pad)


@pytest.mark.parametrize("sweep, exact", [
    (ndmesh.Extrusion(ndmesh.Box([0, 0], [1, 2]), (-1, 0.5)), ndmesh.Box([0, 0, -1], [1, 2, 0.5])),
    (ndmesh.Extrusion(ndmesh.Ball([0, 0], 1.0), 2.0), ndmesh.Cylinder([0, 0, 1], [0, 0, 1], 1.0, 2.0)),
    (ndmesh.Extrusion(ndmesh.Ball([0, 0], 1.0), 2.0, axis=0), ndmesh.Cylinder([1, 0, 0], [1, 0, 0], 1.0, 2.0)),
    (ndmesh.Extrusion(ndmesh.Box([0, 0, 0], [1, 1, 2]), 1.0), ndmesh.Box([0] * 4, [1, 1, 2, 1])),
    (ndmesh.Revolution(RECT), ndmesh.Cylinder([0, 0, 1], [0, 0, 1], 1.0, 2.0)),
    (ndmesh.Revolution(ndmesh.Ball([2, 0], 0.5)), ndmesh.Torus([0, 0, 0], 2.0, 0.5)),
    (ndmesh.Revolution(ndmesh.Ball([2, 0], 0.5), axis=0), ndmesh.Torus([0, 0, 0], 2.0, 0.5).rotated(
        [[0, 0, 1], [0, 1, 0], [-1, 0, 0]])),
])
def test_distance_and_gradient_match_the_analytic_shape(sweep, exact):
    p = box_points(exact, 4000, 0)
    assert sweep.dim == exact.dim
    np.testing.assert_allclose(sweep(p), exact(p), atol=1e-12)
    np.testing.assert_allclose(sweep.bbox, exact.bbox, atol=1e-12)
    off = np.abs(exact(p)) > 1e-6  # off the surface, where the normal may jump
    np.testing.assert_allclose(sweep.gradient(p)[off], exact.gradient(p)[off], atol=1e-9)


def test_a_traced_profile_on_the_axis_gives_the_ball():
    ball, p = ndmesh.Ball([0, 0, 0], 1.0), box_points(ndmesh.Ball([0, 0, 0], 1.0), 4000, 1)
    p[:200, :2] = 0.0  # on the axis, where the profile's edge lies inside the solid
    err = ndmesh.Revolution(HALF_DISK)(p) - ball(p)
    assert np.abs(err).max() < 1e-4  # the traced contour's chords, inside only
    assert np.abs(err[ball(p) > 0]).max() < 1e-12


def brute_force(sweep, p, step=0.004):
    """Unsigned distance of ``p`` to a dense sampling of an extruded polygon's boundary."""
    v, (z0, z1) = sweep.profile.vertices, (sweep.z0, sweep.z1)
    lo, hi = sweep.profile.bbox
    u, w = np.meshgrid(*(np.arange(a, b + step, step) for a, b in zip(lo, hi)), indexing="ij")
    q = np.column_stack([u.ravel(), w.ravel()])
    q = q[sweep.profile(q) <= 0]
    walls = [a + t[:, None] * (b - a) for a, b in zip(v, np.roll(v, -1, axis=0))
             for t in [np.linspace(0, 1, int(np.linalg.norm(b - a) / step) + 2)]]
    walls = np.vstack(walls)
    zs = np.arange(z0, z1 + step, step)
    surf = np.vstack([np.c_[q, np.full(len(q), z0)], np.c_[q, np.full(len(q), z1)],
                      np.c_[np.repeat(walls, len(zs), axis=0), np.tile(zs, len(walls))]])
    return cKDTree(surf).query(p)[0]


def test_an_extruded_polygon_is_exact_against_brute_force():
    prism = ndmesh.Extrusion(PENTAGON, (0.0, 0.7))
    p = box_points(prism, 300, 2)
    d = prism(p)
    assert np.abs(np.abs(d) - brute_force(prism, p)).max() < 0.004
    inside = np.array([PENTAGON(x[None, :2])[0] < 0 and 0 < x[2] < 0.7 for x in p])
    assert ((d < 0) == inside).all()


@pytest.mark.parametrize("g", [
    ndmesh.Extrusion(PENTAGON, 0.7), ndmesh.Extrusion(HALF_DISK, (-1, 1), axis=1),
    ndmesh.Revolution(PENTAGON.translated([0.2, 0])), ndmesh.Revolution(RECT), ndmesh.Revolution(HALF_DISK),
], ids=["prism", "traced-prism", "ring", "cylinder", "ball"])
def test_gradients_match_finite_differences(g):
    p = box_points(g, 500, 3)
    fd = []
    for step in (1e-6, 1e-5):
        e = step * np.eye(3)
        fd.append(np.column_stack([(g(p + e[k]) - g(p - e[k])) / (2 * step) for k in range(3)]))
    smooth = np.abs(fd[0] - fd[1]).max(axis=1) < 1e-6  # no kink within the steps
    assert smooth.mean() > 0.9
    np.testing.assert_allclose(g.gradient(p)[smooth], fd[0][smooth], atol=1e-5)


def test_features_of_an_extruded_polygon():
    prism = ndmesh.Extrusion(PENTAGON, (0.0, 0.7))
    corners = np.vstack([np.c_[PENTAGON.vertices, np.full(5, z)] for z in (0.0, 0.7)])
    np.testing.assert_array_equal(np.unique(prism.point_features(0.2), axis=0), np.unique(corners, axis=0))
    curves = prism.sharp_curves(0.2)
    assert len(curves) == 5 + 2 * 5  # the vertical edges and the rims' edges
    assert np.abs(prism(prism.feature_points(0.2))).max() < 1e-12
    ends = np.vstack([c.at(np.array([0.0, 1.0])) for c in curves])
    assert np.abs(ends[:, None] - corners[None]).sum(axis=2).min(axis=1).max() < 1e-12


def test_a_traced_rim_is_cut_at_the_profile_corners():
    notch = ndmesh.Box([0, 0], [1, 1]) - ndmesh.Ball([1, 1], 0.5)
    g = ndmesh.Extrusion(notch, 0.5)
    corners = g.point_features(0.1)
    assert len(corners) == 2 * 5  # 3 box corners and 2 crossings, at both caps
    rims = g.sharp_curves(0.1)[5:]
    assert len(rims) == 2 * 5
    t = np.linspace(0, 1, 50)
    assert max(np.abs(g(c.at(t))).max() for c in rims) < 1e-9
    ends = np.vstack([c.at(np.array([0.0, 1.0])) for c in rims])
    assert np.linalg.norm(ends[:, None] - corners[None], axis=2).min(axis=1).max() < 1e-9
    closed = ndmesh.Extrusion(ndmesh.Ball([0, 0], 1.0), 1.0).sharp_curves(0.1)
    assert len(closed) == 2 and all(c.closed for c in closed)


def test_features_of_a_revolution():
    cone = ndmesh.Revolution(ndmesh.Polygon([[0, 0], [1, 0], [0, 1.5]]))
    np.testing.assert_allclose(np.unique(cone.point_features(0.2), axis=0), [[0, 0, 0], [0, 0, 1.5]])
    (rim,) = cone.sharp_curves(0.2)
    assert rim.closed and rim.length == pytest.approx(2 * np.pi)
    x = rim.at(np.linspace(0, 1, 30))
    np.testing.assert_allclose(np.linalg.norm(x[:, :2], axis=1), 1.0)
    ring = ndmesh.Revolution(PENTAGON.translated([0.5, 0]))
    assert len(ring.sharp_curves(0.2)) == 5 and len(ring.point_features(0.2)) == 0


@pytest.mark.parametrize("make, message", [
    (lambda: ndmesh.Revolution(ndmesh.Ball([0, 0], 1.0)), "r >= 0"),
    (lambda: ndmesh.Revolution(ndmesh.Ball([2, 0, 0], 1.0)), "2-D profile"),
    (lambda: ndmesh.Revolution(PENTAGON, axis=3), "axis"),
    (lambda: ndmesh.Extrusion(ndmesh.Box([0] * 4, [1] * 4), 1.0), "2-D or 3-D"),
    (lambda: ndmesh.Extrusion(PENTAGON, (1.0, 0.0)), "z0 < z1"),
    (lambda: ndmesh.Extrusion(PENTAGON, -1.0), "z0 < z1"),
    (lambda: ndmesh.Extrusion("square", 1.0), "Geometry"),
])
def test_bad_profiles_are_refused_with_what_to_fix(make, message):
    with pytest.raises(ndmesh.GeometryError, match=message):
        make()


def check_mesh(g, h, corners, edge_samples):
    """The mesh at ``h`` (seed 0): valid, corners kept, sharp edges within 0.05·h, ≥ 25°."""
    m = ndmesh.generate(g, h, seed=0)
    assert m.info["valid"] and m.info["features"]["lost"] == 0
    corner_gap, edge_gap = feature_gaps(m.points, m.cells, corners, edge_samples)
    assert corner_gap < 1e-9
    assert edge_gap <= 0.05 * h
    lo, _ = quality.min_max_dihedral(m.points, m.cells)
    assert lo.min() >= 25.0  # every input angle is 90° or more
    return m, float(signed_volumes(m.points, m.cells).sum())


def dense(a, b, n=60):
    return a + np.linspace(0, 1, n)[:, None] * (b - a)


def test_an_extruded_polygon_meshes_exactly():
    square_notch = ndmesh.Polygon([[0, 0], [1.2, 0], [1.2, 1], [0.6, 1], [0.6, 0.5], [0, 0.5]])
    v, z1, h = square_notch.vertices, 0.6, 0.2
    corners = np.vstack([np.c_[v, np.zeros(6)], np.c_[v, np.full(6, z1)]])
    edges = [dense(corners[i], corners[i + 6]) for i in range(6)]
    edges += [dense(corners[i + k], corners[(i + 1) % 6 + k]) for k in (0, 6) for i in range(6)]
    g = ndmesh.Extrusion(square_notch, z1)
    m, volume = check_mesh(g, h, corners, np.vstack(edges))
    assert volume == pytest.approx((1.2 * 0.5 + 0.6 * 0.5) * z1, abs=1e-3 * h)
    assert sorted(m.boundary_groups) == ["extrusion bottom", "extrusion side", "extrusion top"]
    top = ndmesh.generate(g.named({"extrusion top": "lid"}), h, seed=0).boundary_groups["lid"]
    np.testing.assert_array_equal(top, m.boundary_groups["extrusion top"])


@pytest.mark.parametrize("inner", [0.0, 0.6], ids=["cylinder", "tube"])
def test_a_revolved_rectangle_has_the_cylinder_volume(inner):
    g = ndmesh.Revolution(ndmesh.Polygon([[inner, 0], [1, 0], [1, 1], [inner, 1]]))
    exact = np.pi * (1 - inner**2)
    t = np.linspace(0, 2 * np.pi, 200)
    rims = [np.c_[r * np.cos(t), r * np.sin(t), np.full_like(t, z)] for r in {inner, 1.0} - {0.0} for z in (0, 1)]
    corners = np.array([[0, 0, 0], [0, 0, 1.0]]) if inner == 0 else np.zeros((0, 3))
    # h at most a third of the rims' radii: their chords sag by under h / 24 < 0.05·h
    errors = [abs(check_mesh(g, h, corners, np.vstack(rims))[1] / exact - 1) for h in (0.2, 0.14)]
    assert errors[1] < errors[0] and errors[1] < 0.5 * 0.14**2  # falls like h² (the rims' chords)
