"""Properties of the geometry library: exact distances, gradients, CSG, features."""

import itertools

import numpy as np
import pytest
from scipy.spatial import cKDTree

import ndmesh
from ndmesh import (
    Ball,
    Box,
    Cylinder,
    Ellipsoid,
    GeometryError,
    Grid,
    HalfSpace,
    Implicit,
    Polygon,
    Torus,
)
from ndmesh.errors import SizeError
from ndmesh.geometry import Transformed
from ndmesh.geometry.probes import bent


def rng(seed=0):
    return np.random.default_rng(seed)


def uniform_in(bbox, n, seed=0, grow=0.3):
    lo, hi = np.asarray(bbox, dtype=float)
    pad = grow * (hi - lo)
    return rng(seed).uniform(lo - pad, hi + pad, (n, len(lo)))


def rotation_3d(angle, axis):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def central_difference(f, p, step=1e-6):
    g = np.empty_like(p)
    for k in range(p.shape[1]):
        e = np.zeros(p.shape[1])
        e[k] = step
        g[:, k] = (f(p + e) - f(p - e)) / (2 * step)
    return g


def segment_distance(p, a, b):
    """Brute-force distance from points (n, 2) to the segment a-b."""
    t = np.clip(((p - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    return np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1)


# -- truths built independently of the library --------------------------------


def box_truth(p, lo, hi):
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    outside = np.linalg.norm(p - np.clip(p, lo, hi), axis=1)
    depth = np.minimum(p - lo, hi - p).min(axis=1)
    return np.where(((p > lo) & (p < hi)).all(axis=1), -depth, outside)


def cylinder_truth(p, center, axis, radius, height):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    v = p - center
    z = v @ axis
    r = np.linalg.norm(v - np.outer(z, axis), axis=1)
    inside = (r < radius) & (np.abs(z) < height / 2)
    depth = np.minimum(radius - r, height / 2 - np.abs(z))
    dr, dz = np.maximum(r - radius, 0), np.maximum(np.abs(z) - height / 2, 0)
    return np.where(inside, -depth, np.hypot(dr, dz))


def curve_distance(p, curve):
    """Distance from ``p (n, k)`` to the closed curve ``curve(angles (n, m)) -> (n, m, k)``
    by a multi-level search over the angle (independent of the library)."""
    best = np.zeros((len(p), 1))
    for width, m in [(np.pi, 1441), (0.005, 201), (1e-4, 201), (2e-6, 201)]:
        ang = best + np.linspace(-width, width, m)
        dist = np.linalg.norm(p[:, None, :] - curve(ang), axis=-1)
        k = dist.argmin(axis=1)
        best = ang[np.arange(len(p)), k][:, None]
    return dist.min(axis=1)


def torus_truth(p, center, R, r):
    def circle(ang):
        return np.stack([R * np.cos(ang), R * np.sin(ang), 0 * ang], -1) + center

    return curve_distance(p, circle) - r


POLYGONS = {
    "square": [[0, 0], [1, 0], [1, 1], [0, 1]],
    "L": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]],
    "triangle": [[0, 0], [3, 0.5], [1, 2]],
}


def polygon_inside(name, p):
    x, y = p.T
    if name == "square":
        return (x > 0) & (x < 1) & (y > 0) & (y < 1)
    if name == "L":
        return ((x > 0) & (x < 2) & (y > 0) & (y < 1)) | ((x > 0) & (x < 1) & (y > 0) & (y < 2))
    v = np.array(POLYGONS["triangle"], float)
    e = [v[(i + 1) % 3] - v[i] for i in range(3)]
    signs = [e[i][0] * (y - v[i, 1]) - e[i][1] * (x - v[i, 0]) > 0 for i in range(3)]
    return signs[0] & signs[1] & signs[2]


# -- exact signed distances ------------------------------------------------------


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_ball_and_box_match_brute_force(dim):
    c = np.linspace(0.1, 0.4, dim)
    ball = Ball(c, 0.7)
    p = uniform_in(ball.bbox, 2000, seed=dim)
    np.testing.assert_allclose(ball(p), np.linalg.norm(p - c, axis=1) - 0.7, atol=1e-14)
    lo, hi = -np.arange(1, dim + 1) / 2, np.ones(dim)
    box = Box(lo, hi)
    p = uniform_in(box.bbox, 4000, seed=dim)
    truth = box_truth(p, lo, hi)
    assert (truth < 0).sum() > 500 and (truth > 0).sum() > 500
    np.testing.assert_allclose(box(p), truth, atol=1e-14)


def test_cylinder_torus_halfspace_match_brute_force():
    c, a = np.array([0.3, -0.2, 0.5]), np.array([1.0, 2.0, -0.5])
    cyl = Cylinder(c, a, 0.6, 2.0)
    p = uniform_in(cyl.bbox, 4000, seed=1)
    truth = cylinder_truth(p, c, a, 0.6, 2.0)
    assert (truth < 0).sum() > 200
    np.testing.assert_allclose(cyl(p), truth, atol=1e-13)

    tc = np.array([0.1, 0.2, -0.3])
    torus = Torus(tc, 1.0, 0.3)
    p = uniform_in(torus.bbox, 1000, seed=2)
    np.testing.assert_allclose(torus(p), torus_truth(p, tc, 1.0, 0.3), atol=1e-10)

    hs = HalfSpace([3.0, 4.0, 0.0], 10.0)  # 0.6 x + 0.8 y < 2
    p = uniform_in([[-5] * 3, [5] * 3], 500)
    np.testing.assert_allclose(hs(p), 0.6 * p[:, 0] + 0.8 * p[:, 1] - 2, atol=1e-13)


