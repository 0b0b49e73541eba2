"""Properties of sliver removal: quality floor, validity, fidelity, no mutation."""

import functools
import warnings
from itertools import combinations
from math import gamma, pi

import numpy as np
import pytest
from scipy.integrate import quad
from surface_shapes import cube

import ndmesh
from ndmesh import quality
from ndmesh.constraints import flat_frames
from ndmesh.errors import ConvergenceWarning, NdmeshError
from ndmesh.improve.slivers import RATIO, remove
from ndmesh.improve.slivers.flips import flipped, polygon_triangulations
from ndmesh.improve.slivers.stars import scores
from ndmesh.improve.slivers.surface import peeled
from ndmesh.mesh import Mesh
from ndmesh.settings import Settings
from ndmesh.simplices import boundary_facets, cell_neighbors, facets, signed_volumes


def ball_volume(d, r=1.0):
    return pi ** (d / 2) / gamma(d / 2 + 1) * r**d


def raw(domain, h, seed=0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return ndmesh.generate(domain, h, seed=seed, slivers=False)


BALL3, BALL4 = ndmesh.Ball([0, 0, 0], 1.0), ndmesh.Ball([0, 0, 0, 0], 1.0)
CUBE, BOX4 = ndmesh.Box([0, 0, 0], [1, 1, 1]), ndmesh.Box([0, 0, 0, 0], [1, 1, 1, 1])
# A cylinder by CSG (an infinite cylinder cut by a slab): its rims are sampled creases.
CSG_CYLINDER = ndmesh.Implicit(
    lambda p: np.sqrt((p[:, :2] ** 2).sum(axis=1)) - 0.5, [[-0.5, -0.5, -0.1], [0.5, 0.5, 1.1]]
) & ndmesh.Box([-2, -2, 0], [2, 2, 1])
BOX4_HOLE = ndmesh.Box([-1] * 4, [1] * 4) - ndmesh.Ball([0, 0, 0, 0], 0.3)
CASES = {
    "ball3-h0.3-s0": (BALL3, 0.3, 0),
    "ball3-h0.25-s1": (BALL3, 0.25, 1),
    "ball3-h0.2-s2": (BALL3, 0.2, 2),
    "cube-h0.25-s0": (CUBE, 0.25, 0),
    "cube-h0.2-s1": (CUBE, 0.2, 1),
    "shell3-h0.25-s0": (BALL3 - ndmesh.Ball([0, 0, 0], 0.5), 0.25, 0),
    "ball4-h0.4-s0": (BALL4, 0.4, 0),
    "ball4-h0.45-s1": (BALL4, 0.45, 1),
    "box4-h0.3-s0": (BOX4, 0.3, 0),  # vertices on its 2-faces slide within them
    "csg-cylinder-h0.15-s0": (CSG_CYLINDER, 0.15, 0),
    # Its small hole is the only curved part: shrinking the error (+2.9e-2)
    # for free once overshot it to -0.24 before moves were charged past zero.
    "box4-minus-ball-h0.5-s0": (BOX4_HOLE, 0.5, 0),
}


@functools.cache
def _run(key):
    domain, h, seed = CASES[key]
    before = raw(domain, h, seed)
    points, cells, info = before.points.copy(), before.cells.copy(), dict(before.info)
    after = remove(before, domain, h=h)
    assert np.array_equal(before.points, points) and np.array_equal(before.cells, cells)
    assert before.info.keys() == info.keys()  # the input mesh is not touched
    return domain, h, before, after


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def case(request):
    return _run(request.param)


CUBES = [k for k in CASES if CASES[k][0] in (CUBE, BOX4)]  # unit boxes


@pytest.fixture(scope="module", params=CUBES, ids=CUBES)
def cube_case(request):
    return _run(request.param)


# The floors: 3-D min dihedral >= 25°, max <= 150°, no q < 0.3; 4-D min >= 10°.
FLOOR = {3: (25.0, 150.0, 0.3), 4: (10.0, 180.0, 0.1)}


def test_quality_floor_reached(case):
    _, _, before, after = case
    lo, hi = quality.min_max_dihedral(after)
    floor, ceiling, qmin = FLOOR[after.dim]
    assert lo.min() >= floor
    assert hi.max() <= ceiling
    assert quality.radius_ratio(after).min() >= qmin
    report = after.info["slivers"]
    assert report["below_target"] == int(
        (scores(after.points, after.cells, RATIO) < Settings.for_dim(after.dim).sliver_target).sum()
    )
    assert report["min_dihedral_after"] == pytest.approx(lo.min())
    assert report["min_dihedral_before"] == pytest.approx(
        quality.min_max_dihedral(before)[0].min()
    )


def test_every_cell_valid(case):
    after = case[3]
    assert (after.volumes() > 0).all()
    assert (quality.radius_ratio(after) > 0.1).all()
    used = np.zeros(len(after.points), dtype=bool)
    used[after.cells] = True
    assert used.all()


def assert_conforming_closed(after):
    """No facet in three cells, a closed boundary, and no overlaps or holes."""
    nbr = cell_neighbors(after.cells)
    f = np.sort(facets(after.cells), axis=1)
    _, counts = np.unique(f, axis=0, return_counts=True)
    assert counts.max() == 2  # no facet is shared by three cells
    assert (nbr < 0).sum() == len(after.boundary_facets())
    bf = boundary_facets(after.cells)
    k = bf.shape[1]
    ridges = np.sort(
        np.concatenate([np.delete(bf, i, axis=1) for i in range(k)]), axis=1
    )
    assert (np.unique(ridges, axis=0, return_counts=True)[1] == 2).all()
    # No overlaps or holes: the volume the boundary encloses (cones from the
    # origin over the outward facets) equals the sum of the cell volumes.
    d = after.dim
    cones = np.hstack([np.full((len(bf), 1), len(after.points)), bf])
    enclosed = signed_volumes(np.vstack([after.points, np.zeros(d)]), cones).sum()
    assert enclosed == pytest.approx(after.volumes().sum(), rel=1e-9)


def test_conforming_closed_boundary(case):
    assert_conforming_closed(case[3])


def test_boundary_on_surface(case):
    domain, h, _, after = case
    bv = np.unique(after.boundary_facets())
    assert np.abs(domain(after.points[bv])).max() <= 1e-3 * h
    assert domain(after.points).max() <= 1e-3 * h


def test_volume_error_not_worse(case):
    domain, _, before, after = case
    if domain in (CUBE, BOX4):
        exact = 1.0
    elif domain is CSG_CYLINDER:
        exact = pi * 0.25
    elif domain in (BALL3, BALL4):
        exact = ball_volume(domain.dim)
    elif domain is BOX4_HOLE:
        exact = 16 - ball_volume(4, 0.3)
    else:
        exact = ball_volume(3) - ball_volume(3, 0.5)
    err0 = abs(before.volumes().sum() - exact)
    err1 = abs(after.volumes().sum() - exact)
    assert err1 <= err0 * (1 + 1e-9) + 1e-12


def test_cube_edges_stay_sharp(cube_case):
    _, _, _, after = cube_case
    X = after.points[after.boundary_facets()]  # (b, d, d)
    on_face = ((np.abs(X) < 1e-12) | (np.abs(X - 1) < 1e-12)).all(axis=1)
    assert on_face.any(axis=1).all()  # every boundary facet lies in a face of the box
    assert after.volumes().sum() == pytest.approx(1.0, rel=1e-12)  # and they fill it


def test_fixed_points_stay(case):
    """Fixed points stay, but samples of a CSG crease, which slide along it."""
    domain, h, before, after = case
    k = before.info["n_fixed"]
    samples = domain.crease_samples(h)
    on = np.zeros(k, dtype=bool)
    if len(samples):
        on = np.abs(before.points[:k, None] - samples[None]).max(axis=2).min(axis=1) < 1e-12
    assert np.array_equal(after.points[:k][~on], before.points[:k][~on])
    if on.any():
        da, db, _, _ = domain.crease_parts(after.points[:k][on])
        assert max(np.abs(da).max(), np.abs(db).max()) <= 1e-6 * h
        assert (after.points[:k][on] != before.points[:k][on]).any(axis=1).mean() > 0.1
    if domain in (CUBE, BOX4):
        corners = domain.corners()
        dist = np.abs(after.points[:, None] - corners[None]).max(axis=2).min(axis=0)
        assert (dist == 0).all()


def fixed_boundary_edges(mesh, k=None):
    """Sorted ``(i, j)`` boundary edges of ``mesh`` between two of its first ``k``
    points (default: the fixed points), as a set."""
    k = mesh.info["n_fixed"] if k is None else k
    bf = mesh.boundary_facets()
    pairs = list(combinations(range(bf.shape[1]), 2))
    e = np.sort(bf[:, pairs].reshape(-1, 2), axis=1)
    return set(map(tuple, e[(e < k).all(axis=1)].tolist()))


def box_edge_segments(points, k, lower, upper):
    """Pairs of consecutive points (of the first ``k``) along the edges of a box."""
    X = points[:k]
    on = (np.abs(X - lower) < 1e-12) | (np.abs(X - upper) < 1e-12)  # (k, d)
    pairs = []
    d = X.shape[1]
    for axis in range(d):
        others = [a for a in range(d) if a != axis]
        rows = np.flatnonzero(on[:, others].all(axis=1))
        # Points projected onto an edge may be off it by round-off (1e-17) in the
        # other coordinates: group them by the rounded values.
        keys = np.round(X[rows][:, others], 9)
        for key in {tuple(k) for k in keys}:
            line = rows[(keys == key).all(axis=1)]
            line = line[np.argsort(X[line, axis])]
            pairs += [tuple(sorted(p)) for p in zip(line[:-1].tolist(), line[1:].tolist())]
    return pairs


def test_boundary_edges_between_fixed_points_kept(case):
    _, _, before, after = case
    assert fixed_boundary_edges(before) <= fixed_boundary_edges(after)


def test_box_edge_segments_kept(cube_case):
    _, _, _, after = cube_case
    # Every edge of the box is a chain of mesh edges through the points on it
    # (fixed ones, and any the loop projected onto the edge: they slide along it).
    n = len(after.points)
    pairs = box_edge_segments(after.points, n, 0.0, 1.0)
    d = after.dim
    assert len(pairs) >= d * 2 ** (d - 1)
    assert set(pairs) <= fixed_boundary_edges(after, n)


def test_surface_cube_feature_edges_kept():
    """A cube given as a triangle surface: no sliver move cuts across its sharp edges."""
    domain = ndmesh.Surface(*cube(4, lower=(-0.5, -0.5, -0.5)))
    before = raw(domain, 0.2)
    after = remove(before, domain, h=0.2)
    assert (after.volumes() > 0).all()
    assert fixed_boundary_edges(before) <= fixed_boundary_edges(after)
    n = len(after.points)
    pairs = box_edge_segments(after.points, n, -0.5, 0.5)
    assert len(pairs) >= 12 and set(pairs) <= fixed_boundary_edges(after, n)


def test_peel_keeps_edges_between_fixed_points():
    """A flat cap cell on the sphere is peeled unless two of its vertices are pinned."""
    a = np.radians(8.0)
    u = np.array([0.0, 1.6, 3.2, 4.8])
    x = np.c_[np.sin(a) * np.cos(u), np.sin(a) * np.sin(u), np.full(4, np.cos(a))]
    cells = np.array([[0, 1, 2, 3]])
    if signed_volumes(x, cells)[0] < 0:
        cells = cells[:, [1, 0, 2, 3]]
    kw = {"smooth": np.ones(4, dtype=bool), "domain": BALL3}
    assert not peeled(x, cells, np.array([True]), **kw).any()
    one = np.array([True, False, False, False])
    assert not peeled(x, cells, np.array([True]), pinned=one, **kw).any()
    two = np.array([True, False, True, False])
    assert peeled(x, cells, np.array([True]), pinned=two, **kw).all()


@pytest.mark.parametrize("behind, peel", [(1, True), (2, False)])
def test_peel_with_pinned_vertices_keeps_the_faces_between_them(behind, peel):
    """Two pinned vertices: peel only if the facet opposite a free vertex gets exposed.

    That facet holds the edge between the pinned vertices, which so stays on
    the boundary; exposing only the facet opposite a pinned vertex would not.
    """
    a = np.radians(8.0)
    u = np.array([0.0, 1.6, 3.2, 4.8])
    x = np.c_[np.sin(a) * np.cos(u), np.sin(a) * np.sin(u), np.full(4, np.cos(a))]
    x = np.vstack([x, [0.0, 0.0, 0.5]])  # an inner point behind the flat cap cell
    flat = [0, 1, 2, 3]
    inner = [v for v in flat if v != behind] + [4]  # shares the facet opposite `behind`
    cells = np.array([flat, inner])
    neg = signed_volumes(x, cells) < 0
    cells[neg, :2] = cells[neg, 1::-1]
    pinned = np.array([True, False, True, False, False])  # 0 and 2; 1 is free, 2 pinned
    smooth = np.array([False, True, False, True, False])
    keep = peeled(x, cells, np.array([True, False]), smooth=smooth, domain=BALL3, pinned=pinned)
    assert keep[1] and keep[0] != peel
    if peel:  # the edge 0-2 is an edge of the exposed facet, so still on the boundary
        assert any({0, 2} <= set(f) for f in boundary_facets(cells[keep]).tolist())


def test_never_worse_even_when_target_unreachable():
    before = raw(BALL3, 0.3, seed=3)
    s0 = scores(before.points, before.cells, RATIO).min()
    after = remove(before, BALL3, h=0.3, min_dihedral=60, max_passes=2)
    assert scores(after.points, after.cells, RATIO).min() >= s0
    assert after.info["slivers"]["below_target"] > 0
    assert (after.volumes() > 0).all()


def test_deterministic():
    before = raw(BALL3, 0.3)
    a, b = remove(before, BALL3, h=0.3), remove(before, BALL3, h=0.3)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)


