"""Surface geometry: reading, checking, orientation, exact distance, features, meshing."""

import os

import meshio
import numpy as np
import pytest
from extras import needs
from surface_shapes import cube, icosphere, torus

import ndmesh
from ndmesh.errors import GeometryError, MeshIOError, NdmeshError, SizeError
from ndmesh.geometry.surface.distance import closest_on_triangles
from ndmesh.geometry.surface.topology import winding_numbers
from ndmesh.sizing import gradient_limited, surface_size



def nut_file():
    """pyvista's example nut.ply (the viz extra)."""
    pv = needs("pyvista")
    return os.path.join(os.path.dirname(pv.examples.__file__), "nut.ply")


def brute_distance(points, vertices, faces):
    """Exact signed distance by checking every triangle, sign by winding number."""
    t = vertices[faces]
    n, m = len(points), len(faces)
    p = np.repeat(points, m, axis=0)
    q, _ = closest_on_triangles(p, *(np.tile(t[:, k], (n, 1)) for k in range(3)))
    d = np.linalg.norm(p - q, axis=1).reshape(n, m).min(axis=1)
    inside = winding_numbers(points, vertices, faces) > 0.5
    return np.where(inside, -d, d)


@pytest.fixture(scope="module")
def sphere():
    return ndmesh.Surface(*icosphere(3))


@pytest.fixture(scope="module")
def box():
    return ndmesh.Surface(*cube(4))


# -- point-triangle distance --------------------------------------------------------
def test_closest_point_on_triangle_beats_every_sample_of_the_triangle():
    rng = np.random.default_rng(1)
    n = 400
    a, b, c = (rng.normal(size=(n, 3)) for _ in range(3))
    p = 2 * rng.normal(size=(n, 3))
    q, region = closest_on_triangles(p, a, b, c)
    # q lies on the triangle: barycentric weights in [0, 1] that reproduce it.
    frame = np.stack([b - a, c - a, np.cross(b - a, c - a)], axis=2)
    w = np.linalg.solve(frame, (q - a)[..., None])[..., 0]
    assert np.all(w[:, :2] >= -1e-9) and np.all(w[:, :2].sum(axis=1) <= 1 + 1e-9)
    assert np.abs(w[:, 2]).max() < 1e-9
    s = np.linspace(0, 1, 41)
    u, v = np.meshgrid(s, s)
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    samples = a[:, None] + u[None, :, None] * (b - a)[:, None] + v[None, :, None] * (c - a)[:, None]
    best = np.linalg.norm(samples - p[:, None], axis=2).min(axis=1)
    assert np.all(np.linalg.norm(p - q, axis=1) <= best + 1e-12)
    assert set(np.unique(region)) == set(range(7))  # every Voronoi region is met


# -- distance, gradient, projection ----------------------------------------------------
def test_distance_is_exact_near_and_close_far(sphere):
    rng = np.random.default_rng(2)
    near = rng.normal(size=(300, 3))
    near = near / np.linalg.norm(near, axis=1)[:, None] * rng.uniform(0.97, 1.03, (300, 1))
    far = rng.uniform(-1.2, 1.2, (300, 3))
    v, f = sphere.vertices, sphere.faces
    d_near, d_far = sphere.distance(near), sphere.distance(far)
    ref_near, ref_far = brute_distance(near, v, f), brute_distance(far, v, f)
    exact = np.abs(ref_near) < 0.6 * sphere.spacing  # the band with exact distances
    assert exact.sum() > 150
    assert np.abs(d_near - ref_near)[exact].max() < 1e-12
    assert np.abs(d_far - ref_far).max() < 0.5 * sphere.spacing
    clear = np.abs(ref_far) > 1e-9
    assert np.array_equal(d_far[clear] < 0, ref_far[clear] < 0)


