"""Properties of the DistMesh engine: validity, fidelity, convergence, determinism."""

from math import gamma, pi
from pathlib import Path

import numpy as np
import pytest

import ndmesh
from ndmesh.constraints import NOTCH
from ndmesh.distmesh import final as finish
from ndmesh.distmesh.loop import l0mult
from ndmesh.errors import ConvergenceWarning, GeometryError, NdmeshError, SizeError
from ndmesh.settings import Settings
from stages import inverting_stage
from ndmesh.simplices import boundary_facets, open_ridges, signed_volumes


def ball_volume(d, r=1.0):
    return pi ** (d / 2) / gamma(d / 2 + 1) * r**d


def mesh_of(d, h, **kw):
    kw.setdefault("slivers", False)
    return ndmesh.generate(ndmesh.Ball(np.zeros(d), 1.0), h, **kw)


def closed_manifold(cells):
    """Every ridge of the boundary is shared by exactly two boundary facets."""
    return len(open_ridges(cells)) == 0


CASES = [(2, 0.15), (3, 0.25), (4, 0.45)]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: f"{c[0]}d-h{c[1]}")
def ball_mesh(request):
    d, h = request.param
    return d, h, mesh_of(d, h)


def test_cells_positive(ball_mesh):
    _, _, m = ball_mesh
    assert len(m.cells) > 0
    assert (m.volumes() > 0).all()


def test_vertices_inside_and_boundary_on_surface(ball_mesh):
    d, h, m = ball_mesh
    dist = ndmesh.Ball(np.zeros(d), 1.0)(m.points)
    assert dist.max() <= Settings.for_dim(d).geps * h
    bv = np.unique(m.boundary_facets())
    assert np.abs(dist[bv]).max() <= 1e-6 * h


def test_boundary_closed_manifold(ball_mesh):
    assert closed_manifold(ball_mesh[2].cells)


def test_no_unused_points(ball_mesh):
    m = ball_mesh[2]
    assert np.array_equal(np.unique(m.cells), np.arange(len(m.points)))


def test_info_records_the_run(ball_mesh):
    m = ball_mesh[2]
    info = m.info
    assert info["iterations"] >= 1 and info["retriangulations"] >= 1
    assert len(info["history"]) == info["iterations"]
    assert {"lattice", "delaunay", "forces", "projection", "total"} <= set(info["timings"])


@pytest.mark.parametrize("d,hs", [(2, [0.2, 0.1, 0.05]), (3, [0.4, 0.28, 0.2]), (4, [0.6, 0.45])])
def test_volume_converges(d, hs):
    errs = [abs(mesh_of(d, h).volumes().sum() - ball_volume(d)) for h in hs]
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    if len(hs) >= 3:  # the polygonal boundary gives an O(h^2) volume error
        rate = np.polyfit(np.log(hs), np.log(errs), 1)[0]
        assert rate > 1.5, rate


@pytest.mark.parametrize("d,hs", [(2, [0.2, 0.1, 0.05]), (3, [0.4, 0.3, 0.2])])
def test_vertex_count_scales_like_h_to_minus_d(d, hs):
    counts = [len(mesh_of(d, h).points) for h in hs]
    slope = np.polyfit(np.log(hs), np.log(counts), 1)[0]
    # Boundary points make coarse meshes denser than h^-d; allow a little slack.
    assert -d - 0.4 < slope < -d + 0.4, slope


def test_ball_3d_quality_before_slivers():
    from ndmesh.quality import radius_ratio

    m = mesh_of(3, 0.1)
    assert radius_ratio(m.points, m.cells).mean() >= 0.88
    assert abs(m.volumes().sum() / ball_volume(3) - 1) <= 0.01


def test_disk_converges_with_good_angles():
    from ndmesh.quality import dihedral_angles

    m = mesh_of(2, 0.1)
    assert m.info["converged"]
    assert dihedral_angles(m.points, m.cells).min() > 25


def test_same_seed_same_mesh_and_seeds_differ():
    a, b = mesh_of(3, 0.35, seed=3), mesh_of(3, 0.35, seed=3)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)
    c = mesh_of(3, 0.35, seed=4)
    assert a.points.shape != c.points.shape or not np.array_equal(a.points, c.points)
    g = mesh_of(3, 0.35, seed=np.random.default_rng(3))
    assert np.array_equal(a.points, g.points)