def test_callable_size():
    size = lambda p: 0.25 + 0.1 * p[:, 0]
    before = raw(BALL3, size)
    after = remove(before, BALL3, h=size)
    assert after.info["slivers"]["below_target"] == 0
    assert (after.volumes() > 0).all()


def _spacetime_cylinder():
    ball = ndmesh.Implicit(
        lambda p: np.sqrt((p[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, 1.1]]
    )
    return ball & ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, 1])


def test_flat_side_cells_at_a_sliding_rim_are_peeled():
    """The space-time cylinder at h=0.3, seed 2: a flat cell on the curved side
    with two rim points. The rim points slide along the rim but still count
    as features for peeling; while they did not, the cell stayed at 7.8°."""
    mesh = ndmesh.generate(_spacetime_cylinder(), 0.3, seed=2)
    assert mesh.info["slivers"]["peeled"] >= 1
    assert quality.min_max_dihedral(mesh)[0].min() >= FLOOR[4][0]
    assert (mesh.volumes() > 0).all()
    assert_conforming_closed(mesh)


def test_stuck_fix_wins_back_volume_for_its_boundary_moves():
    """The space-time cylinder at h=0.3, seed 2 got stuck at 12.0° while the ODT
    sliding's volume debt was unpaid: no boundary move could spend anything.
    Winning it back (and a little more) when stuck lets it reach the target,
    and the volume error is still no worse than the raw mesh's."""
    cylinder = _spacetime_cylinder()
    before, after = raw(cylinder, 0.3, seed=2), ndmesh.generate(cylinder, 0.3, seed=2)
    report = after.info["slivers"]
    assert report["below_target"] == 0 and report["min_dihedral_after"] >= Settings.for_dim(4).sliver_target - 0.1
    exact = 4 / 3 * np.pi  # the unit 3-ball times [0, 1]
    assert abs(after.volumes().sum() - exact) <= abs(before.volumes().sum() - exact)
    assert (after.volumes() > 0).all()
    assert_conforming_closed(after)