@pytest.mark.parametrize("name", sorted(POLYGONS))
@pytest.mark.parametrize("reverse", [False, True])
def test_polygon_matches_brute_force(name, reverse):
    v = np.array(POLYGONS[name], float)[:: -1 if reverse else 1]
    poly = Polygon(v)
    p = uniform_in(poly.bbox, 3000, seed=3)
    brute = np.min([segment_distance(p, v[i], v[(i + 1) % len(v)]) for i in range(len(v))], 0)
    truth = np.where(polygon_inside(name, p), -brute, brute)
    assert (truth < 0).sum() > 300
    np.testing.assert_allclose(poly(p), truth, atol=1e-13)
    np.testing.assert_array_equal(poly.corners(), v)
    fp = poly.feature_points(0.1)  # the corners, then the fans and strips of corners under 60 deg
    np.testing.assert_array_equal(fp[: len(v)], v)
    d = poly(fp)
    assert d.max() < 1e-12  # on the edges, or inside: a strip's points on the bisector
    assert np.abs(d[: len(v)]).max() < 1e-12


def test_polygon_drops_closing_vertex_and_works_in_blocks(monkeypatch):
    from ndmesh.geometry import polygon

    v = np.array(POLYGONS["L"], float)
    closed = Polygon(np.vstack([v, v[:1]]))
    assert len(closed.vertices) == len(v)
    p = uniform_in(closed.bbox, 500, seed=4)
    d = closed(p)
    monkeypatch.setattr(polygon, "_BLOCK", 7)  # force several blocks of points
    np.testing.assert_array_equal(Polygon(v)(p), d)


def exact_shapes():
    yield Ball([0.1, -0.2, 0.3], 0.8)
    yield Box([-1, -0.5, 0], [1, 0.5, 0.7])
    yield Box([-1, -0.5, 0, 0], [1, 0.5, 0.7, 2])
    yield Cylinder([0, 0.2, 0], [1, 1, 0], 0.5, 1.5)
    yield Torus([0, 0, 0.1], 1.0, 0.4)
    yield HalfSpace([1, -1, 2], 0.3)
    yield Polygon(POLYGONS["L"])
    yield Ellipsoid([0.1, 0, 0], [1.0, 0.6, 0.3])
    yield Ellipsoid([0, 0], [0.5, 1.5])
    yield Ellipsoid([0, 0, 0, 0], [1.0, 0.4, 0.7, 2.0])


@pytest.mark.parametrize("geom", list(exact_shapes()), ids=repr)
def test_exact_gradient_is_unit_and_matches_differences(geom):
    box = geom.bbox if np.ptp(geom.bbox) < 100 else [[-2] * geom.dim, [2] * geom.dim]
    p = uniform_in(box, 400, seed=5)
    g = geom.gradient(p)
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(g, central_difference(geom.distance, p), atol=1e-6)


@pytest.mark.parametrize("geom", list(exact_shapes()), ids=repr)
def test_one_projection_step_lands_on_exact_surface(geom):
    box = geom.bbox if np.ptp(geom.bbox) < 100 else [[-2] * geom.dim, [2] * geom.dim]
    p = uniform_in(box, 400, seed=6)
    d = geom.distance(p)
    q = p - d[:, None] * geom.gradient(p)
    assert np.abs(geom(q)).max() < 1e-10
    np.testing.assert_allclose(np.linalg.norm(q - p, axis=1), np.abs(d), atol=1e-12)


