"""``Implicit(..., features="auto")``: the sharp features found from the function alone."""

import itertools

import numpy as np
import pytest
from scipy.spatial import cKDTree

import ndmesh
from benchmarks import families_implicit
from ndmesh.geometry.features import samples


def _rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _box(rng):
    """A rotated box as one max of planes, its corners ``(8, 3)`` and its edges' ends."""
    R, c, s = _rotation(rng), rng.uniform(-0.2, 0.2, 3), rng.uniform(0.4, 0.8, 3)
    corners = np.array(list(itertools.product((-1, 1), repeat=3))) * s @ R.T + c
    f = lambda p: np.max(np.abs((p - c) @ R) - s, axis=1)
    edges = [(a, b) for a, b in itertools.combinations(range(8), 2)
             if np.abs(corners[a] - corners[b]).sum() > 0 and (a ^ b).bit_count() == 1]
    return ndmesh.Implicit(f, [[-1.8] * 3, [1.8] * 3], features="auto"), corners, edges


def _segment_distance(x, a, b):
    t = np.clip((x - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    return np.linalg.norm(x - a - t[:, None] * (b - a), axis=1)


@pytest.mark.parametrize("seed", range(4))
def test_a_rotated_box_finds_its_corners_and_edges(seed):
    rng = np.random.default_rng(seed)
    box, corners, edges = _box(rng)
    h = rng.uniform(0.12, 0.25)
    points, curves = box.point_features(h), box.sharp_curves(h)
    assert len(points) == 8 and len(curves) == 12
    assert cKDTree(points).query(corners)[0].max() < 1e-6 * h
    along = samples(curves, h, 3)
    gap = np.min([_segment_distance(along, corners[a], corners[b]) for a, b in edges], axis=0)
    assert gap.max() < 0.05 * h  # every sample of a found edge is on a true edge
    for a, b in edges:  # and every true edge is found: its middle is near a curve sample
        assert np.linalg.norm(along - (corners[a] + corners[b]) / 2, axis=1).min() < 0.6 * h
    assert np.abs(box(np.vstack([points, along]))).max() < 1e-4 * h


def _cube(**features):
    return ndmesh.Implicit(lambda p: np.max(np.abs(p - 0.5), axis=1) - 0.5, [[-0.1] * 3, [1.1] * 3],
                           **features)


@pytest.mark.parametrize("seed", [0, 1])
def test_an_implicit_cube_with_found_features_meshes_as_with_given_ones(seed):
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=3)))
    edges = [corners[[a, b]] for a, b in itertools.combinations(range(8), 2) if (a ^ b).bit_count() == 1]
    given = ndmesh.generate(_cube(corners=corners, edges=edges), 0.2, seed=seed)
    found = ndmesh.generate(_cube(features="auto"), 0.2, seed=seed)
    for mesh in (given, found):
        assert mesh.info["valid"]
        assert abs(mesh.volumes().sum() - 1.0) < 1e-9  # the edges and corners are exact
        assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 25.0
        assert cKDTree(mesh.points).query(corners)[0].max() < 1e-9
    q = [ndmesh.quality.radius_ratio(m).mean() for m in (given, found)]
    assert abs(q[0] - q[1]) < 0.02


SMOOTH = {
    "ball": (lambda p: np.linalg.norm(p, axis=1) - 1, [[-1.3] * 3, [1.3] * 3]),
    "torus": (lambda p: (np.hypot(p[:, 0], p[:, 1]) - 1) ** 2 + p[:, 2] ** 2 - 0.09,
              [[-1.4, -1.4, -0.4], [1.4, 1.4, 0.4]]),
    "ellipsoid": (lambda p: (p[:, 0] / 1.2) ** 2 + (p[:, 1] / 0.6) ** 2 + (p[:, 2] / 0.3) ** 2 - 1,
                  [[-1.3, -0.7, -0.4], [1.3, 0.7, 0.4]]),
    "blend": (lambda p: _smooth_min(np.linalg.norm(p - [0.4, 0, 0], axis=1) - 0.6,
                                    np.linalg.norm(p + [0.4, 0, 0], axis=1) - 0.6, 0.3),
              [[-1.2, -0.8, -0.8], [1.2, 0.8, 0.8]]),
    "disk": (lambda p: (p**2).sum(axis=1) - 1, [[-1.2] * 2, [1.2] * 2]),
}


def _smooth_min(a, b, r):
    w = np.clip(0.5 + 0.5 * (b - a) / r, 0, 1)
    return b * (1 - w) + a * w - r * w * (1 - w)