def test_edge_collapse_frees_stuck_rim_cells():
    """The 4-D unit ball cut at t = 0.3 (h=0.3, seed 3) stalls on cells at its rim
    (winning back volume when stuck would free them too, so that is off here):
    edge collapses, and the mesh stays valid, closed and on the surface."""
    domain = ndmesh.Ball([0, 0, 0, 0], 1.0) & ndmesh.HalfSpace([0, 0, 0, 1], 0.3)
    no_saving = Settings.for_dim(4).replace(save_rounds=0)
    before, after = raw(domain, 0.3, seed=3), ndmesh.generate(domain, 0.3, seed=3, settings=no_saving)
    report = after.info["slivers"]
    assert report["collapses"] >= 1
    assert report["min_dihedral_after"] >= FLOOR[4][0]
    assert (after.volumes() > 0).all()
    assert_conforming_closed(after)
    bv = np.unique(after.boundary_facets())
    assert np.abs(domain(after.points[bv])).max() <= 1e-3 * 0.3
    exact = quad(lambda x: 4 / 3 * np.pi * (1 - x * x) ** 1.5, -1, 0.3)[0]
    assert abs(after.volumes().sum() - exact) <= abs(before.volumes().sum() - exact)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_4d_box_cut_by_a_ball_is_free_of_slivers(seed):
    """The arcs where the box's 2-faces cross the sphere are fixed features;
    without them cells spanning those arcs stayed at 2-3°. The crease points
    (where the box's faces cross the sphere) slide along the crease: while
    they stayed fixed, seeds 2 and 3 kept a cell at 4.8° and 3.2°."""
    cap = BOX4 & ndmesh.Ball([0, 0, 0, 0], 1.2)
    mesh = ndmesh.generate(cap, 0.25, seed=seed)
    assert quality.min_max_dihedral(mesh)[0].min() >= FLOOR[4][0]
    assert (mesh.volumes() > 0).all()
    assert_conforming_closed(mesh)
    fixed = mesh.points[: mesh.info["n_fixed"]]
    on_arcs = ((fixed == 1.0).sum(axis=1) == 1) & ((fixed == 0.0).sum(axis=1) == 1)
    assert on_arcs.sum() >= 12  # each of the 12 arcs keeps a fixed point