def test_ellipsoid_is_exact_against_a_search_over_the_boundary():
    a = np.array([1.0, 0.4])
    p = uniform_in([-a, a], 1000, seed=7)
    p[:20, 1] = 0  # the medial axis of an ellipse lies on its long axis
    inside = ((p / a) ** 2).sum(axis=1) < 1
    truth = curve_distance(p, lambda t: np.stack([a[0] * np.cos(t), a[1] * np.sin(t)], -1))
    np.testing.assert_allclose(Ellipsoid([0, 0], a)(p), np.where(inside, -truth, truth), atol=1e-10)


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_ellipsoid_zero_set_sign_and_projection(dim):
    a = np.linspace(0.5, 1.5, dim)
    c = np.full(dim, 0.2)
    e = Ellipsoid(c, a)
    u = rng(8).normal(size=(500, dim))
    surface = c + a * u / np.linalg.norm(u, axis=1)[:, None]
    assert np.abs(e(surface)).max() < 1e-12
    p = uniform_in(e.bbox, 2000, seed=9)
    k0 = np.linalg.norm((p - c) / a, axis=1)
    assert (np.sign(e(p)) == np.sign(k0 - 1)).all()
    q = e.project(p, steps=3)
    np.testing.assert_allclose(np.linalg.norm((q - c) / a, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_ellipsoid_gradient_on_its_surface_is_the_normal(dim):
    # Points projected onto the surface lie within rounding of it, where the offset
    # to the nearest point has no direction: the gradient must still be the normal.
    a = np.linspace(0.4, 0.9, dim)
    c = np.full(dim, 0.1)
    e = Ellipsoid(c, a)
    q = e.project(rng(10).normal(size=(1000, dim)), steps=4)
    normal = (q - c) / a**2
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    assert np.einsum("kd,kd->k", e.gradient(q), normal).min() > 1 - 1e-9


# -- implicit functions -----------------------------------------------------------


def ellipse_f(p):
    return p[:, 0] ** 2 + 4 * p[:, 1] ** 2 - 1


def ellipse_grad(p):
    return np.column_stack([2 * p[:, 0], 8 * p[:, 1]])


@pytest.mark.parametrize("gradient", [None, ellipse_grad])
def test_implicit_zero_set_sign_and_newton_projection(gradient):
    geom = Implicit(ellipse_f, [[-1, -0.5], [1, 0.5]], gradient=gradient)
    ang = rng(10).uniform(0, 2 * np.pi, 300)
    on = np.column_stack([np.cos(ang), 0.5 * np.sin(ang)])
    assert np.abs(geom(on)).max() < 1e-12
    p = uniform_in(geom.bbox, 2000, seed=11)
    assert (np.sign(geom(p)) == np.sign(ellipse_f(p))).all()
    g = geom.gradient(p)
    exact = ellipse_grad(p) / np.linalg.norm(ellipse_grad(p), axis=1)[:, None]
    np.testing.assert_allclose(g, exact, atol=1e-8)
    near = p[np.abs(ellipse_f(p)) < 0.5]
    assert np.abs(ellipse_f(geom.project(near, steps=6))).max() < 1e-10
    # first order: f/|∇f| agrees with the exact distance near the curve
    d_ellipse = Ellipsoid([0, 0], [1, 0.5])
    close = p[np.abs(d_ellipse(p)) < 0.02]
    assert np.abs(geom(close) - d_ellipse(close)).max() < 0.02**2 * 10


def test_implicit_of_a_signed_distance_is_that_distance_and_guards_critical_points():
    geom = Implicit(lambda p: np.linalg.norm(p, axis=1) - 1, [[-1] * 3, [1] * 3])
    p = uniform_in(geom.bbox, 500, seed=12)
    np.testing.assert_allclose(geom(p), np.linalg.norm(p, axis=1) - 1, atol=1e-8)
    flat = Implicit(lambda p: (p**2).sum(axis=1) - 1, [[-1, -1], [1, 1]])
    d = flat(np.zeros((1, 2)))  # ∇f = 0 at the centre: finite, negative, no warning
    assert np.isfinite(d).all() and d[0] < 0
    np.testing.assert_array_equal(flat.gradient(np.zeros((1, 2))), 0.0)
    np.testing.assert_array_equal(flat.project(np.zeros((1, 2))), 0.0)


def test_implicit_rejects_bad_functions():
    box = [[-1, -1], [1, 1]]
    p = np.zeros((3, 2))
    with pytest.raises(GeometryError, match="NaN"):
        Implicit(lambda p: np.full(len(p), np.nan), box)(p)
    with pytest.raises(GeometryError, match="shape"):
        Implicit(lambda p: p, box)(p)
    with pytest.raises(GeometryError, match="shape"):
        Implicit(lambda p: p[:, 0], box, gradient=lambda p: p[:, 0]).gradient(p)
    with pytest.raises(GeometryError, match="callable"):
        Implicit(3.0, box)
    with pytest.raises(GeometryError, match="bbox"):
        Implicit(lambda p: p[:, 0], [[1, 1], [0, 0]])


# -- gridded distances ---------------------------------------------------------------


def sampled_ball(spacing, dim=3, extent=1.5):
    n = round(2 * extent / spacing) + 1
    axes = [np.linspace(-extent, extent, n)] * dim
    values = np.sqrt(sum(x**2 for x in np.meshgrid(*axes, indexing="ij"))) - 1
    return Grid(values, [[-extent] * dim, [extent] * dim])


def shell_points(n, dim=3, width=0.05, seed=13):
    u = rng(seed).normal(size=(n, dim))
    r = 1 + rng(seed + 1).uniform(-width, width, (n, 1))
    return r * u / np.linalg.norm(u, axis=1)[:, None]


def test_grid_interpolates_samples_and_converges_at_fourth_order():
    spacings = np.array([0.15, 0.1, 0.075, 0.05])
    p = shell_points(4000)
    exact = np.linalg.norm(p, axis=1) - 1
    errors = [np.abs(sampled_ball(s)(p) - exact).max() for s in spacings]
    slope = np.polyfit(np.log(spacings), np.log(errors), 1)[0]
    assert 3.3 < slope < 5.0, (errors, slope)
    assert errors[-1] < 1e-6
    g = sampled_ball(0.15)
    idx = np.column_stack([rng(14).integers(0, n, 300) for n in g.values.shape])
    nodes = g.grid_bbox[0] + idx * g.spacing
    np.testing.assert_allclose(g(nodes), g.values[tuple(idx.T)], atol=1e-12)


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_grid_gradient_matches_differences_of_interpolant(dim):
    g = sampled_ball(0.25, dim=dim)
    p = uniform_in([[-1.4] * dim, [1.4] * dim], 300, seed=15, grow=0)
    np.testing.assert_allclose(g.gradient(p), central_difference(g.distance, p), atol=1e-7)
    shell = shell_points(300, dim=dim)
    unit = shell / np.linalg.norm(shell, axis=1)[:, None]
    assert np.abs(g.gradient(shell) - unit).max() < 0.05
    assert np.abs(g(g.project(shell, steps=4))).max() < 1e-10


def test_grid_outside_points_are_outside_and_bbox_hugs_domain():
    g = sampled_ball(0.1, dim=2)
    far = uniform_in([[-4, -4], [4, 4]], 3000, seed=16, grow=0)
    far = far[np.abs(far).max(axis=1) > 1.5]
    d = g(far)
    assert (d > 0).all()
    assert (d >= np.linalg.norm(far - np.clip(far, -1.5, 1.5), axis=1)).all()
    np.testing.assert_allclose(g.gradient(far), central_difference(g.distance, far), atol=1e-6)
    assert (g.bbox[0] <= -1).all() and (g.bbox[1] >= 1).all()
    assert (g.bbox[0] > -1.5).all() and (g.bbox[1] < 1.5).all()


def test_grid_from_geometry_spacing_and_shape():
    box = Box([-1, -0.5, 0], [1, 0.5, 0.5])
    g = Grid.from_geometry(box, 0.1)
    np.testing.assert_allclose(g.spacing, 0.1)
    assert (g.grid_bbox[0] < box.bbox[0]).all() and (g.grid_bbox[1] > box.bbox[1]).all()
    inner = uniform_in(box.bbox, 500, seed=17, grow=-0.1)
    assert (g(inner) < 0).all()
    g2 = Grid.from_geometry(Ball([0, 0], 1.0), (20, 30))
    assert g2.values.shape == (20, 30)
    assert (g2.grid_bbox[0] < -1).all() and (g2.grid_bbox[1] > 1).all()


# -- CSG and transforms ----------------------------------------------------------------


def test_csg_signs_and_bboxes():
    A, B = Box([0, 0], [2, 1]), Ball([2, 1], 0.8)
    p = uniform_in([[-1, -1], [3, 3]], 3000, seed=18, grow=0)
    ina, inb = A(p) < 0, B(p) < 0
    assert ((A | B)(p) < 0).tolist() == (ina | inb).tolist()
    assert ((A & B)(p) < 0).tolist() == (ina & inb).tolist()
    assert ((A - B)(p) < 0).tolist() == (ina & ~inb).tolist()
    np.testing.assert_allclose((A | B).bbox, [[0, 0], [2.8, 1.8]])
    np.testing.assert_allclose((A & B).bbox, [[1.2, 0.2], [2, 1]])
    np.testing.assert_allclose((A - B).bbox, A.bbox)
    with pytest.raises(GeometryError, match="empty"):
        A & Ball([10, 10], 1.0)


def test_csg_corners_propagate():
    box = Box([0, 0, 0], [1, 1, 1])
    np.testing.assert_array_equal((box - Ball([0.5] * 3, 0.3)).corners(), box.corners())
    cut = box & HalfSpace([1, 1, 1], 2.5)
    kept = cut.corners()
    assert len(kept) == 7 and not (kept == 1).all(axis=1).any()
    assert len((box - Ball([1, 1, 1], 0.3)).corners()) == 7
    feats = cut.feature_points(0.1)
    assert (feats.sum(axis=1) <= 2.5 + 1e-12).all()
    assert len(feats) < len(box.feature_points(0.1))


def test_smooth_csg_agrees_far_from_the_blend_and_is_smooth_inside_it():
    A, B, r = Box([-1, -1], [0.2, 1]), Ball([0.5, 0], 0.7), 0.2
    p = uniform_in([[-1.5, -1.5], [1.5, 1.5]], 4000, seed=19, grow=0)
    da, db = A.distance(p), B.distance(p)
    for hard, soft, gap in [
        (A | B, A.smooth_union(B, r), da - db),
        (A & B, A.smooth_intersection(B, r), da - db),
        (A - B, A.smooth_difference(B, r), da + db),
    ]:
        far = np.abs(gap) > r
        near = (np.abs(gap) < r / 2) & (np.abs(da) < r)
        np.testing.assert_allclose(soft(p[far]), hard(p[far]), atol=1e-14)
        assert np.abs(soft(p[near]) - hard(p[near])).max() > 1e-3  # it does blend
        assert np.abs(soft(p) - hard(p)).max() <= r / 4 + 1e-12
        q = p[near]
        np.testing.assert_allclose(soft.gradient(q), central_difference(soft.distance, q), atol=1e-6)
    # Along a line across the seam the hard union's gradient jumps, the blend's does not.
    t = np.linspace(-0.2, 0.2, 601)  # crosses the seam at (0.2, ±0.632)
    line = np.column_stack([0.2 + t, np.sqrt(0.4) + 0 * t])

    def jump(g):
        return np.abs(np.diff(g.gradient(line), axis=0)).max()

    assert jump(A | B) > 0.1 and jump(A.smooth_union(B, r)) < 0.05
    assert (A.smooth_union(B, r).bbox[0] <= (A | B).bbox[0] - r / 4).all()


def test_smooth_csg_keeps_corners_away_from_the_blend():
    A, B = Box([0, 0], [2, 1]), Ball([2.15, 0], 0.1)  # B nearly touches A's corner (2, 0)
    hard = (A | B).corners()
    soft = A.smooth_union(B, 0.2).corners()
    assert len(hard) == 4
    assert len(soft) == 3 and not (soft == [2, 0]).all(axis=1).any()
    assert len(A.smooth_union(B, 0.01).corners()) == 4  # a thin blend leaves it alone


def test_transforms_equal_transformed_analytic_distances():
    angle = 0.4
    Q = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    box = Box([0, 0], [2, 1])
    moved = box.rotated(Q).translated([0.5, -1]).scaled(1.5)
    verts = 1.5 * ((box.corners()[[0, 2, 3, 1]] @ Q.T) + [0.5, -1])
    poly = Polygon(verts)
    p = uniform_in(moved.bbox, 2000, seed=20)
    np.testing.assert_allclose(moved(p), poly(p), atol=1e-12)
    np.testing.assert_allclose(moved.gradient(p), poly.gradient(p), atol=1e-12)
    assert isinstance(moved, Transformed) and isinstance(moved.base, Box)  # folded
    np.testing.assert_allclose(np.sort(moved.corners(), 0), np.sort(verts, 0), atol=1e-12)
    ball = Ball([0.2, 0.1, 0], 0.5).scaled(2.0).translated([1, 0, 0])
    q = uniform_in(ball.bbox, 500, seed=21)
    np.testing.assert_allclose(ball(q), Ball([1.4, 0.2, 0], 1.0)(q), atol=1e-13)
    R = rotation_3d(0.7, [1, 2, 3])
    cyl = Cylinder([0, 0, 0], [0, 0, 1], 0.5, 2.0).rotated(R)
    same = Cylinder([0, 0, 0], R[:, 2], 0.5, 2.0)
    q = uniform_in(same.bbox, 1000, seed=22)
    np.testing.assert_allclose(cyl(q), same(q), atol=1e-13)


def test_transformed_feature_points_scale_h():
    box = Box([0, 0, 0], [1, 1, 1])
    big = box.scaled(2.0)
    assert len(big.feature_points(0.2)) == len(box.feature_points(0.1))
    graded = big.feature_points(lambda x: 0.2 + 0 * x[:, 0])
    assert len(graded) == len(box.feature_points(0.1))


# -- sharp features ------------------------------------------------------------------------


def nearest_spacing(pts):
    from scipy.spatial import cKDTree

    return cKDTree(pts).query(pts, k=2)[0][:, 1]


def test_box_feature_points_lie_on_edges_with_spacing_h():
    lo, hi = np.array([0, 0, 0]), np.array([1.0, 2.0, 0.5])
    box = Box(lo, hi)
    h = 0.1
    pts = box.feature_points(h)
    at_bound = np.isclose(pts, lo) | np.isclose(pts, hi)
    assert (at_bound.sum(axis=1) >= 2).all()
    assert {tuple(c) for c in box.corners()} <= {tuple(q) for q in pts}
    assert len(np.unique(pts, axis=0)) == len(pts)
    s = nearest_spacing(pts)
    assert s.min() > 0.7 * h and s.max() < 1.3 * h
    assert len(pts) == 8 + 4 * (10 - 1) + 4 * (20 - 1) + 4 * (5 - 1)


def test_feature_point_counts_scale_like_one_over_h():
    box = Box([0, 0, 0], [1, 1, 1])
    hs = np.array([0.2, 0.1, 0.05, 0.025])
    counts = [len(box.feature_points(h)) for h in hs]
    slope = np.polyfit(np.log(hs), np.log(counts), 1)[0]
    assert -1.1 < slope < -0.85


def test_box_features_in_2d_and_4d():
    assert len(Box([0, 0], [1, 1]).feature_points(0.1)) == 4
    box4 = Box([0] * 4, [1] * 4)
    assert len(box4.edges()) == 32
    pts = box4.feature_points(0.25)
    assert len(pts) == 16 + 32 * 3
    assert ((np.isclose(pts, 0) | np.isclose(pts, 1)).sum(axis=1) >= 3).all()


def test_graded_feature_spacing_follows_h():
    box = Box([0, 0, 0], [1, 1, 1])

    def size(x):
        return 0.02 + 0.2 * x[:, 0]

    pts = box.feature_points(size)
    edge = pts[(pts[:, 1] == 0) & (pts[:, 2] == 0)]
    edge = edge[np.argsort(edge[:, 0])]
    gaps = np.diff(edge[:, 0])
    mid = 0.5 * (edge[1:, 0] + edge[:-1, 0])
    ratio = gaps / size(np.column_stack([mid, 0 * mid, 0 * mid]))
    assert 0.8 < ratio.min() and ratio.max() < 1.25
    with pytest.raises(SizeError):
        box.feature_points(lambda x: -np.ones(len(x)))
    with pytest.raises(SizeError):
        box.feature_points(0.0)


def test_cylinder_feature_points_sample_the_rims():
    c, a = np.array([0.1, 0.2, 0.3]), np.array([0, 1.0, 1.0])
    cyl = Cylinder(c, a, 0.5, 1.2)
    h = 0.1
    pts = cyl.feature_points(h)
    axis = a / np.linalg.norm(a)
    z = (pts - c) @ axis
    r = np.linalg.norm(pts - c - np.outer(z, axis), axis=1)
    np.testing.assert_allclose(np.abs(z), 0.6, atol=1e-12)
    np.testing.assert_allclose(r, 0.5, atol=1e-12)
    assert np.abs(cyl(pts)).max() < 1e-12
    assert np.abs(z > 0).sum() == len(pts) // 2
    s = nearest_spacing(pts)
    assert s.min() > 0.8 * h and s.max() < 1.2 * h
    assert len(Torus([0, 0, 0], 1, 0.2).feature_points(h)) == 0


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda: Ball([0, np.nan], 1.0),
        lambda: Ball([0, 0], -1.0),
        lambda: Box([0, 0], [1, -1]),
        lambda: Box([0, 0], [1, 1, 1]),
        lambda: HalfSpace([0, 0], 1.0),
        lambda: HalfSpace([1, 0], np.inf),
        lambda: Polygon([[0, 0], [1, 0]]),
        lambda: Polygon([[0, 0], [1, 0], [2, 0]]),
        lambda: Polygon([[0, 0], [1, 1], [1, 0], [0, 1]]),  # a bow tie
        lambda: Polygon([[0, 0, 0], [1, 0, 0], [0, 1, 0]]),
        lambda: Cylinder([0, 0, 0], [0, 0, 0], 1.0, 1.0),
        lambda: Cylinder([0, 0], [0, 1], 1.0, 1.0),
        lambda: Cylinder([0, 0, 0], [0, 0, 1], 1.0, 0.0),
        lambda: Torus([0, 0, 0], 1.0, 1.5),
        lambda: Torus([0, 0, 0], -1.0, 0.5),
        lambda: Ellipsoid([0, 0, 0], [1, 0, 1]),
        lambda: Ellipsoid([0, 0, 0], [1, 1]),
        lambda: Grid(np.ones((5, 5)), [[0, 0], [1, 1]]),
        lambda: Grid(-np.ones((5, 5)), [[0, 0, 0], [1, 1, 1]]),
        lambda: Grid(-np.ones((3, 5)), [[0, 0], [1, 1]]),
        lambda: Grid(np.full((5, 5), np.nan), [[0, 0], [1, 1]]),
        lambda: Ball([0, 0], 1.0) | Ball([0, 0, 0], 1.0),
        lambda: Ball([0, 0], 1.0).smooth_union(Ball([1, 0], 1.0), 0.0),
        lambda: Ball([0, 0], 1.0).rotated(np.ones((2, 2))),
    ],
)
def test_bad_geometry_raises(make):
    with pytest.raises(GeometryError) as info:
        make()
    assert isinstance(info.value, ValueError) and str(info.value)