def test_gradient_is_the_unit_normal_near_the_surface(sphere):
    rng = np.random.default_rng(3)
    p = rng.normal(size=(200, 3))
    p = p / np.linalg.norm(p, axis=1)[:, None] * rng.uniform(0.98, 1.02, (200, 1))
    g = sphere.gradient(p)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)
    eps = 1e-6
    fd = np.column_stack([
        (sphere.distance(p + eps * e) - sphere.distance(p - eps * e)) / (2 * eps) for e in np.eye(3)
    ])
    assert np.abs(g - fd).max() < 1e-4


def test_newton_and_exact_projection_land_on_the_triangles(sphere):
    rng = np.random.default_rng(4)
    p = rng.normal(size=(300, 3))
    p = p / np.linalg.norm(p, axis=1)[:, None] * rng.uniform(0.9, 1.1, (300, 1))
    for q in (sphere.project(p), ndmesh.Geometry.project(sphere, p, steps=2)):
        assert np.abs(brute_distance(q, sphere.vertices, sphere.faces)).max() < 1e-12
    q, face = sphere.closest_points(p)
    assert np.allclose(np.abs(brute_distance(p, sphere.vertices, sphere.faces)),
                       np.linalg.norm(p - q, axis=1), atol=1e-12)
    assert face.shape == (300,)


def test_csg_with_a_primitive(box):
    hollow = box - ndmesh.Ball([0.5, 0.5, 0.5], 0.3)
    d = hollow(np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.1], [1.5, 0.5, 0.5]]))
    assert d[0] > 0 and d[1] < 0 and d[2] > 0
    assert np.isclose(d[1], -0.1)


# -- orientation and nesting ------------------------------------------------------------
def test_inside_out_and_mixed_orientation_are_fixed():
    v, f = icosphere(2)
    ref = ndmesh.Surface(v, f).volume
    assert ref > 0
    flipped = ndmesh.Surface(v, f[:, ::-1])
    assert np.isclose(flipped.volume, ref)
    mixed = f.copy()
    mixed[::3] = mixed[::3, ::-1]
    s = ndmesh.Surface(v, mixed)
    assert np.isclose(s.volume, ref)
    assert s(np.zeros((1, 3)))[0] < 0


def test_a_nested_shell_is_a_cavity():
    v1, f1 = icosphere(2)
    v2, f2 = icosphere(2, radius=0.5)
    s = ndmesh.Surface(np.vstack([v1, v2]), np.vstack([f1, f2 + len(v1)]))
    assert s.n_shells == 2
    outer, inner = ndmesh.Surface(v1, f1).volume, ndmesh.Surface(v2, f2).volume
    assert np.isclose(s.volume, outer - inner)
    d = s(np.array([[0, 0, 0], [0.75, 0, 0]], dtype=float))
    assert d[0] > 0 and d[1] < 0


def test_input_arrays_are_not_changed():
    v, f = icosphere(1)
    v0, f0 = v.copy(), f[:, ::-1].copy()
    fr = f0.copy()
    ndmesh.Surface(v, fr)
    assert np.array_equal(v, v0) and np.array_equal(fr, f0)


# -- bad input ------------------------------------------------------------------------
def test_open_surface_is_refused_with_count_and_location():
    v, f = icosphere(2)
    with pytest.raises(GeometryError, match=r"open: 3 boundary edges in 1 hole .*around \(.*"
                       r"repair=True"):
        ndmesh.Surface(v, f[1:])


def test_tetrahedra_sharing_an_edge_bound_their_union():
    # Two tetrahedra sharing one edge: that edge has four faces, but every
    # edge is traversed once in each direction, so the two bound a solid.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0], [0, 0, -1]], float)
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    other = np.array([[0, 4, 1], [0, 1, 5], [0, 5, 4], [1, 4, 5]])
    s = ndmesh.Surface(v, np.vstack([tet, other]))
    assert s.report["non_manifold_edges"] == 1 and s.report["sign"] == "winding number"
    d = s(np.array([[0.2, 0.2, 0.2], [0.2, -0.2, -0.2], [0.2, 0.2, -0.2]]))
    assert d[0] < 0 and d[1] < 0 and d[2] > 0
    assert np.isclose(s.volume, 2 / 6)