def test_generate_runs_the_stage_by_default():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        on = ndmesh.generate(BALL3, 0.3)
        off = ndmesh.generate(BALL3, 0.3, slivers=False)
        low = ndmesh.generate(BALL3, 0.3, min_dihedral=12)
    assert "slivers" in on.info and "slivers" in on.info["timings"]
    assert "slivers" not in off.info
    assert low.info["slivers"]["target"] == 12
    assert quality.min_max_dihedral(on)[0].min() >= Settings.for_dim(3).sliver_target


def test_bad_input():
    mesh2 = raw(ndmesh.Ball([0, 0], 1.0), 0.3)
    with pytest.raises(NdmeshError):
        remove(mesh2, ndmesh.Ball([0, 0], 1.0), h=0.3)
    mesh3 = raw(BALL3, 0.3)
    with pytest.raises(NdmeshError):
        remove(mesh3, BALL4, h=0.3)
    with pytest.raises(NdmeshError):
        remove(mesh3, BALL3, h=0.3, min_dihedral=80)
    flipped_cells = mesh3.cells[:, [1, 0, 2, 3]]
    with pytest.raises(NdmeshError):
        remove(Mesh(mesh3.points, flipped_cells), BALL3, h=0.3)


@pytest.mark.parametrize("m, catalan", [(3, 1), (4, 2), (5, 5), (6, 14), (7, 42)])
def test_polygon_triangulations_are_catalan(m, catalan):
    tri = polygon_triangulations(m)
    assert tri.shape == (catalan, m - 2, 3)
    # Each triangulation uses every polygon edge exactly once.
    for t in tri:
        e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [0, 2]]]), axis=1)
        keys, counts = np.unique(e, axis=0, return_counts=True)
        sides = {(i, (i + 1) % m) if i + 1 < m else (0, m - 1) for i in range(m)}
        outer = {tuple(k) for k, c in zip(keys, counts) if c == 1}
        assert outer == {tuple(sorted(s)) for s in sides}