def test_bad_points_raise_and_inputs_are_not_mutated():
    ball = Ball([0, 0, 0], 1.0)
    with pytest.raises(GeometryError, match="shape"):
        ball(np.zeros((4, 2)))
    with pytest.raises(GeometryError, match="NaN"):
        ball(np.array([[0, np.nan, 0]]))
    for geom in exact_shapes():
        p = uniform_in([[-1] * geom.dim, [1] * geom.dim], 50, seed=23)
        before = p.copy()
        geom(p), geom.gradient(p), geom.project(p), geom.feature_points(0.3)
        np.testing.assert_array_equal(p, before)


def test_everything_is_exported():
    names = ["HalfSpace", "Polygon", "Cylinder", "Torus", "Ellipsoid", "Implicit", "Grid"]
    for name in names:
        assert name in ndmesh.__all__ and getattr(ndmesh, name) is getattr(ndmesh.geometry, name)


def test_corner_sets_are_the_box_vertices_in_every_dimension():
    for dim in (2, 3, 4):
        box = Box(np.zeros(dim), np.arange(1, dim + 1))
        expect = np.array(list(itertools.product(*box.bbox.T)))
        np.testing.assert_array_equal(box.corners(), expect)
        assert np.abs(box(box.corners())).max() == 0


def _slab_cylinder(d):
    """A (d-1)-ball of radius 1/2 times [0, 1], made by CSG: its rims are creases."""
    lower, upper = [-0.5] * (d - 1) + [-0.1], [0.5] * (d - 1) + [1.1]
    round_ = Implicit(lambda p: np.sqrt((p[:, :-1] ** 2).sum(axis=1)) - 0.5, [lower, upper])
    return round_ & Box([-2] * (d - 1) + [0], [2] * (d - 1) + [1])