def test_a_flap_on_a_closed_surface_is_refused():
    v, f = icosphere(1)
    e = f[0, :2]  # one more face on an edge: three faces, not balanced
    v2 = np.vstack([v, [[2.0, 2.0, 2.0]]])
    with pytest.raises(GeometryError, match="1 hole|does not close"):
        ndmesh.Surface(v2, np.vstack([f, [[e[0], e[1], len(v)]]]))


def test_nan_coordinates_are_refused(tmp_path):
    v, f = icosphere(1)
    v[5] = np.nan
    with pytest.raises(GeometryError, match="NaN"):
        ndmesh.Surface(v, f)
    path = tmp_path / "nan.obj"
    meshio.write(path, meshio.Mesh(v, [("triangle", f)]))
    with pytest.raises(NdmeshError, match="NaN"):
        ndmesh.Surface.from_file(path)


def test_overlapping_shells_bound_their_union():
    v, f = icosphere(2)
    s = ndmesh.Surface(np.vstack([v, v + [0.8, 0, 0]]), np.vstack([f, f + len(v)]))
    assert s.report["overlapping"] == 1 and s.report["sign"] == "winding number"
    assert s.report["interior_faces"] > 0  # the faces of each sphere inside the other
    p = np.array([[0.4, 0, 0], [-0.5, 0, 0], [1.3, 0, 0], [2.5, 0, 0], [0.4, 1.1, 0]])
    d = s(p)
    assert np.all(d[:3] < 0) and np.all(d[3:] > 0)
    single = ndmesh.Surface(v, f).volume
    assert single < s.volume < 2 * single  # the union, not the sum
    mesh = ndmesh.generate(s, 0.3)
    assert mesh.info["valid"] and "overlapping" in mesh.info["surface"]["note"]
    assert np.isclose(mesh.volumes().sum(), s.volume, rtol=0.2)


@pytest.mark.parametrize("suffix", [".stl", ".ply", ".obj", ".off", ".vtp"])
def test_empty_file_is_refused(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    with pytest.raises(MeshIOError, match="empty"):
        ndmesh.Surface.from_file(path)


def test_garbage_and_unknown_files_are_refused(tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"this is not a ply file\n")
    with pytest.raises(MeshIOError, match="could not read|not a PLY file"):
        ndmesh.Surface.from_file(bad)
    with pytest.raises(MeshIOError, match="unknown surface file suffix"):
        ndmesh.Surface.from_file(tmp_path / "x.step")
    with pytest.raises(MeshIOError, match="no such file"):
        ndmesh.Surface.from_file(tmp_path / "missing.stl")


def test_bad_arrays_are_refused():
    v, f = icosphere(1)
    with pytest.raises(GeometryError, match=r"\(n, 3\)"):
        ndmesh.Surface(v[:, :2], f)
    with pytest.raises(GeometryError, match="refer to vertex"):
        ndmesh.Surface(v, f + 1)
    with pytest.raises(GeometryError, match="feature_angle"):
        ndmesh.Surface(v, f, feature_angle=200)


def test_repair_merges_near_duplicates_and_drops_degenerate_faces():
    v, f = icosphere(2)
    soup = v[f].reshape(-1, 3)  # per-face vertices, as in STL
    soup = soup + 1e-10 * np.random.default_rng(5).normal(size=soup.shape)
    faces = np.arange(len(soup)).reshape(-1, 3)
    with pytest.raises(GeometryError, match="open"):
        ndmesh.Surface(soup, faces)
    faces = np.vstack([faces, [[0, 0, 1]], faces[:1]])  # a degenerate and a duplicate face
    s = ndmesh.Surface(soup, faces, repair=True)
    assert len(s.faces) == len(f) and len(s.vertices) == len(v)
    assert np.isclose(s.volume, ndmesh.Surface(v, f).volume, rtol=1e-8)


# -- files -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "suffix, options",
    [(".stl", {"binary": True}), (".stl", {"binary": False}), (".ply", {}), (".obj", {}),
     (".off", {}), (".vtk", {}), (".vtp", None)],
    ids=["stl-binary", "stl-ascii", "ply", "obj", "off", "vtk", "vtp"],
)
def test_every_format_reads_back(tmp_path, suffix, options):
    v, f = torus(nu=24, nv=12)
    ref = ndmesh.Surface(v, f)
    path = tmp_path / f"torus{suffix}"
    if options is None:
        pv = needs("pyvista")
        pv.PolyData(v, np.c_[np.full(len(f), 3), f].ravel()).save(path)
    else:
        meshio.write(path, meshio.Mesh(v, [("triangle", f)]), **options)
    s = ndmesh.Surface.from_file(path)
    assert len(s.faces) == len(f) and len(s.vertices) == len(v)
    assert np.isclose(s.volume, ref.volume, rtol=1e-6)  # STL stores float32