def test_two_three_flip_kills_a_flat_pair():
    # Two tets on a nearly flat shared face; the 3 tets around the apex-apex
    # edge are far better, the union is convex, and the volume is kept.
    p = np.array(
        [[1, 0, 0], [-0.5, 0.87, 0], [-0.5, -0.87, 0], [0, 0, 0.3], [0, 0, -0.3]]
    )
    cells = np.array([[0, 1, 2, 3], [0, 2, 1, 4]])
    assert (signed_volumes(p, cells) > 0).all()
    s = scores(p, cells, RATIO)
    new, new_s, count = flipped(p, cells, s, np.ones(2, dtype=bool), ratio=RATIO, max_ring=5)
    assert count == 1 and len(new) == 3
    assert (signed_volumes(p, new) > 0).all()
    assert signed_volumes(p, new).sum() == pytest.approx(signed_volumes(p, cells).sum())
    assert scores(p, new, RATIO).min() > s.min()
    assert np.allclose(new_s, scores(p, new, RATIO))


def test_flip_rejected_when_union_not_convex():
    # The apex-apex segment misses the shared face: a 2-3 flip would overlap.
    p = np.array(
        [[1, 0, 0], [-0.5, 0.87, 0], [-0.5, -0.87, 0], [2, 0, 0.3], [2, 0, -0.3]]
    )
    cells = np.array([[0, 1, 2, 3], [0, 2, 1, 4]])
    cells = np.where(
        signed_volumes(p, cells)[:, None] < 0, cells[:, [1, 0, 2, 3]], cells
    )
    s = scores(p, cells, RATIO)
    new, new_s, count = flipped(p, cells, s, np.ones(2, dtype=bool), ratio=RATIO, max_ring=5)
    assert count == 0 and np.array_equal(new, cells) and np.array_equal(new_s, s)