def test_box_corners_are_mesh_vertices():
    box = ndmesh.Box([0, 0], [2, 1])
    m = ndmesh.generate(box, 0.2)
    for c in box.corners():
        assert np.min(np.linalg.norm(m.points - c, axis=1)) < 1e-12
    assert m.volumes().sum() == pytest.approx(2.0, rel=1e-9)


def test_fixed_points_kept():
    fix = np.array([[0.1, 0.2], [-0.3, 0.0]])
    m = ndmesh.generate(ndmesh.Ball([0, 0], 1), 0.2, fixed_points=fix)
    for f in fix:
        assert np.min(np.linalg.norm(m.points - f, axis=1)) == 0.0


def test_graded_size_function():
    def h(p):
        return 0.05 + 0.3 * np.abs(p[:, 0])

    m = ndmesh.generate(ndmesh.Box([-1, -1], [1, 1]), h)
    e = m.edges()
    mid = m.points[e].mean(axis=1)
    length = np.linalg.norm(m.points[e[:, 0]] - m.points[e[:, 1]], axis=1)
    near, far = np.abs(mid[:, 0]) < 0.2, np.abs(mid[:, 0]) > 0.7
    assert length[far].mean() > 3 * length[near].mean()
    assert (m.volumes() > 0).all()


def test_callback_sees_progress_and_can_stop():
    seen = []

    def cb(state):
        seen.append(state)
        return state.iteration == 5

    m = mesh_of(2, 0.2, callback=cb)
    assert [s.iteration for s in seen] == [1, 2, 3, 4, 5]
    assert m.info["iterations"] == 5 and seen[-1].max_iter >= 5


@pytest.mark.parametrize("d, slivers", [(2, True), (3, True), (3, False)])
def test_stage_callback_names_every_stage_in_order(d, slivers):
    seen, iterations = [], []

    def on_iteration(state):
        iterations.append((len(seen), state.iteration))

    mesh_of(d, 0.4, slivers=slivers, callback=on_iteration, stage_callback=seen.append)
    stages = Settings.for_dim(d).stages if slivers else ()
    assert seen == ["lattice", "loop", "final", *stages, "checks", "groups"]
    # the iterations happen inside the loop stage: after "loop", before "final"
    assert iterations and {k for k, _ in iterations} == {seen.index("loop") + 1}


def test_stage_callback_must_be_callable():
    with pytest.raises(NdmeshError, match="stage_callback"):
        mesh_of(2, 0.4, stage_callback="slivers")


def test_budget_is_a_warning():
    with pytest.warns(ConvergenceWarning):
        m = mesh_of(2, 0.1, max_iter=3)
    assert not m.info["converged"] and (m.volumes() > 0).all()


def test_l0mult_constants():
    assert [l0mult(d) for d in (2, 3, 4)] == pytest.approx([1.2, 1.1, 1.05])


class _Bad(ndmesh.Ball):
    def __init__(self, kind):
        super().__init__([0, 0], 1)
        self.kind = kind

    def distance(self, p):
        d = super().distance(p)
        return np.full(len(p), np.nan) if self.kind == "nan" else d[:-1]


@pytest.mark.parametrize(
    "call, err, words",
    [
        (lambda: ndmesh.generate(_Bad("nan"), 0.1), GeometryError, "NaN"),
        (lambda: ndmesh.generate(_Bad("shape"), 0.1), GeometryError, "shape"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0], 1), 0.0), SizeError, "positive"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0], 1), float("nan")), SizeError, "finite"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0], 1), lambda p: -p[:, 0] ** 2), SizeError, "positive"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0], 1), 0.1, fixed_points=[[3.0, 0]]), GeometryError, "outside"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0], 1), 0.1, fixed_points=[[0, 0, 0]]), GeometryError, "shape"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0, 0], 1), 1e-4), SizeError, "max_points"),
        (lambda: ndmesh.generate(lambda p: p, 0.1), GeometryError, "Geometry"),
        (lambda: ndmesh.generate(ndmesh.Ball([0, 0], 1), 0.1, max_iter=0), NdmeshError, "max_iter"),
    ],
)
def test_bad_input(call, err, words):
    with pytest.raises(err, match=words) as info:
        call()
    assert isinstance(info.value, ValueError)


