"""Round trips through every format, error handling and atomic writes of ndmesh.io."""

import itertools
import os

import meshio
import numpy as np
import pytest
from extras import needs
from scipy.spatial import Delaunay

import ndmesh
from ndmesh import io as nio
from ndmesh.errors import MeshIOError
from ndmesh.mesh import Mesh
from ndmesh.simplices import oriented

VOLUME_SUFFIXES = [".vtu", ".vtk", ".msh", ".xdmf", ".mesh", ".npz"]


def lattice_mesh(dim, n=3):
    """A Delaunay mesh of a slightly jittered ``n^dim`` lattice in [0, 1]^dim."""
    g = np.linspace(0.0, 1.0, n)
    p = np.array(list(itertools.product(*[g] * dim)))
    p = p + 0.01 * np.sin(np.arange(p.size)).reshape(p.shape)
    cells = oriented(p, Delaunay(p).simplices)
    return Mesh(p, cells, {"h": 0.5, "seed": 3, "converged": True})


def _needs(suffix):
    if suffix == ".xdmf":
        needs("h5py")


def _snapshot(mesh):
    return mesh.points.copy(), mesh.cells.copy(), dict(mesh.info)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("suffix", VOLUME_SUFFIXES)
def test_round_trip_2d_3d(tmp_path, dim, suffix):
    _needs(suffix)
    mesh = lattice_mesh(dim)
    before = _snapshot(mesh)
    path = tmp_path / f"m{suffix}"
    nio.write(path, mesh)
    back = nio.read(path)
    assert back.dim == dim
    assert back.points.dtype == np.float64 and back.cells.dtype == np.int64
    np.testing.assert_array_equal(back.points, mesh.points)
    np.testing.assert_array_equal(back.cells, mesh.cells)
    # the input is unchanged
    np.testing.assert_array_equal(mesh.points, before[0])
    np.testing.assert_array_equal(mesh.cells, before[1])
    assert mesh.info == before[2]


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_npz_round_trip_any_dim_with_info(tmp_path, dim):
    mesh = lattice_mesh(dim).with_info(
        max_move=np.float64(1e-4),
        iterations=np.int64(17),
        history=[{"it": 1, "q": 0.5}, {"it": 2, "q": float("nan")}],
        timings={"total": 1.5},
        tags=("a", "b"),
        arr=np.arange(3),
        not_json=object(),
    )
    path = tmp_path / "m.npz"
    mesh.write(path)
    back = nio.read(path)
    np.testing.assert_array_equal(back.points, mesh.points)
    np.testing.assert_array_equal(back.cells, mesh.cells)
    assert back.info["iterations"] == 17 and isinstance(back.info["iterations"], int)
    assert back.info["max_move"] == 1e-4
    assert back.info["history"][0] == {"it": 1, "q": 0.5}
    assert np.isnan(back.info["history"][1]["q"])
    assert back.info["timings"] == {"total": 1.5}
    assert back.info["tags"] == ["a", "b"] and back.info["arr"] == [0, 1, 2]
    assert "not_json" not in back.info
    assert "not_json" in mesh.info  # the input's info is untouched


def test_npz_loads_without_pickle(tmp_path):
    path = tmp_path / "m.npz"
    nio.write(path, lattice_mesh(2))
    with np.load(path, allow_pickle=False) as z:
        assert {"points", "cells", "info"} <= set(z.files)


def _triangle_set(points, triangles, decimals):
    """Triangles as orientation-aware sets of rounded vertex coordinates."""
    out = set()
    for t in triangles:
        xyz = [tuple(np.round(points[i], decimals)) for i in t]
        k = min(range(3), key=lambda i: xyz[i])  # rotate; a rotation keeps orientation
        out.add(tuple(xyz[k:] + xyz[:k]))
    return out


@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_surface_round_trip_is_the_outward_boundary(tmp_path, suffix):
    mesh = lattice_mesh(3)
    path = tmp_path / f"s{suffix}"
    mesh.write(path)
    points, triangles = nio.read_surface(path)
    facets = mesh.boundary_facets()
    assert len(triangles) == len(facets)
    ref = mesh.points.astype(np.float32).astype(np.float64)  # STL stores float32
    assert _triangle_set(points, triangles, 6) == _triangle_set(ref, facets, 6)
    # outward: the enclosed volume by the divergence theorem is positive and right
    a, b, c = (points[triangles[:, i]] for i in range(3))
    enclosed = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    assert enclosed == pytest.approx(mesh.volumes().sum(), rel=1e-5)