def test_quads_are_split_into_triangles(tmp_path):
    s = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    quads = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4],
                      [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])
    path = tmp_path / "cube.obj"
    meshio.write(path, meshio.Mesh(s, [("quad", quads)]))
    surf = ndmesh.Surface.from_file(path)
    assert len(surf.faces) == 12 and np.isclose(surf.volume, 1.0)


def test_errors_name_the_file(tmp_path):
    v, f = icosphere(1)
    path = tmp_path / "open.stl"
    meshio.write(path, meshio.Mesh(v, [("triangle", f[1:])]))
    with pytest.raises(GeometryError, match="open.stl: the surface is open"):
        ndmesh.Surface.from_file(path)


# -- features and patches ---------------------------------------------------------------
def test_cube_features(box):
    assert len(box.feature_edges) == 12 * 4  # 12 edges of 4 segments
    assert len(box.corners()) == 8
    assert box.n_patches == 6
    assert len(box.feature_curves) == 12
    pts = box.feature_points(0.1)
    assert len(pts) == 8 + 12 * 9
    assert np.abs(box.distance(pts)).max() < 1e-12
    # Every feature point lies on an edge of the cube: two coordinates are 0 or 1.
    assert np.all((np.isclose(pts, 0) | np.isclose(pts, 1)).sum(axis=1) >= 2)


def test_feature_angle_and_smooth_shapes():
    assert len(ndmesh.Surface(*icosphere(2)).feature_edges) == 0
    assert len(ndmesh.Surface(*torus()).corners()) == 0
    # The cube's 90° edges stop being features above 90°.
    assert len(ndmesh.Surface(*cube(2), feature_angle=95).feature_edges) == 0


def test_a_size_function_grades_the_feature_points(box):
    fine = box.feature_points(lambda p: np.where(p[:, 0] < 0.5, 0.05, 0.25))
    on_x_edge = fine[(np.isclose(fine[:, 1], 0) & np.isclose(fine[:, 2], 0))]
    assert (on_x_edge[:, 0] < 0.5).sum() > 2 * (on_x_edge[:, 0] > 0.5).sum()


def test_patch_ids_of_cube_faces(box):
    pts = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 1.0], [0.0, 0.3, 0.6], [0.999, 0.2, 0.4]])
    ids = box.patch_ids(pts)
    assert len(set(ids.tolist())) == 4


# -- meshing ----------------------------------------------------------------------------
def test_cube_surface_meshes_with_sharp_corners(box):
    mesh = ndmesh.generate(box, 0.2, slivers=False)
    assert (mesh.volumes() > 0).all()
    assert abs(mesh.volumes().sum() - 1.0) < 0.01
    corners = np.array(list(np.ndindex(2, 2, 2)), dtype=float)
    gap = np.linalg.norm(mesh.points[:, None] - corners[None], axis=2).min(axis=0)
    assert gap.max() < 1e-12
    b = np.unique(mesh.boundary_facets())
    assert np.abs(box.distance(mesh.points[b])).max() < 1e-9 * 0.2


