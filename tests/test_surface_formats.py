"""Every surface format Surface.from_file lists, with what real files carry.

Each test writes a small file of a known closed surface (texture
coordinates, normals, extra attributes, several solids, polygons) and
checks that the surface read back is the same solid.
"""

import meshio
import numpy as np
import pytest
from extras import needs
from surface_shapes import icosphere

import ndmesh
from ndmesh.errors import MeshIOError


@pytest.fixture(scope="module")
def ball():
    v, f = icosphere(1)
    return v, f, ndmesh.Surface(v, f).volume


def _same_solid(path, volume):
    s = ndmesh.Surface.from_file(path)
    assert s.n_shells == 1 and np.isclose(s.volume, volume, rtol=1e-6)
    assert s(np.zeros((1, 3)))[0] < 0 and s(np.full((1, 3), 2.0))[0] > 0
    return s


def test_obj_with_texture_coordinates_and_normals(tmp_path, ball):
    v, f, vol = ball
    rng = np.random.default_rng(0)
    lines = ["# texture coordinates and normals, more of each than vertices", "mtllib x.mtl"]
    lines += [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in v]
    lines += [f"vt {a:.6f} {b:.6f}" for a, b in rng.random((len(v) + 7, 2))]
    lines += [f"vn {a:.6f} {b:.6f} {c:.6f}" for a, b, c in rng.normal(size=(len(v) + 3, 3))]
    lines += ["g ball", "usemtl skin", "s 1"]
    for k, (a, b, c) in enumerate(f):  # v/vt/vn, v//vn and v/vt forms, mixed
        form = ["{}/{}/{}", "{}//{}", "{}/{}"][k % 3]
        lines.append("f " + " ".join(form.format(i + 1, (i + k) % len(v) + 1, i + 1)
                                     for i in (a, b, c)))
    path = tmp_path / "textured.obj"
    path.write_text("\n".join(lines) + "\n")
    _same_solid(path, vol)


def test_obj_with_quads_negative_indices_and_several_objects(tmp_path):
    # A unit cube as six quads: the first three by absolute, the rest by
    # negative (relative) indices, in two named objects.
    corners = [[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    lines = ["o first"] + [f"v {x} {y} {z}" for x, y, z in corners]
    lines += ["f " + " ".join(str(i + 1) for i in q) for q in quads[:3]]
    lines += ["o second", "l 1 2", "p 3"]
    lines += ["f " + " ".join(str(i - 8) for i in q) for q in quads[3:]]
    path = tmp_path / "cube.obj"
    path.write_text("\n".join(lines) + "\n")
    s = ndmesh.Surface.from_file(path)
    assert len(s.faces) == 12 and np.isclose(s.volume, 1.0)


def test_obj_with_a_bad_index_is_refused_with_its_count(tmp_path):
    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(MeshIOError, match="vertex 9 .*3 vertices"):
        ndmesh.Surface.from_file(path)


def _ply_ascii(v, f):
    """An ASCII PLY with normals, colours and a face attribute."""
    rng = np.random.default_rng(1)
    head = [
        "ply", "format ascii 1.0", "comment extra attributes on vertices and faces",
        f"element vertex {len(v)}", "property float x", "property float y", "property float z",
        "property float nx", "property float ny", "property float nz",
        "property uchar red", "property uchar green", "property uchar blue", "property float s",
        f"element face {len(f)}", "property list uchar int vertex_indices",
        "property uchar flags", "end_header",
    ]
    rows = [" ".join(f"{x:.9g}" for x in p) + " " + " ".join(f"{x:.4f}" for x in p)
            + " " + " ".join(str(c) for c in rng.integers(0, 255, 3)) + " 0.5" for p in v]
    rows += [f"3 {a} {b} {c} 7" for a, b, c in f]
    return "\n".join(head + rows) + "\n"


def test_ply_ascii_with_extra_attributes(tmp_path, ball):
    v, f, vol = ball
    path = tmp_path / "attributes.ply"
    path.write_text(_ply_ascii(v, f))
    s = ndmesh.Surface.from_file(path)
    assert np.isclose(s.volume, vol, rtol=1e-6)  # float32 coordinates


def test_ply_binary_with_point_and_cell_data(tmp_path, ball):
    v, f, vol = ball
    path = tmp_path / "data.ply"
    mesh = meshio.Mesh(v, [("triangle", f)], point_data={"nx": v[:, 0], "quality": v[:, 1]},
                       cell_data={"flag": [np.arange(len(f), dtype=np.int32)]})
    meshio.write(path, mesh, binary=True)
    _same_solid(path, vol)


def test_ascii_stl_with_several_solids(tmp_path):
    # Two disjoint balls in two named solids of one ASCII STL file.
    v, f = icosphere(1)
    text = []
    for name, shift in (("left", -2.0), ("right", 2.0)):
        text.append(f"solid {name}")
        for tri in v[f] + [shift, 0, 0]:
            n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            text.append(f"  facet normal {n[0]:e} {n[1]:e} {n[2]:e}\n    outer loop")
            text += [f"      vertex {x:.9e} {y:.9e} {z:.9e}" for x, y, z in tri]
            text.append("    endloop\n  endfacet")
        text.append(f"endsolid {name}")
    path = tmp_path / "two.stl"
    path.write_text("\n".join(text) + "\n")
    s = ndmesh.Surface.from_file(path)
    single = ndmesh.Surface(v, f).volume
    assert s.n_shells == 2 and np.isclose(s.volume, 2 * single, rtol=1e-6)
    d = s(np.array([[-2.0, 0, 0], [2.0, 0, 0], [0.0, 0, 0]]))
    assert d[0] < 0 and d[1] < 0 and d[2] > 0


@pytest.mark.parametrize("fmt", ["stl-binary", "off", "vtk-binary", "vtk-ascii"])
def test_meshio_formats(tmp_path, ball, fmt):
    v, f, vol = ball
    path = tmp_path / f"ball.{fmt.split('-')[0]}"
    options = {"binary": fmt.endswith("binary")} if "-" in fmt else {}
    meshio.write(path, meshio.Mesh(v, [("triangle", f)]), **options)
    _same_solid(path, vol)


def test_vtp(tmp_path, ball):
    pv = needs("pyvista")
    v, f, vol = ball
    poly = pv.PolyData(v, np.column_stack([np.full(len(f), 3), f]).ravel())
    poly.point_data["normals"] = v
    path = tmp_path / "ball.vtp"
    poly.save(path)
    _same_solid(path, vol)