@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_surface_file_is_not_a_volume_mesh(tmp_path, suffix):
    path = tmp_path / f"s{suffix}"
    lattice_mesh(3).write(path)
    with pytest.raises(MeshIOError, match="read_surface"):
        nio.read(path)


@pytest.mark.parametrize("dim", [2, 4])
@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_surface_formats_need_3d(tmp_path, dim, suffix):
    with pytest.raises(MeshIOError, match="3-D"):
        nio.write(tmp_path / f"s{suffix}", lattice_mesh(dim))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("suffix", [".vtu", ".msh", ".mesh"])
def test_4d_needs_npz(tmp_path, suffix):
    with pytest.raises(MeshIOError, match=r"\.npz"):
        nio.write(tmp_path / f"m{suffix}", lattice_mesh(4))


def test_unknown_suffix_lists_supported(tmp_path):
    with pytest.raises(MeshIOError, match=r"\.vtu.*") as err:
        nio.write(tmp_path / "m.foo", lattice_mesh(2))
    assert ".npz" in str(err.value) and ".msh" in str(err.value)
    (tmp_path / "m.foo").write_text("x")
    with pytest.raises(MeshIOError, match="supported"):
        nio.read(tmp_path / "m.foo")


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(MeshIOError, match="no such file"):
        nio.read(tmp_path / "nope.vtu")
    with pytest.raises(MeshIOError, match="does not exist"):
        nio.write(tmp_path / "no" / "dir.vtu", lattice_mesh(2))


@pytest.mark.parametrize("suffix", [".vtu", ".npz", ".vtk", ".msh", ".mesh", ".stl"])
def test_garbage_empty_and_truncated_files(tmp_path, suffix):
    bad = tmp_path / f"garbage{suffix}"
    bad.write_bytes(bytes(range(256)) * 7)
    with pytest.raises(MeshIOError):
        nio.read(bad)
    empty = tmp_path / f"empty{suffix}"
    empty.write_bytes(b"")
    with pytest.raises(MeshIOError, match="empty"):
        nio.read(empty)
    if suffix != ".stl":
        good = tmp_path / f"good{suffix}"
        nio.write(good, lattice_mesh(3))
        cut = tmp_path / f"cut{suffix}"
        cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
        with pytest.raises(MeshIOError):
            nio.read(cut)


def test_npz_that_is_not_a_mesh(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, x=np.arange(3))
    with pytest.raises(MeshIOError, match="points"):
        nio.read(path)


def test_file_without_simplices(tmp_path):
    path = tmp_path / "lines.vtu"
    meshio.write(path, meshio.Mesh(np.zeros((2, 3)) + [[0, 0, 0], [1, 2, 3]], [("line", [[0, 1]])]))
    with pytest.raises(MeshIOError, match="no triangle or tetrahedron"):
        nio.read(path)


def test_reader_picks_tetra_over_boundary_triangles(tmp_path):
    mesh = lattice_mesh(3)
    path = tmp_path / "mixed.vtu"
    blocks = [("triangle", mesh.boundary_facets()), ("tetra", mesh.cells)]
    meshio.write(path, meshio.Mesh(mesh.points, blocks))
    back = nio.read(path)
    assert back.dim == 3
    np.testing.assert_array_equal(back.cells, mesh.cells)


def test_planar_triangles_become_2d_and_lifted_ones_are_a_surface(tmp_path):
    mesh = lattice_mesh(2)
    flat = np.column_stack([mesh.points, np.zeros(len(mesh.points))])
    meshio.write(tmp_path / "flat.vtu", meshio.Mesh(flat, [("triangle", mesh.cells)]))
    assert nio.read(tmp_path / "flat.vtu").dim == 2
    lifted = flat + [0, 0, 1]
    meshio.write(tmp_path / "lifted.vtu", meshio.Mesh(lifted, [("triangle", mesh.cells)]))
    with pytest.raises(MeshIOError, match="surface"):
        nio.read(tmp_path / "lifted.vtu")