@pytest.mark.parametrize("domain, h", [(CUBE, 0.25), (BOX4, 0.3)], ids=["cube", "box4"])
def test_flat_frames_stay_in_every_face(domain, h):
    """A boundary vertex of a box moves only within all the faces through it."""
    mesh = raw(domain, h)
    p, d = mesh.points, mesh.dim
    bf = boundary_facets(mesh.cells)
    mask, frames = flat_frames(p, mesh.cells, np.unique(bf))
    on = (np.abs(p) < 1e-12) | (np.abs(p - 1) < 1e-12)  # (n, d): the faces through each point
    k = on.sum(axis=1)
    assert mask[k == 1].all() and mask[(k >= 2) & (k < d)].any()
    assert not mask[k == d].any()  # corners stay
    for v in np.flatnonzero(mask):
        U = frames[v][: d - k[v]]
        assert np.allclose(U @ U.T, np.eye(d - k[v]), atol=1e-9)
        assert np.abs(frames[v][d - k[v]:]).max(initial=0) == 0
        assert np.abs(U[:, on[v]]).max() < 1e-9  # the fixed coordinates stay fixed
    ball = raw(BALL3, 0.3)
    assert not flat_frames(ball.points, ball.cells, np.unique(ball.boundary_facets()))[0].any()


def test_csg_crease_stays_sharp():
    """The rims of a CSG cylinder are chains of mesh edges through the fixed crease points."""
    _, h, _, after = _run("csg-cylinder-h0.15-s0")
    k = after.info["n_fixed"]
    rim = after.points[:k]
    assert k > 2 * 0.8 * np.pi / h  # both rims sampled
    np.testing.assert_allclose(np.sqrt((rim[:, :2] ** 2).sum(axis=1)), 0.5, atol=1e-9)
    for z in (0.0, 1.0):
        ring = np.flatnonzero(np.abs(rim[:, 2] - z) < 1e-9)
        ring = ring[np.argsort(np.arctan2(rim[ring, 1], rim[ring, 0]))]
        pairs = {tuple(sorted(e)) for e in zip(ring.tolist(), np.roll(ring, 1).tolist())}
        assert pairs <= fixed_boundary_edges(after)
    assert quality.min_max_dihedral(after)[0].min() >= 20.0  # issue 4's sharp-shape floor



def test_csg_corner_where_an_edge_leaves_a_sphere():
    """The cube cut by a ball of radius 1.2: its edges end on the sphere at CSG corners.

    Without those corners (seed 1) a flat cell sat between a free vertex on the
    sphere and the last edge point before the missing corner: 6.6°.
    """
    domain, h = ndmesh.Box([0, 0, 0], [1, 1, 1]) & ndmesh.Ball([0, 0, 0], 1.2), 0.1
    mesh = ndmesh.generate(domain, h, seed=1)
    corner = np.array([1.0, 0.0, np.sqrt(0.44)])
    assert (np.abs(mesh.points[: mesh.info["n_fixed"]] - corner).max(axis=1) < 1e-12).any()
    assert quality.min_max_dihedral(mesh)[0].min() >= 20.0  # issue 4's sharp-shape floor


def test_vertices_hugging_a_crease_may_slide():
    """Boundary vertices a hair off a CSG crease are freed; on it or far from it they are not."""
    from ndmesh.constraints import hugging

    h = 0.2
    cut = ndmesh.Ball([0, 0, 0, 0], 1.0) & ndmesh.HalfSpace([0, 0, 0, 1], 0.3)
    r = np.sqrt(1 - np.array([0.3, 0.29, 0.25, 0.0]) ** 2)
    on_sphere = np.c_[r, np.zeros((4, 2)), [0.3, 0.29, 0.25, 0.0]]  # on the crease, 0.05 h, 0.25 h, far
    on_plane = np.array([[0.5, 0, 0, 0.3], [0.95, 0, 0, 0.3]])  # inside the crease circle: 0.43 h and a hair
    p = np.vstack([on_sphere, on_plane])
    assert np.abs(cut.distance(p)).max() < 1e-12
    size = lambda x: np.full(len(x), h)
    hug = hugging(p, np.ones(len(p), dtype=bool), cut, size)
    np.testing.assert_array_equal(hug, [False, True, False, False, False, True])
    assert not hugging(p, np.zeros(len(p), dtype=bool), cut, size).any()
    assert not hugging(p, np.ones(len(p), dtype=bool), BALL4, size).any()  # no crease


