"""Geometry.features(h): the one list of sharp features, with ids and projections."""

import numpy as np
import pytest
from scipy.spatial import cKDTree
from surface_shapes import cube, icosphere

import ndmesh
from ndmesh.distmesh import lattice

BOX3 = ndmesh.Box([-1, -1, -1], [1, 1, 1])
CUT = BOX3 - ndmesh.Ball([1, 1, 1], 0.8)
SHAPES = {
    "box-3d": BOX3,
    "box-4d": ndmesh.Box([0] * 4, [1] * 4),
    "box-minus-ball": CUT,
    "moved-cut": CUT.translated([0.3, -0.2, 0.1]),
    "cylinder": ndmesh.Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0),
    "ball-and-box": ndmesh.Ball([0, 0, 0], 1.0) & ndmesh.Box([-2, -2, -0.5], [2, 2, 0.5]),
    "polygon": ndmesh.Polygon([[0, 0], [1, 0], [1, 1], [0.5, 0.4], [0, 1]]),
    "ball": ndmesh.Ball([0, 0, 0], 1.0),
    "extrusion": ndmesh.Extrusion(ndmesh.Box([0, 0], [1, 1]) - ndmesh.Ball([1, 1], 0.5), 0.5),
    "revolution": ndmesh.Revolution(ndmesh.Polygon([[0, 0], [1, 0], [0.5, 1]])),
    "extrusion-4d": ndmesh.Extrusion(ndmesh.Ball([0, 0, 0], 1.0), 1.0),
}


def rows(x):
    return {tuple(r) for r in np.round(np.asarray(x), 12)}


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_features_partition_the_fixed_points_and_lie_on_the_boundary(name):
    g = SHAPES[name]
    feats = g.features(0.3)
    assert [f.id for f in feats] == list(range(len(feats)))
    assert all(0 <= f.dim <= max(g.dim - 2, 0) for f in feats)
    every = [f.points for f in feats]
    assert rows(np.vstack(every) if every else np.zeros((0, g.dim))) == rows(g.feature_points(0.3))
    assert sum(map(len, every)) == len(rows(np.vstack(every))) if every else True  # disjoint
    scale = float(np.ptp(g.bbox, axis=0).max())
    for f in feats:
        d = g(f.points)
        assert d.max() <= 1e-9 * scale
        # on the boundary, but for the bisector points of a sharp tip's strip
        inside = d < -1e-9 * scale
        assert not inside.any() or isinstance(g, ndmesh.Polygon) and f.dim == 0


def test_a_smooth_shape_has_no_features():
    assert SHAPES["ball"].features(0.2) == []


@pytest.mark.parametrize("name", ["box-minus-ball", "moved-cut", "ball-and-box", "extrusion-4d"])
def test_the_crease_projects_onto_both_operand_surfaces(name):
    g = SHAPES[name]
    crease = [f for f in g.features(0.25) if f.project is not None]
    assert len(crease) == 1 and crease[0].dim == g.dim - 2
    x = crease[0].points
    rng = np.random.default_rng(0)
    y = crease[0].project(x + 0.02 * rng.standard_normal(x.shape))
    da, db, _, _ = g.crease_parts(y)
    assert np.abs(da).max() < 1e-8 and np.abs(db).max() < 1e-8
    assert np.abs(g(y)).max() < 1e-8


def test_a_transform_maps_every_feature():
    v = np.array([0.3, -0.2, 0.1])
    base, moved = CUT.features(0.25), SHAPES["moved-cut"].features(0.25)
    assert [(f.dim, len(f.points), f.project is None) for f in base] == [
        (f.dim, len(f.points), f.project is None) for f in moved
    ]
    for a, b in zip(base, moved):
        assert rows(a.points + v) == rows(b.points)


def test_the_lattice_labels_each_fixed_point_with_its_feature():
    user = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, -1.0]])  # the second is a corner of the box
    pts, labels, feats = lattice.fixed_points(CUT, 0.25, user, 1e-3 * 0.25)
    assert len(pts) == len(labels) == len(rows(pts))  # the duplicate corner is merged
    assert feats[-1].dim == 0 and rows(feats[-1].points) == rows(user)
    for f in feats[:-1]:
        assert rows(pts[labels == f.id]) == rows(f.points)
    assert rows(pts[labels == feats[-1].id]) == {(0.0, 0.0, 0.0)}


def test_generate_slides_only_the_crease_samples():
    """Each fixed point of the mesh is where the lattice put it, or on the crease (slid)."""
    from scipy.spatial import cKDTree

    mesh = ndmesh.generate(CUT, 0.3)
    nf = mesh.info["n_fixed"]
    pts, labels, feats = lattice.fixed_points(CUT, 0.3, None, 1e-3 * 0.3)
    dist, near = cKDTree(pts).query(mesh.points[:nf])
    moved = dist > 1e-12
    assert moved.any() and not moved.all()
    da, db, _, _ = CUT.crease_parts(mesh.points[:nf][moved])
    assert np.abs(da).max() < 1e-8 and np.abs(db).max() < 1e-8
    crease = np.array([feats[k].project is not None for k in labels])
    assert crease.sum() >= moved.sum()