@pytest.mark.parametrize("d, h", [(3, 0.1), (4, 0.2)])
def test_csg_crease_sampled_evenly_where_surfaces_cross(d, h):
    from scipy.spatial import cKDTree

    f = _slab_cylinder(d).feature_points(h)
    r = np.sqrt((f[:, :-1] ** 2).sum(axis=1))
    np.testing.assert_allclose(r, 0.5, atol=1e-9)  # on both surfaces: the two rims
    for z in (0.0, 1.0):
        rim = f[np.abs(f[:, -1] - z) < 1e-9]
        nn = cKDTree(rim).query(rim, k=2)[0][:, 1]
        assert 0.7 * h < nn.mean() < 1.3 * h  # spacing about h ...
        assert nn.min() > 0.6 * nn.mean()  # ... and even (no near-duplicates)
        if d == 3:  # a circle of circumference π
            assert abs(len(rim) - np.pi / h) <= 0.15 * np.pi / h
    assert np.isin(np.round(f[:, -1], 9), [0.0, 1.0]).all()


def test_no_crease_where_surfaces_do_not_cross():
    box, h = Box([0, 0, 0], [1, 1, 1]), 0.1
    inner = box - Ball([0.5] * 3, 0.3)  # the ball is inside: its sphere never meets a face
    np.testing.assert_array_equal(inner.feature_points(h), np.unique(box.feature_points(h), axis=0))
    blend = _slab_cylinder(3).a.smooth_intersection(_slab_cylinder(3).b, 0.1)
    assert len(blend.feature_points(h)) == 0  # blended: no crease
    touch = Ball([0, 0], 1.0) & HalfSpace([0, 1], 1.0)  # tangent: no crossing
    assert len(touch.feature_points(h)) == 0