def test_crease_frames_point_along_the_rim():
    """A vertex on a CSG crease may move only along it, and Newton puts it back on it."""
    from ndmesh.constraints import crease_frames
    from ndmesh.geometry.creases import onto

    a = np.linspace(0, 2 * np.pi, 7)[:-1]
    rim = np.c_[0.5 * np.cos(a), 0.5 * np.sin(a), np.zeros(6)]
    side = rim + [0, 0, 0.5]
    p = np.vstack([rim, side])
    mask, frames = crease_frames(p, np.arange(12), CSG_CYLINDER, lambda x: np.full(len(x), 0.1))
    assert mask[:6].all() and not mask[6:].any()
    tangent = np.c_[-np.sin(a), np.cos(a), np.zeros(6)]
    np.testing.assert_allclose(np.abs((frames[:6, 0] * tangent).sum(axis=1)), 1.0, atol=1e-9)
    assert np.abs(frames[:6, 1:]).max() == 0
    moved, ok = onto(rim + 0.02 * frames[:6, 0] + [0.01, 0, 0.005], CSG_CYLINDER.crease_parts, 1e-12)
    assert ok.all()
    np.testing.assert_allclose(np.sqrt((moved[:, :2] ** 2).sum(axis=1)), 0.5, atol=1e-12)
    np.testing.assert_allclose(moved[:, 2], 0.0, atol=1e-12)
    blend = CSG_CYLINDER.a.smooth_intersection(CSG_CYLINDER.b, 0.1)
    assert not crease_frames(p, np.arange(12), blend, lambda x: np.full(len(x), 0.1))[0].any()


@pytest.mark.parametrize("depth", [1, 2])
def test_the_crease_of_a_csg_operand_slides_too(depth):
    """A CSG cylinder's rim where the cylinder is an operand (of unions with balls far
    away, ``depth`` levels below the top): its samples are a feature that slides, and
    its vertices move along it."""
    from ndmesh.constraints import crease_frames

    domain = CSG_CYLINDER
    for k in range(depth):
        domain = domain | ndmesh.Ball([3 + 2 * k, 0, 0], 0.5)
    def size(x):
        return np.full(len(x), 0.2)

    rims = [f for f in domain.features(0.2) if f.project is not None]
    assert [f.dim for f in rims] == [1]
    x = rims[0].points
    assert len(x) >= 20
    np.testing.assert_allclose(np.sqrt((x[:, :2] ** 2).sum(axis=1)), 0.5, atol=1e-9)
    moved = rims[0].project(x + [0.01, -0.01, 0.005])
    np.testing.assert_allclose(np.sqrt((moved[:, :2] ** 2).sum(axis=1)), 0.5, atol=1e-9)
    np.testing.assert_allclose(np.minimum(np.abs(moved[:, 2]), np.abs(moved[:, 2] - 1)), 0.0, atol=1e-9)
    mask, frames = crease_frames(x, np.arange(len(x)), domain, size)
    assert mask.all()
    tangent = np.c_[-x[:, 1], x[:, 0], np.zeros(len(x))] / 0.5
    np.testing.assert_allclose(np.abs((frames[:, 0] * tangent).sum(axis=1)), 1.0, atol=1e-6)


def test_volume_cost_is_the_growth_of_the_error_magnitude():
    from ndmesh.improve.slivers.relaxation import volume_error
    from ndmesh.improve.slivers.smoothing import spent_error, volume_cost

    rng = np.random.default_rng(0)
    error, change = rng.normal(size=200), rng.normal(size=200)
    cost = np.array([volume_cost(c, e) for c, e in zip(change, error)])
    np.testing.assert_allclose(cost, np.abs(error + change) - np.abs(error), atol=1e-15)
    np.testing.assert_array_equal(volume_cost(change, 0.0), np.abs(change))  # exact volume
    np.testing.assert_array_equal(volume_cost(change, -np.inf), -change)  # only the sign known
    assert spent_error(-0.5, -0.2) == -0.3 and spent_error(0.5, -0.7) == 0.0
    # The estimate behind it: a ball's chordal mesh misses volume, about what it misses.
    mesh = raw(BALL3, 0.3)
    missing = mesh.volumes().sum() - ball_volume(3)
    assert volume_error(mesh.points, mesh.cells, BALL3) == pytest.approx(missing, rel=0.1)