@pytest.mark.parametrize("suffix", [".vtu", ".npz"])
def test_failed_write_keeps_old_file_and_leaves_no_temp(tmp_path, monkeypatch, suffix):
    path = tmp_path / f"m{suffix}"
    nio.write(path, lattice_mesh(2))
    good = path.read_bytes()
    reader, writer = nio.FORMATS[suffix]
    seen = []

    def failing(tmp, mesh, cell_data, **options):
        seen.append(tmp)
        assert tmp.endswith(suffix) and os.path.dirname(tmp) == str(tmp_path)
        writer(tmp, mesh, cell_data, **options)  # a complete temp file...
        with open(tmp, "ab") as f:
            f.write(b"half")
        raise RuntimeError("disk full")  # ...and then a failure

    monkeypatch.setitem(nio.FORMATS, suffix, (reader, failing))
    with pytest.raises(MeshIOError, match="disk full"):
        nio.write(path, lattice_mesh(3))
    assert seen and path.read_bytes() == good
    assert sorted(os.listdir(tmp_path)) == [path.name]
    with pytest.raises(MeshIOError):
        nio.write(tmp_path / f"new{suffix}", lattice_mesh(3))
    assert sorted(os.listdir(tmp_path)) == [path.name]


def test_write_replaces_existing_file(tmp_path):
    path = tmp_path / "m.vtu"
    nio.write(path, lattice_mesh(2))
    nio.write(path, lattice_mesh(3))
    assert nio.read(path).dim == 3
    assert os.listdir(tmp_path) == ["m.vtu"]


@pytest.mark.parametrize("suffix", [".vtu", ".vtk", ".msh", ".xdmf", ".npz"])
def test_user_cell_data_round_trip(tmp_path, suffix):
    _needs(suffix)
    mesh = lattice_mesh(3)
    marker = np.arange(len(mesh.cells), dtype=np.float64) / 7
    path = tmp_path / f"m{suffix}"
    nio.write(path, mesh, quality=False, cell_data={"marker": marker})
    back, data = nio.read(path, with_cell_data=True)
    np.testing.assert_array_equal(back.cells, mesh.cells)
    assert set(data) == {"marker"}
    np.testing.assert_array_equal(data["marker"], marker)


def test_cell_data_must_match_cells(tmp_path):
    with pytest.raises(MeshIOError, match="rows"):
        nio.write(tmp_path / "m.vtu", lattice_mesh(2), cell_data={"x": np.zeros(3)})
    assert os.listdir(tmp_path) == []


def _cell_arrays():
    from ndmesh.quality import cell_arrays

    return cell_arrays


QUALITY_KEYS = {"radius_ratio", "mean_ratio", "min_dihedral_deg", "max_dihedral_deg", "volume"}


@pytest.mark.parametrize(("dim", "suffix"), [(2, ".vtu"), (3, ".vtu"), (3, ".msh"), (4, ".npz")])
def test_quality_arrays_are_attached(tmp_path, dim, suffix):
    cell_arrays = _cell_arrays()
    mesh = lattice_mesh(dim)
    path = tmp_path / f"m{suffix}"
    nio.write(path, mesh)
    _, data = nio.read(path, with_cell_data=True)
    assert QUALITY_KEYS <= set(data)
    expected = cell_arrays(mesh.points, mesh.cells)
    for key in QUALITY_KEYS:
        np.testing.assert_allclose(data[key], expected[key], rtol=1e-12, atol=1e-12)
    assert (data["radius_ratio"] > 0).all() and (data["radius_ratio"] <= 1 + 1e-12).all()
    np.testing.assert_allclose(data["volume"], mesh.volumes(), rtol=1e-12)
    nio.write(path, mesh, quality=False)
    assert nio.read(path, with_cell_data=True)[1] == {}


def test_meshio_chatter_is_not_printed(tmp_path, capsys):
    for suffix in (".vtu", ".vtk", ".msh", ".mesh"):
        nio.write(tmp_path / f"m{suffix}", lattice_mesh(2))
        nio.read(tmp_path / f"m{suffix}")
    assert capsys.readouterr().err == ""


def test_write_needs_a_mesh(tmp_path):
    with pytest.raises(MeshIOError, match="Mesh"):
        nio.write(tmp_path / "m.vtu", np.zeros((3, 2)))