@pytest.mark.parametrize("seed", range(4))
def test_the_corners_where_a_ball_cuts_box_edges_are_mesh_vertices(seed):
    """A free point pushed out at a cut corner came back onto it (the projection maps the
    region outside a box edge onto the edge) and the corner's cells were dropped: Box -
    Ball([1, 1, 1], 0.8) at h=0.3 lost 4 of its 82 feature points, two cut corners among them."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    r, h = (0.8, 0.3) if seed == 0 else (rng.uniform(0.5, 1.2), rng.uniform(0.2, 0.35))
    corner = np.array([1.0, 1.0, 1.0]) * rng.choice([-1, 1], 3) if seed else np.ones(3)
    dom = BOX3 - ndmesh.Ball(corner, r)
    mesh = ndmesh.generate(dom, h, seed=seed)
    assert mesh.info["features"]["lost"] == 0
    corners = [f.points for f in dom.features(h) if f.dim == 0][0]
    assert cKDTree(mesh.points).query(corners)[0].max() < 1e-12


def _noisy_sphere(seed, amplitude=0.02):
    """A tessellated sphere with radial noise: sharp edges between its own triangles."""
    v, f = icosphere(4)
    rng = np.random.default_rng(seed)
    return ndmesh.Surface(v * (1 + amplitude * rng.uniform(-1, 1, len(v)))[:, None], f)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_scan_s_corners_closer_than_h_merge_into_one(seed):
    """Scanned surfaces have corners 0.2 h apart (1183 here): fixed points that close made flat
    cells and were lost. A corner absorbs the feature points within MERGE·h, none is dropped."""
    from ndmesh.geometry.surface import MERGE

    surface, h = _noisy_sphere(seed), 0.25
    raw, corners, points = surface.corners(), surface.point_features(h), surface.feature_points(h)
    assert len(raw) > 1000 and rows(corners) <= rows(points)
    gap = cKDTree(points).query(corners, k=2)[0][:, 1]
    assert gap.min() >= MERGE * h - 1e-12  # none left near a corner (no thin wall here)
    assert cKDTree(points).query(raw)[0].max() < MERGE * h  # every corner is merged, not lost
    mesh = ndmesh.generate(surface, h, seed=seed)
    assert mesh.info["valid"] and mesh.info["features"]["lost"] == 0


def test_the_two_sides_of_a_thin_wall_keep_their_corners():
    """Corners 0.1 apart across a plate are not merged at h = 0.4 (their midpoint is inside)."""
    v, f = cube()
    plate = ndmesh.Surface(v * [1.0, 1.0, 0.1], f)
    box = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 0.1)])
    assert cKDTree(plate.point_features(0.4)).query(box)[0].max() < 1e-9


def test_boxes_sharing_face_planes_in_4d_have_no_feature_inside_a_face():
    """An L of three 4-D boxes overlapping by 0.1·h: the overlap faces x = t - o, y = t - o
    hold no feature point (operand edges in the union's faces, corners on its edges,
    the crease inside coplanar faces are no features), and the re-entrant face is kept."""
    t, o, h = 0.5, 0.024, 0.24
    lo, hi = np.zeros(4), np.array([t, t, 1.0, 0.7])
    union = (ndmesh.Box(lo, hi) | ndmesh.Box([t - o, 0, 0, 0], [1.5, t, 1.0, 0.7])
             | ndmesh.Box([0, t - o, 0, 0], [t, 1.1, 1.0, 0.7]))
    x = np.vstack([f.points for f in union.features(h)])
    assert not np.isclose(x[:, :2], t - o).any()
    on_reentrant = np.isclose(x[:, :2], t).all(axis=1)
    assert on_reentrant.sum() >= 4  # the corners of the re-entrant 2-face at least


def test_the_reentrant_2_face_of_a_4d_l_is_sampled_inside():
    """The crease of (box1 | box2) | box3 is the re-entrant 2-face x = y = t, where
    box1 | box2 has an edge: Newton lands on it exactly, where that operand's gradient is
    the other's, and the sampler dropped every such point. Without samples inside the
    2-face the final triangulation dropped cells across it (st-lblock seeds 1, 2)."""
    t, o, h = 0.5, 0.024, 0.24
    lo, hi = np.zeros(4), np.array([t, t, 1.0, 0.7])
    union = (ndmesh.Box(lo, hi) | ndmesh.Box([t - o, 0, 0, 0], [1.5, t, 1.0, 0.7])
             | ndmesh.Box([0, t - o, 0, 0], [t, 1.1, 1.0, 0.7]))
    x = union.crease_samples(h)
    on_face = np.isclose(x[:, :2], t).all(axis=1)
    inner = on_face & (x[:, 2] > 0.5 * h) & (x[:, 2] < 1 - 0.5 * h) & (x[:, 3] > 0.5 * h) & (x[:, 3] < 0.7 - 0.5 * h)
    assert inner.sum() >= 2
    assert np.abs(union(x)).max() <= 1e-9