def test_restoring_slides_win_back_volume_on_the_surface():
    from ndmesh.improve.slivers.relaxation import restored, volume_error

    mesh = raw(BALL3, 0.3)
    p, t = mesh.points, mesh.cells
    s = scores(p, t, RATIO)
    slide = np.unique(boundary_facets(t))
    debt = 2e-3  # a mesh of a ball holds too little: sliding must add this much
    kw = {"domain": BALL3, "size": lambda x: np.full(len(x), 0.3), "ratio": RATIO, "floor": s.min()}
    q, moved, spent = restored(
        p, t, slide, rng=np.random.default_rng(0), error=volume_error(p, t, BALL3), debt=debt, **kw
    )
    gain = signed_volumes(q, t).sum() - signed_volumes(p, t).sum()
    assert len(moved) > 0 and gain > 0.5 * debt and gain == pytest.approx(-spent, rel=1e-9)
    assert np.abs(BALL3.distance(q[slide])).max() < 1e-9
    assert scores(q, t, RATIO).min() >= s.min() and (signed_volumes(q, t) > 0).all()


def _cap_of_fixed_points(angle):
    """Four fixed points on the unit sphere round the pole, their flat cell and the cells
    from the centre to its two lower facets: ``(points, cells)``, the flat cell first."""
    from ndmesh.simplices import oriented

    polar = angle * np.array([1.0, 0.6, 1.0, 0.6])
    around = np.radians([0, 95, 180, 265])
    p = np.column_stack([np.sin(polar) * np.cos(around), np.sin(polar) * np.sin(around), np.cos(polar)])
    p = np.vstack([p, [0.0, 0.0, 0.0]])
    lower = []
    for i in range(4):  # the facet opposite vertex i is lower when vertex i is above its plane
        f = [j for j in range(4) if j != i]
        n = np.cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]])
        if np.sign(n @ (p[i] - p[f[0]])) == np.sign(n @ (p[4] - p[f[0]])) * -1:
            lower.append([4, *f])
    return p, oriented(p, np.array([[0, 1, 2, 3], *lower]))


@pytest.mark.parametrize("angle", [0.08, 0.12, 0.2])
def test_a_flat_cell_of_four_fixed_points_on_a_smooth_surface_is_peeled(angle):
    """Scans: flat cells whose four vertices are all fixed noise corners (bunny seed 0: every
    cell under 15° had 3-4 fixed vertices, all on the surface) were never peeled, since the
    edge peeling hides had to hold a free vertex. It may join two fixed points that no
    sharp curve runs between; then the cell goes and every fixed point keeps a cell."""
    from ndmesh.improve.slivers.surface import feature_chords, peeled
    from ndmesh.simplices import boundary_facets, cell_neighbors

    ball = ndmesh.Ball([0, 0, 0], 1.0)
    p, cells = _cap_of_fixed_points(angle)
    assert len(cells) == 3 and (cell_neighbors(cells)[0] < 0).sum() == 2
    pinned = np.array([True] * 4 + [False])
    assert quality.min_max_dihedral(p, cells[:1])[0][0] < 10
    size = lambda x: np.full(len(x), 0.3)  # noqa: E731
    kw = dict(smooth=np.zeros(5, dtype=bool), domain=ball, pinned=pinned)
    bad = np.array([True, False, False])
    assert peeled(p, cells, bad, **kw).all()  # no chord test: kept, as before
    keep = peeled(p, cells, bad, chord=feature_chords(ball, 0.3, size), **kw)
    assert keep.tolist() == [False, True, True]
    assert set(np.unique(cells[keep]).tolist()) >= {0, 1, 2, 3}
    assert len(boundary_facets(cells[keep])) == 6
    # along a sharp curve the hidden edge is a feature: the cell stays
    assert peeled(p, cells, bad, chord=lambda x, i, j: np.ones(len(i), dtype=bool), **kw).all()
    # so is an edge between two samples of a CSG crease
    crease = np.array([True] * 4 + [False])
    assert peeled(p, cells, bad, chord=feature_chords(ball, 0.3, size, crease=crease), **kw).all()