def test_empty_domain():
    class Nowhere(ndmesh.Ball):
        def distance(self, p):
            return np.ones(len(p))

    with pytest.raises(GeometryError, match="empty"):
        ndmesh.generate(Nowhere([0, 0], 1), 0.1)


def test_final_projection_never_leaves_a_cell_outside():
    # A tet on a concave part of the surface: three vertices on the hole's
    # sphere and a fourth just above them, whose centroid is inside the shell.
    # Projecting that fourth vertex puts the whole tet inside the hole, so the
    # final triangulation must drop it rather than keep a cell outside.
    shell = ndmesh.Ball([0, 0, 0], 1.0) - ndmesh.Ball([0, 0, 0], 0.5)
    ang = np.radians([0, 120, 240])
    cap = np.c_[0.06 * np.cos(ang), 0.06 * np.sin(ang), np.full(3, 0.5)]
    cap *= 0.5 / np.linalg.norm(cap, axis=1)[:, None]
    p = np.vstack([cap, [0, 0, 0.56]])
    assert shell(p.mean(axis=0, keepdims=True))[0] < 0  # inside before projection
    h = 0.1
    points, cells, _ = finish.finished(shell, p, np.zeros((0, 4), int), np.zeros(0, int), 1e-3 * h, h)
    assert len(cells) == 0 or (shell(points[cells].mean(axis=1)) < 0).all()


def test_final_triangulation_gives_an_unresolved_hole_surface_points():
    """The loop's points around a hole of radius 0.6 h, none on it (4-D box minus
    ball, h=0.5; regression data): cells across the hole are dropped, exposing
    vertices 1 h deep whose projection inverted 52 cells. Surface points added
    where they are exposed give a valid mesh with its boundary on the surface."""
    data = np.load(Path(__file__).parent / "data" / "unresolved_hole_4d.npz")
    domain = ndmesh.Box([-1] * 4, [1] * 4) - ndmesh.Ball([0] * 4, 0.3)
    nfix, h = int(data["nfix"]), float(data["h0"])
    labels = np.zeros(nfix, dtype=np.int64)
    p, t, kept = finish.finished(domain, data["points"], data["cells"], labels, float(data["geps"]), h)
    assert (signed_volumes(p, t) > 0).all()
    assert (domain(p[t].mean(axis=1)) < 0).all()
    assert np.abs(domain(p[np.unique(boundary_facets(t))])).max() <= 1e-9 * h
    assert np.array_equal(p[:nfix], data["points"][:nfix]) and len(kept) == nfix
    hole = np.abs(np.linalg.norm(p, axis=1) - 0.3) < 1e-9
    assert hole.sum() > (np.abs(np.linalg.norm(data["points"], axis=1) - 0.3) < 1e-9).sum()


def test_final_triangulation_removes_vertices_stuck_inside_a_union():
    """The 4-D L-block of three overlapping boxes (st-lblock seed 1, the points after one
    ODT round; regression data): cells across the re-entrant 2-face are dropped and
    expose free vertices; Newton's steps take them onto an operand's face inside the
    union, 0.1·h deep, and the surface points added there did the same. Both went into
    the mesh as boundary vertices 0.1·h off the surface."""
    from benchmarks import families

    domain, _, _ = families.family("st-lblock")[1](np.random.default_rng(1))
    data = np.load(Path(__file__).parent / "data" / "stuck_lblock_4d.npz")
    labels = data["labels"].astype(np.int64)
    h = float(data["h0"])
    p, t, kept = finish.finished(domain, data["points"], data["cells"].astype(np.int64), labels,
                                 float(data["geps"]), h)
    assert (signed_volumes(p, t) > 0).all() and len(open_ridges(t)) == 0
    assert np.abs(domain(p[np.unique(boundary_facets(t))])).max() <= 1e-9 * h
    assert np.array_equal(p[:len(labels)], data["points"][:len(labels)]) and len(kept) == len(labels)


@pytest.mark.parametrize("d, h", [(3, 0.2), (4, 0.3), (4, 0.25)])
def test_box_filled_to_its_edges(d, h):
    """No notch along a sharp edge: flat cells between two faces are kept (4-D lost them)."""
    box = ndmesh.Box(np.zeros(d), np.ones(d))
    mesh = ndmesh.generate(box, h, slivers=False)
    X = mesh.points[boundary_facets(mesh.cells)]  # (b, d, d)
    in_face = ((np.abs(X) < 1e-12) | (np.abs(X - 1) < 1e-12)).all(axis=1).any(axis=1)
    assert in_face.all()
    assert mesh.volumes().sum() == pytest.approx(1.0, rel=1e-12)