def test_nut_reads_and_meshes_coarsely():
    nut = ndmesh.Surface.from_file(nut_file())
    assert len(nut.faces) == 1046 and nut.n_shells == 1 and nut.volume > 0
    assert len(nut.feature_edges) > 0 and len(nut.corners()) > 0
    h = 4.0
    mesh = ndmesh.generate(nut, h, slivers=False)
    assert (mesh.volumes() > 0).all()
    assert abs(mesh.volumes().sum() / nut.volume - 1) < 0.02
    b = np.unique(mesh.boundary_facets())
    assert np.abs(nut.distance(mesh.points[b])).max() < 1e-3 * h


# -- sizing from the surface ------------------------------------------------------------
def test_gradient_limited_is_the_cone_minimum_with_bounded_slope():
    rng = np.random.default_rng(6)
    src = rng.random((30, 3))
    hs = rng.uniform(0.03, 0.1, 30)
    size = gradient_limited(src, hs, [[0, 0, 0], [1, 1, 1]], h_max=0.25, grading=0.3)
    x = rng.random((20000, 3))
    z = x + 1e-3 * rng.normal(size=x.shape)
    slope = np.abs(size(x) - size(z)) / np.linalg.norm(x - z, axis=1)
    assert slope.max() <= 0.3 * (1 + 1e-9)
    g = 0.3 / np.sqrt(3)
    exact = np.minimum(0.25, (hs + g * np.linalg.norm(x[:500, None] - src, axis=2)).min(axis=1))
    assert np.abs(size(x[:500]) - exact).max() <= g * size.spacing * np.sqrt(3)
    assert size(src).max() <= hs.max() + g * size.spacing * np.sqrt(3)
    with pytest.raises(SizeError):
        gradient_limited(src, -hs, [[0, 0, 0], [1, 1, 1]], h_max=0.25)


def test_surface_size_refines_edges_and_thin_parts(box):
    size = surface_size(box, 0.3, sharp=0.5)
    edge = np.array([[0.5, 0.0, 0.0], [1.0, 0.5, 1.0]])
    assert np.allclose(size(edge), 0.15, atol=0.03)
    assert size(np.array([[0.5, 0.5, 0.5]]))[0] > size(edge).max() + 0.05
    v, f = cube(3)
    v[:, 2] *= 0.06  # a plate 0.06 thick
    plate = surface_size(ndmesh.Surface(v, f), 0.3, layers=3, h_min=0.01)
    assert plate(np.array([[0.5, 0.5, 0.03]]))[0] < 0.05


def test_surface_size_of_a_smooth_torus_is_graded():
    surf = ndmesh.Surface(*torus())
    size = surface_size(surf, 0.5, tolerance=0.02)
    rng = np.random.default_rng(7)
    x = surf.bbox[0] + rng.random((20000, 3)) * np.ptp(surf.bbox, axis=0)
    z = x + 1e-3 * rng.normal(size=x.shape)
    h = size(x)
    assert (h <= 0.5).all() and h.min() < 0.5
    assert (np.abs(h - size(z)) / np.linalg.norm(x - z, axis=1)).max() <= 0.3 * (1 + 1e-9)


# -- command line -----------------------------------------------------------------------
def test_cli_meshes_a_surface_file_with_auto_h_and_tags(tmp_path, capsys):
    from ndmesh.cli import main

    stl = tmp_path / "cube.stl"
    meshio.write(stl, meshio.Mesh(*cube(2)[:1], [("triangle", cube(2)[1])]))
    out = tmp_path / "cube.vtu"
    argv = ["generate", "--surface", str(stl), "--h", "auto", "--boundary-tags",
            "--no-slivers", "--max-iter", "10", "-o", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert f"h auto: {np.sqrt(3) * 1.04 / 30:.4g}" in printed  # the padded box diagonal
    m = meshio.read(out)
    assert set(m.cell_data["boundary_id"][1].tolist()) == set(range(6))
    argv[4] = "0.25"
    assert main(argv[:-2] + ["--feature-angle", "95", "-o", str(out)]) == 0
    assert set(meshio.read(out).cell_data["boundary_id"][1].tolist()) == {0}
    assert main(["generate", "ball", "--h", "0.3", "--graded"]) == 2
    assert "use it with --surface" in capsys.readouterr().err