def test_crease_points_of_a_2d_cut_are_its_corners():
    cut = Ball([0, 0], 1.0) & HalfSpace([0, 1], 0.5)
    f = cut.feature_points(0.1)
    np.testing.assert_allclose(f[np.argsort(f[:, 0])], [[-np.sqrt(0.75), 0.5], [np.sqrt(0.75), 0.5]], atol=1e-9)


def _near(points, x, tol=1e-12):
    return int((np.abs(points - x).max(axis=1) <= tol).sum())


@pytest.mark.parametrize("kind", ["box", "surface"])
def test_csg_cuts_sharp_edges_where_they_cross_the_other_surface(kind):
    # Six edges of the unit cube leave the ball of radius 1.2 at the height
    # sqrt(1.44 - 1): there the shape has corners, which become feature points.
    from surface_shapes import cube

    box = Box([0, 0, 0], [1, 1, 1]) if kind == "box" else ndmesh.Surface(*cube())
    ball, h = Ball([0, 0, 0], 1.2), 0.1
    cap = box & ball
    f = cap.feature_points(h)
    s = np.sqrt(0.44)
    cuts = [np.roll([1.0, 0.0, s], k) for k in range(3)] + [np.roll([0.0, 1.0, s], k) for k in range(3)]
    for x in cuts:
        assert _near(f, x) == 1
    np.testing.assert_allclose(np.abs(ball.distance(np.array(cuts))), 0, atol=1e-12)
    assert (ball.distance(f) <= 1e-9).all() and (np.abs(cap.distance(f)) <= 1e-9).all()
    nn = cKDTree(f).query(f, k=2)[0][:, 1]
    assert nn.min() >= 0.5 * h  # the cut edges are sampled again from the corner