def test_points_a_hair_off_a_box_feature_go_onto_it():
    """On a face, 0.03·h from a 2-face of the 4-D box (or an edge of the cube):
    onto the feature, exactly; 0.3·h off, in the middle of a face, on a
    sphere, or where the feature is a point already there: unmoved."""
    h = 0.3
    box4 = ndmesh.Box([-1] * 4, [1] * 4)
    p = np.array([
        [1 - 0.03 * h, -0.5, 0.1, -1.0],  # face w = -1, a hair off x = 1
        [1 - 0.3 * h, -0.5, 0.1, -1.0],  # ... far enough off it
        [0.2, -0.5, 0.1, -1.0],  # middle of the face
    ])
    q, moved = finish.onto_features(box4, p.copy(), np.ones(3, dtype=bool), h)
    assert moved.tolist() == [True, False, False]
    assert np.array_equal(q[0], [1.0, -0.5, 0.1, -1.0]) and np.array_equal(q[1:], p[1:])
    cube = ndmesh.Box([0, 0, 0], [1, 1, 1])
    q, moved = finish.onto_features(cube, np.array([[0.5, 0.02 * h, 1.0]]), np.ones(1, bool), h)
    assert moved.all() and np.abs(q - [0.5, 0.0, 1.0]).max() <= 1e-12
    square = ndmesh.Box([0, 0], [1, 1])  # onto the corner, a point already there: no
    q, moved = finish.onto_features(square, np.array([[0.0, 0.0], [0.02 * h, 0.0]]), np.array([False, True]), h)
    assert not moved.any()
    ball = ndmesh.Ball([0, 0, 0], 1.0)
    x = np.random.default_rng(0).normal(size=(50, 3))
    x /= np.linalg.norm(x, axis=1)[:, None]
    q, moved = finish.onto_features(ball, x.copy(), np.ones(50, bool), h)
    assert not moved.any() and np.array_equal(q, x)


def test_4d_box_boundary_closed_where_a_point_hugged_a_2_face():
    """4-D box minus ball r=0.5, h=0.3, seed 3: a point on the face w = -1 lay
    0.03·h off the 2-face x = 1, w = -1; the final Delaunay's flat cells
    between them were dropped and four boundary facets met on a ridge."""
    domain = ndmesh.Box([-1] * 4, [1] * 4) - ndmesh.Ball([0, 0, 0, 0], 0.5)
    mesh = ndmesh.generate(domain, 0.3, seed=3, slivers=False)
    assert closed_manifold(mesh.cells)
    assert (mesh.volumes() > 0).all()


@pytest.mark.parametrize("slivers", [False, True])
def test_4d_union_boundary_closed_across_its_concave_crease(slivers):
    """Two overlapping 4-D balls, h=0.25, seed 0: well-shaped cells across the
    concave crease whose vertices are all on the boundary have their centroids
    a hair inside or outside; dropping them pinched the boundary (four facets
    on a ridge: 1 in the raw mesh, 3 after the ODT rounds). In the raw mesh
    none is more than NOTCH·h outside (sliver removal's moves along the crease
    may take one further: 0.036·h before this change, seed 1)."""
    e = np.array([0.5, 0, 0, 0])
    union = ndmesh.Ball(-e, 0.8) | ndmesh.Ball(e, 0.8)
    mesh = ndmesh.generate(union, 0.25, seed=0, slivers=slivers)
    assert closed_manifold(mesh.cells)
    assert (mesh.volumes() > 0).all()
    if not slivers:
        assert union(mesh.points[mesh.cells].mean(axis=1)).max() < NOTCH * 0.25


def test_generate_refuses_an_invalid_result(monkeypatch):
    from ndmesh.improve import STAGES

    monkeypatch.setitem(STAGES, "invert", inverting_stage)
    settings = Settings.for_dim(2).replace(stages=("polish2d", "invert"))
    with pytest.raises(ndmesh.InvalidMeshError, match="oriented") as err:
        ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.3, settings=settings)
    assert isinstance(err.value, ndmesh.NdmeshError)
    assert err.value.checks.oriented.count == 1


