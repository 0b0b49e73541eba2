"""2-D at every size and corner: the loop's stop, sizes inside the domain, sharp tips."""

import numpy as np
import pytest

import ndmesh
from ndmesh.errors import SizeError
from ndmesh.improve.polish2d import min_angles
from ndmesh.quality.measures import radius_ratio
from ndmesh.sizing import as_size_function


def test_loop_waits_for_the_boundary_points():
    # The lattice's interior starts near equilibrium: without the boundary
    # test and without a warm-up the loop stopped after 5 iterations here.
    s = ndmesh.Settings.for_dim(2).replace(warmup=0)
    m = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.012, settings=s, slivers=False)
    assert m.info["converged"]
    assert m.info["iterations"] > 30
    assert min_angles(m.points, m.cells).min() > 15


SOURCE = [0.123, 0.456]


def _point_source(p):
    return np.minimum(0.005 + 0.3 * np.linalg.norm(p - SOURCE, axis=1), 0.5)


def test_the_smallest_size_is_found_between_the_samples():
    square = ndmesh.Box([-2, -2], [2, 2])
    h0 = as_size_function(_point_source, square)[1]
    assert 0.005 <= h0 < 0.0051  # the coarse samples alone gave 0.0153
    m = ndmesh.generate(square, _point_source)
    near = np.linalg.norm(m.points - SOURCE, axis=1) < 0.05
    assert near.sum() > 20


def test_a_given_smallest_size_is_used():
    def h(p):
        return np.full(len(p), 0.2)

    h.h_min = 0.1
    assert as_size_function(h, ndmesh.Ball([0, 0], 1.0))[1] == 0.1


def test_sizes_outside_the_domain_do_not_change_the_mesh():
    disk = ndmesh.Ball([0, 0], 1.0)
    r = lambda p: np.linalg.norm(p, axis=1)  # noqa: E731
    free = ndmesh.generate(disk, lambda p: 0.1 + 0.1 * np.minimum(1 - r(p), 1))
    clamped = ndmesh.generate(disk, lambda p: 0.1 + 0.1 * np.clip(1 - r(p), 0, 1))
    assert len(free.points) == len(clamped.points)


def test_a_size_negative_inside_a_hole_is_accepted():
    # The paper's rectangle with a circular hole, its size as written: negative in the hole.
    domain = ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.5)
    m = ndmesh.generate(domain, lambda p: 0.05 + 0.3 * (np.linalg.norm(p, axis=1) - 0.5))
    assert m.info["valid"] and min_angles(m.points, m.cells).min() >= 30


def test_a_size_not_positive_inside_names_the_place():
    domain = ndmesh.Box([-1, -1], [1, 1])
    with pytest.raises(SizeError, match=r"inside the domain.*at \["):
        ndmesh.generate(domain, lambda p: 0.1 - 0.2 * (p[:, 0] > 0.5))


def _wedge(alpha):
    a = np.radians(alpha) / 2
    return ndmesh.Polygon([[0, 0], [np.cos(a), -np.sin(a)], [np.cos(a), np.sin(a)]])


def _isosceles_q(alpha):
    a = np.radians(alpha)
    base, area = 2 * np.sin(a / 2), 0.5 * np.sin(a)
    return 2 * (area / (1 + base / 2)) / (base / (4 * area))


@pytest.mark.parametrize("alpha", [5, 15, 30])
@pytest.mark.parametrize("h", [0.2, 0.03])
def test_a_sharp_tip_is_split_by_a_fan(alpha, h):
    m = ndmesh.generate(_wedge(alpha), h)
    p, t = m.points, m.cells
    at_tip = (np.linalg.norm(p[t], axis=2) < 1e-12).any(axis=1)
    q = radius_ratio(p, t)
    assert at_tip.sum() == 1 and q[at_tip].min() >= 0.8 * _isosceles_q(alpha)
    assert min_angles(p, t)[~at_tip].min() >= 30


@pytest.mark.parametrize("alpha, h, seed", [(15, 0.1, 0), (8, 0.05, 1), (5, 0.07, 2)])
def test_the_wedge_beyond_a_fan_keeps_30_degrees(alpha, h, seed):
    # Where the wedge is one to two sizes wide, the free points went onto the
    # edges and left one row of triangles across it: 26.8, 26.6 and 22.0 deg
    # before the strip (a row of fixed points on the bisector).
    m = ndmesh.generate(_wedge(alpha), h, seed=seed)
    p, t = m.points, m.cells
    at_tip = (np.linalg.norm(p[t], axis=2) < 1e-12).any(axis=1)
    assert min_angles(p, t)[~at_tip].min() >= 30


def test_no_free_point_inside_a_tips_fixed_points():
    wedge = _wedge(8)
    m = ndmesh.generate(wedge, 0.05)
    covered = wedge.fixed_cover(0.05)
    free = np.arange(len(m.points)) >= m.info["n_fixed"]
    assert covered is not None and not covered(m.points[free]).any()
    assert covered(np.array([[0.3, 0.0]]))[0] and not covered(np.array([[0.99, 0.0]]))[0]
    assert ndmesh.Box([0, 0], [1, 1]).fixed_cover(0.05) is None
    moved = wedge.translated([1.0, 2.0]).fixed_cover(0.05)
    assert moved(np.array([[1.3, 2.0]]))[0] and not moved(np.array([[0.3, 0.0]]))[0]