def test_top_level_read_write(tmp_path):
    mesh = lattice_mesh(2)
    ndmesh.write(tmp_path / "m.npz", mesh)
    np.testing.assert_array_equal(ndmesh.read(tmp_path / "m.npz").cells, mesh.cells)


def test_to_meshio_and_pyvista():
    mesh = lattice_mesh(3)
    m = mesh.to_meshio(cell_data={"v": mesh.volumes()})
    assert m.cells[0].type == "tetra" and len(m.cells[0].data) == len(mesh.cells)
    np.testing.assert_array_equal(m.cell_data["v"][0], mesh.volumes())
    with pytest.raises(MeshIOError, match="npz"):
        lattice_mesh(4).to_meshio()
    needs("pyvista")
    for dim in (2, 3):
        mesh = lattice_mesh(dim)
        grid = mesh.to_pyvista()
        assert grid.n_points == len(mesh.points) and grid.n_cells == len(mesh.cells)
        assert grid.volume == pytest.approx(mesh.volumes().sum()) or dim == 2


def test_npy_is_not_an_npz_mesh(tmp_path):
    path = tmp_path / "single.npz"
    with open(path, "wb") as f:
        np.save(f, np.arange(4))
    with pytest.raises(MeshIOError, match="single"):
        nio.read(path)


def test_empty_mesh_only_in_npz(tmp_path):
    empty = Mesh(np.zeros((0, 3)), np.zeros((0, 4), dtype=int))
    nio.write(tmp_path / "e.npz", empty)
    assert len(nio.read(tmp_path / "e.npz").cells) == 0
    with pytest.raises(MeshIOError, match="no cells"):
        nio.write(tmp_path / "e.vtu", empty)


@pytest.mark.parametrize("dim", [2, 3])
def test_reads_gmsh_41(tmp_path, dim):
    mesh = lattice_mesh(dim)
    points = mesh.points if dim == 3 else np.column_stack([mesh.points, np.zeros(len(mesh.points))])
    kind = "triangle" if dim == 2 else "tetra"
    path = tmp_path / "m41.msh"
    meshio.write(path, meshio.Mesh(points, [(kind, mesh.cells)]), file_format="gmsh", binary=True)
    back = nio.read(path)
    np.testing.assert_array_equal(back.points, mesh.points)
    np.testing.assert_array_equal(back.cells, mesh.cells)


def test_vtu_carries_the_radius_ratio_convention_note(tmp_path):
    import meshio

    from ndmesh.io.meshio_io import QUALITY_NOTE

    mesh = ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.4, slivers=False)
    path = tmp_path / "note.vtu"
    mesh.write(path)
    assert QUALITY_NOTE in meshio.read(path).field_data
    assert "1/q" in QUALITY_NOTE
    back = ndmesh.read(path)
    assert np.array_equal(back.cells, mesh.cells)


# -- the run's record in files: h, seed, version -------------------------------------


def test_vtu_keeps_h_seed_and_version_as_field_data(tmp_path):
    import xml.etree.ElementTree as ET

    import meshio

    mesh = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.3, seed=7)
    path = tmp_path / "m.vtu"
    mesh.write(path)
    fields = meshio.read(path).field_data  # VTK field data, as meshio reads it
    assert fields["ndmesh:h"].tolist() == [0.3] and fields["ndmesh:seed"].tolist() == [7]
    back = ndmesh.read(path)
    assert (back.info["h"], back.info["seed"]) == (0.3, 7)
    assert back.info["ndmesh_version"] == ndmesh.__version__
    again = tmp_path / "again.vtu"
    back.write(again)  # written again: one FieldData block, the same record
    grid = ET.parse(again).getroot().find("UnstructuredGrid")
    assert len(grid.findall("FieldData")) == 1
    assert {k: ndmesh.read(again).info[k] for k in ("h", "seed")} == {"h": 0.3, "seed": 7}