def test_generate_returns_an_invalid_result_flagged_when_not_strict(monkeypatch):
    from ndmesh.improve import STAGES

    monkeypatch.setitem(STAGES, "invert", inverting_stage)
    settings = Settings.for_dim(3).replace(stages=("invert",))
    with pytest.warns(ndmesh.InvalidMeshWarning, match="oriented"):
        mesh = ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.4, settings=settings, strict=False)
    assert mesh.info["valid"] is False
    assert mesh.info["checks"]["oriented"]["count"] == 1
    assert mesh.info["checks"]["closed"]["ok"]


@pytest.mark.parametrize("domain, h", [
    (ndmesh.Box([0, 0], [1, 1]) - ndmesh.Ball([0.5, 0.5], 0.2), 0.1),
    (ndmesh.Ball([0, 0, 0], 1.0), 0.3),
    (ndmesh.Ball([0, 0, 0, 0], 1.0), 0.5),
])
def test_every_mesh_carries_its_checks(domain, h):
    mesh = ndmesh.generate(domain, h)
    assert mesh.info["valid"] is True
    assert set(mesh.info["checks"]) >= {"valid", "oriented", "closed", "inside", "on_surface"}
    assert all(mesh.info["checks"][k]["ok"] for k in ("oriented", "closed", "inside", "on_surface"))


def test_an_empty_result_is_an_error():
    far = ndmesh.Implicit(lambda p: np.full(len(p), 1.0), [[0, 0], [1, 1]])
    with pytest.raises(ndmesh.NdmeshError):
        ndmesh.generate(far, 0.2)


def test_the_seed_reaches_sliver_removal(monkeypatch):
    import ndmesh.improve.slivers as stage_module

    seen = []
    real = stage_module._removed

    def spy(*args, **kwargs):
        seen.append(kwargs["seed"])
        return real(*args, **kwargs)

    monkeypatch.setattr(stage_module, "_removed", spy)
    ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.4, seed=7)
    assert seen == [7]


def test_time_limit_covers_the_stages():
    with pytest.warns(ConvergenceWarning) as record:
        mesh = ndmesh.generate(ndmesh.Ball([0, 0, 0, 0], 1.0), 0.4, time_limit=1e-9)
    assert any("stages were cut short" in str(w.message) for w in record)
    assert mesh.info["iterations"] == 1
    assert mesh.info["odt"]["rounds_done"] == 0
    assert mesh.info["slivers"]["out_of_time"] and mesh.info["slivers"]["passes"] == 0
    assert mesh.info["valid"]


def test_import_ndmesh_leaves_the_heavy_parts_for_later():
    import subprocess
    import sys

    code = ("import sys, ndmesh; heavy = [m for m in ('scipy.spatial', 'scipy.ndimage', "
            "'ndmesh.pipeline', 'ndmesh.geometry.surface', 'meshio') if m in sys.modules]; "
            "print(heavy); ndmesh.Surface; ndmesh.Grid; print('scipy.spatial' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[]", "True"]


@pytest.mark.parametrize("h", [0.15, 0.12])
def test_cusp_edges_of_an_implicit_give_a_valid_mesh(h):
    """On an astroid prism the gradient of f vanishes along four cusp edges; Newton's steps
    stalled 1.7e-3·h off the surface there and the gate refused the mesh."""
    f = lambda p: np.maximum(np.abs(p[:, 0]) ** (2 / 3) + np.abs(p[:, 1]) ** (2 / 3) - 1,
                             np.abs(p[:, 2]) - 0.5)
    prism = ndmesh.Implicit(f, [[-1.05, -1.05, -0.55], [1.05, 1.05, 0.55]])
    mesh = ndmesh.generate(prism, h)
    assert mesh.info["valid"]
    bnd = np.unique(mesh.boundary_facets())
    assert np.abs(prism(mesh.points[bnd])).max() <= 1e-3 * h


def test_a_thin_slab_has_no_crack_inside():
    """Four co-planar feature points across a rotated slab 1.08·h thick: Qhull filled the
    quad with a zero-volume cell 0.5·h deep, which was dropped, and its four facets passed
    for boundary (4 ridges in 4 boundary facets; the gate refused the mesh)."""
    from benchmarks import families

    _, make = families.family("slab")
    slab, h, facts = make(np.random.default_rng(0), None)
    assert "1.08·h thick" in facts["member"]
    mesh = ndmesh.generate(slab, h)
    assert mesh.info["valid"] and len(open_ridges(mesh.cells)) == 0