@pytest.mark.parametrize("name", SMOOTH)
def test_a_smooth_implicit_has_no_features(name):
    f, bbox = SMOOTH[name]
    shape = ndmesh.Implicit(f, bbox, features="auto")
    for h in (0.08, 0.3):
        assert len(shape.point_features(h)) == 0 and shape.sharp_curves(h) == []
        assert len(shape.feature_points(h)) == 0


@pytest.mark.parametrize("k", [0.5, 0.9])
def test_cusp_points_and_a_cone_apex_are_found(k):
    spindle = ndmesh.Implicit(lambda p: p[:, 0] ** 2 + p[:, 1] ** 2 - k * k * (1 - p[:, 2] ** 2) ** 3,
                              [[-k - 0.05, -k - 0.05, -1.05], [k + 0.05, k + 0.05, 1.05]], features="auto")
    h = 0.1
    tips = np.array([[0, 0, -1.0], [0, 0, 1.0]])
    points = spindle.point_features(h)
    assert len(points) == 2 and spindle.sharp_curves(h) == []
    assert cKDTree(points).query(tips)[0].max() < 1e-9 * h  # a corner is a vertex
    cone = ndmesh.Implicit(
        lambda p: np.maximum.reduce([p[:, 0] ** 2 + p[:, 1] ** 2 - (k * p[:, 2]) ** 2, -p[:, 2], p[:, 2] - 1]),
        [[-k - 0.05, -k - 0.05, -0.05], [k + 0.05, k + 0.05, 1.05]], features="auto")
    points, curves = cone.point_features(h), cone.sharp_curves(h)
    assert len(points) == 1 and np.linalg.norm(points[0]) < 1e-9 * h  # a corner is a vertex
    assert len(curves) == 1 and curves[0].closed  # the rim
    _, rim = families_implicit.cone(k, h)
    assert cKDTree(samples(curves, h, 3)).query(rim)[0].max() < 0.6 * h
    assert np.abs(np.hypot(*samples(curves, h, 3)[:, :2].T) - k).max() < 0.01 * h


@pytest.mark.parametrize("seed", range(3))
def test_a_ball_cut_by_planes_finds_the_corners_where_three_surfaces_meet(seed):
    rng = np.random.default_rng(seed)
    h = 0.12
    while True:  # a member whose corners are apart (closer than h they may be merged)
        normals = rng.standard_normal((3, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        offsets = rng.uniform(0.3, 0.7, 3)
        truth, rims = families_implicit.cut_ball(normals, offsets, h / 5)  # rims at h / 100
        if len(truth) > 1 and cKDTree(truth).query(truth, k=2)[0][:, 1].min() > 1.5 * h:
            break
    shape = ndmesh.Implicit(
        lambda p: np.max([(p**2).sum(axis=1) - 1] + [p @ n - o for n, o in zip(normals, offsets)], axis=0),
        [[-1.2] * 3, [1.2] * 3], features="auto")
    points = shape.point_features(h)
    assert len(points) == len(truth)
    assert cKDTree(points).query(truth)[0].max() < 0.01 * h
    along = np.vstack([points, samples(shape.sharp_curves(h), h, 3)])
    assert cKDTree(rims).query(along)[0].max() < 0.05 * h


def test_a_2d_polygon_finds_its_corners():
    square = ndmesh.Implicit(lambda p: np.abs(p).max(axis=1) - 1, [[-1.2] * 2, [1.2] * 2], features="auto")
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=2)))
    assert cKDTree(square.point_features(0.1)).query(corners)[0].max() < 1e-9
    mesh = ndmesh.generate(square, 0.2)
    assert abs(mesh.volumes().sum() - 4.0) < 1e-9
    assert cKDTree(mesh.points).query(corners)[0].max() < 1e-12


def test_found_features_are_kept_for_the_size_asked_and_corners_reports_them():
    cube = _cube(features="auto")
    assert len(cube.corners()) == 0  # nothing asked yet
    assert len(cube.point_features(0.25)) == 8
    assert len(cube.corners()) == 8
    assert cube.point_features(0.25) is cube.point_features(0.25)


def test_auto_features_refuse_bad_arguments():
    with pytest.raises(ndmesh.GeometryError, match="None or"):
        _cube(features="all")


def test_features_are_found_by_default_unless_given_or_switched_off_or_4d():
    assert len(_cube().point_features(0.25)) == 8  # "auto" is the default
    assert len(_cube(features=None).point_features(0.25)) == 0
    given = _cube(corners=[[0.0, 0, 0]])
    assert len(given.point_features(0.25)) == 1 and given.sharp_curves(0.25) == []
    tesseract = ndmesh.Implicit(lambda p: np.max(np.abs(p), axis=1) - 1, [[-1.1] * 4, [1.1] * 4])
    assert len(tesseract.point_features(0.5)) == 0  # no search in 4-D