def test_a_size_function_stores_no_h(tmp_path):
    import meshio

    mesh = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), lambda p: 0.2 + 0.1 * p[:, 0] ** 2)
    mesh.write(tmp_path / "m.vtu")
    fields = meshio.read(tmp_path / "m.vtu").field_data
    assert "ndmesh:h" not in fields and "ndmesh:seed" in fields
    assert "h" not in ndmesh.read(tmp_path / "m.vtu").info


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("suffix", [".vtk", ".msh", ".msh 4.1", ".xdmf"])
def test_every_meshio_format_keeps_h_seed_and_version(tmp_path, suffix, dim):
    suffix, _, version = suffix.partition(" ")
    _needs(suffix)
    mesh = lattice_mesh(dim).with_info(h=0.25, seed=11)
    path = tmp_path / f"m{suffix}"
    mesh.write(path, **({"version": version} if version else {}))
    back = ndmesh.read(path)
    assert {k: back.info[k] for k in ("h", "seed", "ndmesh_version")} == {
        "h": 0.25, "seed": 11, "ndmesh_version": ndmesh.__version__,
    }
    np.testing.assert_array_equal(back.cells, mesh.cells)
    again = tmp_path / f"again{suffix}"
    back.with_info(seed=12).write(again, **({"version": version} if version else {}))
    assert ndmesh.read(again).info["seed"] == 12  # written again: the new record, once


@pytest.mark.parametrize("text", ["", "$NdmeshInfo\nnot json\n$EndNdmeshInfo\n",
                                  '$NdmeshInfo\n{"h": -1, "seed": "x"}\n$EndNdmeshInfo\n'])
def test_a_msh_without_a_good_record_reads_without_one(tmp_path, text):
    path = tmp_path / "m.msh"
    lattice_mesh(3).write(path)
    data = path.read_bytes()
    path.write_bytes(data[: data.rindex(b"$NdmeshInfo")] + text.encode())
    back = ndmesh.read(path)
    assert "h" not in back.info and "seed" not in back.info
    assert len(back.cells) == len(lattice_mesh(3).cells)


def test_gmsh_and_vtk_read_the_files_with_the_record(tmp_path):
    gmsh = needs("gmsh")
    pv = needs("pyvista")
    mesh = ndmesh.generate(ndmesh.Box([0, 0, 0], [1, 1, 1]), 0.5, seed=3)
    for version in ("2.2", "4.1"):
        mesh.write(tmp_path / "m.msh", version=version)
        gmsh.initialize(["-noenv"], readConfigFiles=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.open(str(tmp_path / "m.msh"))
            assert len(gmsh.model.mesh.getNodes()[0]) == len(mesh.points)
            names = {gmsh.model.getPhysicalName(*g) for g in gmsh.model.getPhysicalGroups()}
            assert set(mesh.boundary_groups) <= names
        finally:
            gmsh.finalize()
    mesh.write(tmp_path / "m.vtk")
    grid = pv.read(tmp_path / "m.vtk")  # VTK's legacy reader: the record and every cell array
    assert np.asarray(grid.field_data["ndmesh:h"]).tolist() == [0.5]
    assert {"radius_ratio", "boundary_id"} <= set(grid.cell_data)
    assert grid.n_cells == len(mesh.cells) + len(mesh.boundary_facets())


def test_pyvista_sees_the_field_data(tmp_path):
    pv = needs("pyvista")
    ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.5, slivers=False).write(tmp_path / "m.vtu")
    grid = pv.read(tmp_path / "m.vtu")
    assert np.asarray(grid.field_data["ndmesh:h"]).tolist() == [0.5]


def test_npz_records_the_version(tmp_path):
    lattice_mesh(4).write(tmp_path / "m.npz")
    assert nio.read(tmp_path / "m.npz").info["ndmesh_version"] == ndmesh.__version__


def test_quality_divides_by_the_h_a_file_keeps(tmp_path, capsys):
    import json

    from ndmesh.cli import main

    mesh = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.3)
    lengths = np.linalg.norm(np.subtract(*mesh.points[mesh.edges().T]), axis=1)
    for suffix, h in [(".vtu", 0.3), (".npz", 0.3), (".vtk", 0.3), (".mesh", lengths.mean())]:
        path = tmp_path / f"m{suffix}"
        mesh.write(path)
        assert main(["quality", str(path), "--json", str(tmp_path / "q.json")]) == 0
        out = capsys.readouterr().out
        (entry,) = json.loads((tmp_path / "q.json").read_text())["reports"]
        assert entry["h"] == pytest.approx(h) and entry["edge_length"]["mean"] == pytest.approx(
            lengths.mean() / h
        )
        assert ("stores no mesh size h" in out) == (suffix == ".mesh")