def test_csg_cuts_in_a_union_and_on_a_closed_rim():
    union = Box([0, 0, 0], [1, 1, 1]) | Ball([1, 1, 1], 0.5)  # the corner (1, 1, 1) is swallowed
    f = union.feature_points(0.1)
    assert _near(f, [1.0, 1.0, 1.0]) == 0
    for x in ([0.5, 1, 1], [1, 0.5, 1], [1, 1, 0.5]):
        assert _near(f, np.array(x, dtype=float)) == 1
    cyl = Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0)  # rims at z = +-0.5
    bite = cyl - Ball([0.5, 0, 0.5], 0.2)  # centred on the top rim: it cuts the circle twice
    f = bite.feature_points(0.05)
    top = f[np.abs(f[:, 2] - 0.5) < 1e-12]
    r = np.sqrt((top[:, :2] ** 2).sum(axis=1))
    on_rim = top[np.abs(r - 0.5) < 1e-12]
    d = np.sqrt(((on_rim - [0.5, 0, 0.5]) ** 2).sum(axis=1))
    assert (d >= 0.2 - 1e-12).all() and np.isclose(d, 0.2, atol=1e-12).sum() == 2


@pytest.mark.parametrize(
    "name", ["box", "cylinder", "rotated box", "cut box", "nested", "blend", "surface", "surface cut"]
)
def test_feature_points_are_point_features_and_curve_samples(name):
    from surface_shapes import cube

    from ndmesh.geometry.features import samples

    box, ball = Box([0, 0, 0], [1, 1, 1]), Ball([0, 0, 0], 1.2)
    surf = ndmesh.Surface(*cube())
    geom = {
        "surface": surf,
        "surface cut": surf & ball,
        "box": box,
        "cylinder": Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0),
        "rotated box": box.rotated(np.linalg.qr(np.arange(9.0).reshape(3, 3) ** 2 + np.eye(3))[0]),
        "cut box": box & ball,
        "nested": (box & ball) - Ball([1, 0, 0], 0.3),
        "blend": box.smooth_union(ball, 0.1),
    }[name]
    h = 0.15
    parts = np.vstack([geom.point_features(h), samples(geom.sharp_curves(h), h, 3)])
    whole = geom.feature_points(h)
    np.testing.assert_allclose(np.unique(parts.round(12), axis=0), np.unique(whole.round(12), axis=0))


def test_4d_csg_samples_the_curves_where_box_2_faces_cross_a_sphere():
    from ndmesh.geometry.features import face_curves, samples

    box, ball, h = Box([0, 0, 0, 0], [1, 1, 1, 1]), Ball([0, 0, 0, 0], 1.2), 0.1
    faces = box.sharp_faces()
    assert len(faces) == 24 and Box([0, 0, 0], [1, 1, 1]).sharp_faces() == []
    # The 2-face x3 = 1, x4 = 0 meets the sphere in a quarter circle of radius sqrt(0.44).
    origin, span = np.array([0, 0, 1.0, 0]), np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    (arc,) = face_curves(origin, span, ball.distance, ball.gradient, h)
    assert not arc.closed and arc.length == pytest.approx(np.sqrt(0.44) * np.pi / 2, rel=1e-3)
    x = arc.at(np.linspace(0, 1, 50))
    np.testing.assert_allclose(ball.distance(x), 0, atol=1e-12)
    np.testing.assert_allclose(x[:, 2:], [[1.0, 0.0]] * 50)  # in the face
    # A sphere inside a face's plane region gives one closed curve.
    (ring,) = face_curves(np.array([-1.0, -1, 0, 0]), 2 * span, Ball([0, 0, 0, 0], 0.5).distance,
                          Ball([0, 0, 0, 0], 0.5).gradient, h)
    assert ring.closed and ring.length == pytest.approx(np.pi, rel=1e-3)
    # The intersection fixes points along every such arc: which faces at
    # (x_k, x_l) = (1, 0) cross the sphere (u² + v² = 0.44), at spacing about h.
    cap = box & ball
    f = cap.feature_points(h)
    assert (np.abs(cap.distance(f)) <= 1e-9).all()
    on_arcs = f[(np.sum(f == 1.0, axis=1) == 1) & (np.sum(f == 0.0, axis=1) == 1)]
    assert len(on_arcs) == 12 * (round(np.sqrt(0.44) * np.pi / 2 / h) - 1)  # ends are corners
    parts = np.vstack([cap.point_features(h), samples(cap.sharp_curves(h), h, 4)])
    np.testing.assert_allclose(np.unique(parts.round(12), axis=0), np.unique(f.round(12), axis=0))