@pytest.mark.parametrize("alpha, h, seed", [(10, 0.025, 0), (10, 0.0125, 1), (20, 0.025, 2)])
def test_a_csg_difference_keeps_a_tips_fan(alpha, h, seed):
    # A small disk away from the tip dropped the fan: the CSG kept only the
    # operands' corners (tip ratio 0.19, 20 deg away from the tip at 10 deg).
    domain = _wedge(alpha) - ndmesh.Ball([0.8, 0.0], 0.03)
    m = ndmesh.generate(domain, h, seed=seed)
    p, t = m.points, m.cells
    at_tip = (np.linalg.norm(p[t], axis=2) < 1e-12).any(axis=1)
    q = radius_ratio(p, t)
    assert at_tip.sum() == 1 and q[at_tip].min() >= 0.8 * _isosceles_q(alpha)
    assert min_angles(p, t)[~at_tip].min() >= 30


def test_csg_keeps_a_fan_only_where_the_other_operand_leaves_it_alone():
    wedge = _wedge(10)
    assert len((wedge - ndmesh.Ball([0.8, 0.0], 0.03)).fixed_groups(0.05)) == 1
    assert len((wedge | ndmesh.Box([0.6, -0.3], [1.2, 0.3])).fixed_groups(0.05)) == 1
    assert (wedge - ndmesh.Ball([0.15, 0.0], 0.01)).fixed_groups(0.05) == []  # a hole in the fan
    assert (ndmesh.Box([-1, -1], [2, 1]) - wedge).fixed_groups(0.05) == []  # a notch: no tip
    moved = (wedge - ndmesh.Ball([0.8, 0.0], 0.03)).translated([1.0, 2.0]).fixed_cover(0.05)
    assert moved(np.array([[1.3, 2.0]]))[0] and not moved(np.array([[0.3, 0.0]]))[0]


FAMILIES = {
    "disk": ndmesh.Ball([0, 0], 1.0),
    "square-disk": ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.5),
    "L-shape": ndmesh.Polygon([[0, 0], [1, 0], [1, 1], [-1, 1], [-1, -1], [0, -1]]),
    "quarter-annulus": ndmesh.Ball([0, 0], 1.0) - ndmesh.Ball([0, 0], 0.5) & ndmesh.Box([0, 0], [1, 1]),
    "triangle-60": ndmesh.Polygon([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]]),
}


@pytest.mark.parametrize("name", sorted(FAMILIES))
@pytest.mark.parametrize("h, seed", [(0.2, 0), (0.07, 1), (0.04, 2)])
def test_families_keep_30_degrees(name, h, seed):
    m = ndmesh.generate(FAMILIES[name], h, seed=seed)
    assert m.info["valid"] and m.info["converged"]
    assert min_angles(m.points, m.cells).min() >= 30


@pytest.mark.parametrize("h", [0.1, 0.05])
def test_disk_area_error_is_below_h_squared(h):
    m = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), h)
    assert abs(m.volumes().sum() - np.pi) <= h * h


@pytest.mark.parametrize("case", ["paper-hole", "paper-sources", "paper-naca", "paper-polygon"])
def test_the_papers_examples_run_as_written(case):
    from benchmarks.planar import PAPER

    make, size, fixed, _ = PAPER[case]
    fix = fixed() if callable(fixed) else fixed
    m = ndmesh.generate(make(), size, fixed_points=fix)
    assert m.info["valid"]
    assert min_angles(m.points, m.cells).min() >= 29


L_SHAPE = [[0, 0], [1, 0], [1, 1], [-1, 1], [-1, -1], [0, -1]]


def test_the_l_shape_reaches_the_mean_quality_target():
    # The lattice's rows met the walls at every offset and left the boundary
    # layer uneven: mean q 0.9963 at h = 0.025 (issue 21 asks 0.997).
    m = ndmesh.generate(ndmesh.Polygon(L_SHAPE), 0.025, seed=0)
    q = radius_ratio(m.points, m.cells)
    assert q.mean() >= 0.997
    assert min_angles(m.points, m.cells).min() >= 30


def test_the_boundary_starts_evenly_spaced_between_the_corners():
    from ndmesh.distmesh import boundary2d

    domain, h = ndmesh.Polygon(L_SHAPE), 0.05
    size = as_size_function(h, domain)[0]
    corners = domain.feature_points(size)
    x = boundary2d.boundary_points(domain, size, h, corners, 1e-9)
    assert np.abs(domain(x)).max() < 1e-9
    v = np.asarray(L_SHAPE, dtype=float)
    for a, b in zip(v, np.roll(v, -1, axis=0)):  # each wall: its corners and points at h
        e = (b - a) / np.linalg.norm(b - a)
        off, along, length = np.abs((x - a) @ np.array([-e[1], e[0]])), (x - a) @ e, np.linalg.norm(b - a)
        u = np.sort(np.concatenate([[0.0, length], along[(off < 1e-9) & (along > 0) & (along < length)]]))
        assert np.allclose(np.diff(u), h, rtol=1e-3)


def test_a_convex_boundary_starts_spaced_for_the_row_inside():
    # On a curve of curvature κ the next row, √3/2 h inside, is shorter by
    # 1 - κ √3/2 h: the boundary's spacing s (1 - κ √3/4 h) = h averages them.
    from ndmesh.distmesh import boundary2d

    disk, h = ndmesh.Ball([0, 0], 1.0), 0.1
    x = boundary2d.boundary_points(disk, as_size_function(h, disk)[0], h, np.zeros((0, 2)), 1e-9)
    assert np.abs(disk(x)).max() < 1e-9
    gaps = np.diff(np.sort(np.arctan2(x[:, 1], x[:, 0])))
    want = h / (1 - np.sqrt(3) / 4 * h)
    assert len(x) == round(2 * np.pi / want)
    assert np.allclose(gaps, 2 * np.pi / len(x), rtol=1e-2)