def test_csg_features_are_kept_per_constant_size():
    # The engine asks with its uniform size function, sliver removal with the
    # float h: the same features, computed once; another h gets its own.
    from ndmesh.sizing import Uniform

    slab_ball = ndmesh.Ball([0, 0, 0], 1.0) & ndmesh.Box([-2, -2, -0.5], [2, 2, 0.5])
    first = slab_ball.crease_samples(Uniform(0.2))
    again = slab_ball.crease_samples(0.2)
    assert again is first and not first.flags.writeable
    finer = slab_ball.crease_samples(0.1)
    assert len(finer) > 1.5 * len(first)
    assert np.array_equal(slab_ball.crease_samples(0.2), first)  # recomputed, the same points


@pytest.mark.parametrize("move", [
    lambda g: g.translated([0.3, -0.2, 0.1]),
    lambda g: g.rotated([[0, -1, 0], [1, 0, 0], [0, 0, 1]]).scaled(1.5),
])
def test_a_transformed_csg_slides_its_crease_samples_as_the_original(move):
    import warnings

    from ndmesh.constraints import crease_sliders
    from ndmesh.errors import ConvergenceWarning
    from ndmesh.sizing import as_size_function

    base = ndmesh.Box([0, 0, 0], [1, 1, 1]) - ndmesh.Ball([1, 1, 1], 0.5)
    counts = []
    for dom, h in ((base, 0.2), (move(base), 0.2 * (1.5 if move(base).s != 1 else 1))):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            m = ndmesh.generate(dom, h, slivers=False)
        size = as_size_function(h, dom)[0]
        counts.append(int(crease_sliders(m.points, m.info["n_fixed"], dom, h, size).sum()))
    assert counts[0] > 0 and counts[1] == counts[0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_boxes_overlapping_by_a_tenth_of_h_mesh_like_one_block(seed):
    """An L-block as three boxes that overlap by 0.1·h (a CAD habit): their edges on the
    faces of the union are no features, and the corners 0.1·h apart are one."""
    rng = np.random.default_rng(seed)
    t, Lx, Ly, D, h = *rng.uniform([0.4, 1.0, 1.0, 0.4], [0.6, 1.4, 1.4, 0.6]), 0.12
    o = 0.1 * h
    union = (ndmesh.Box([0, 0, 0], [t, t, D]) | ndmesh.Box([t - o, 0, 0], [Lx, t, D])
             | ndmesh.Box([0, t - o, 0], [t, Ly, D]))
    mesh = ndmesh.generate(union, h, seed=seed)
    assert mesh.info["valid"]
    assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 25.0
    exact = t * t * D + (Lx - t) * t * D + (Ly - t) * t * D
    assert abs(mesh.volumes().sum() - exact) < 1e-3 * exact
    # No feature point on a face of the union: each is where the boundary bends.
    features = union.feature_points(h)
    assert bent(union, features, h).all()


def _implicit_cube(**features):
    return ndmesh.Implicit(lambda p: np.max(np.abs(p - 0.5), axis=1) - 0.5, [[-0.1] * 3, [1.1] * 3],
                           **features)


def test_an_implicit_keeps_the_sharp_features_it_is_given():
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    edges = [np.array([a, b]) for a in corners for b in corners
             if np.abs(a - b).sum() == 1 and tuple(a) < tuple(b)]
    cube = _implicit_cube(corners=corners, edges=edges)
    mesh = ndmesh.generate(cube, 0.2)
    assert abs(mesh.volumes().sum() - 1.0) < 1e-9  # the edges and corners are exact
    assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 25.0
    assert np.isclose(mesh.points[:, None, :], corners[None]).all(axis=2).any(axis=0).all()
    rounded = ndmesh.generate(_implicit_cube(features=None), 0.2)
    assert rounded.volumes().sum() < 1.0 - 1e-3  # with no features the edges are cut off
    found = ndmesh.generate(_implicit_cube(), 0.2)  # the default finds them
    assert abs(found.volumes().sum() - 1.0) < 1e-9


def test_an_implicit_cylinder_takes_closed_rims():
    t = np.linspace(0, 2 * np.pi, 65)
    rim = np.c_[np.cos(t), np.sin(t)]
    f = lambda p: np.maximum(np.hypot(p[:, 0], p[:, 1]) - 1, np.abs(p[:, 2]) - 0.5)
    cyl = ndmesh.Implicit(f, [[-1.1, -1.1, -0.6], [1.1, 1.1, 0.6]],
                          edges=[np.c_[rim, np.full(65, z)] for z in (-0.5, 0.5)])
    assert len(cyl.corners()) == 0  # closed curves have no end points
    mesh = ndmesh.generate(cyl, 0.25)
    assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 25.0


@pytest.mark.parametrize("edges, match", [
    ([np.array([[0.0, 0.0, 0.0]])], "at least 2"),
    ([np.zeros((3, 3))], "zero length"),
    ([np.zeros((2, 2))], "shape"),
])
def test_an_implicit_refuses_bad_edges(edges, match):
    with pytest.raises(ndmesh.GeometryError, match=match):
        _implicit_cube(edges=edges)
