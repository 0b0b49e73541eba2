"""ndmesh.io.guards and the readers: hostile files are refused fast, with little memory."""

import time
import tracemalloc

import meshio
import numpy as np
import pytest
from hostile_files import (
    base64_text,
    npy_bytes,
    npz_bomb,
    npz_of,
    ply_header,
    tetra_off,
    tetra_ply,
    vtu_bomb,
    write_zip,
)

import ndmesh
from ndmesh.errors import MeshIOError
from ndmesh.geometry.surface.read import read_triangles
from ndmesh.io import guards
from ndmesh.mesh import Mesh

TRI = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])


def refused_quickly(read, path, match, *, seconds=1.0, peak_mb=50):
    """``read(path)`` raises MeshIOError matching ``match`` in time, with a small peak."""
    tracemalloc.start()
    tic = time.perf_counter()
    try:
        with pytest.raises(MeshIOError, match=match):
            read(path)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert time.perf_counter() - tic < seconds
    assert peak < peak_mb * 2**20, f"peak {peak / 2**20:.0f} MiB"


# -- .npz -----------------------------------------------------------------------


def test_npz_bomb_is_refused_from_the_directory(tmp_path):
    path = tmp_path / "bomb.npz"
    npz_bomb(path)  # 1.6 GB of points in about 1.6 MB
    assert path.stat().st_size < 3 * 2**20
    refused_quickly(ndmesh.read, path, "zip bomb")


def test_npz_limit_scales_with_the_file():
    assert guards.inflation_limit(0) == guards.INFLATED_FLOOR
    big = 10 * guards.INFLATED_FLOOR
    assert guards.inflation_limit(big) == guards.INFLATION_RATIO * big


def test_npy_header_larger_than_the_member_is_refused(tmp_path):
    path = tmp_path / "liar.npz"
    header = npy_bytes(header={"descr": "<f8", "fortran_order": False, "shape": (10**7, 3)})
    cells = npy_bytes(np.array([[0, 1, 2]]))
    write_zip(path, {"points.npy": [(header + bytes(48), 1)], "cells.npy": [(cells, 1)]})
    refused_quickly(ndmesh.read, path, r"declares shape \(10000000, 3\)")


def test_npz_object_array_is_refused(tmp_path):
    path = tmp_path / "obj.npz"
    header = npy_bytes(header={"descr": "|O", "fortran_order": False, "shape": (1,)})
    write_zip(path, {"points.npy": [(header + b"\x80\x04N.", 1)], "cells.npy": [(header, 1)]})
    refused_quickly(ndmesh.read, path, "objects")


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_npz_with_nonfinite_points_is_refused(tmp_path, bad):
    path = tmp_path / "nan.npz"
    points = np.array(TRI.points)
    points[1, 0] = bad
    npz_of(path, points=points, cells=np.array(TRI.cells))
    refused_quickly(ndmesh.read, path, "NaN, infinite")


@pytest.mark.parametrize("offset", [0.7, 0.0])
def test_npz_with_float_cells_is_refused(tmp_path, offset):
    path = tmp_path / "float.npz"
    npz_of(path, points=np.array(TRI.points), cells=np.array(TRI.cells) + offset)
    refused_quickly(ndmesh.read, path, "integer")


@pytest.mark.parametrize("cells", [[[0, 1, 3]], [[0, -1, 2]], [[0, 1, 2**40]]])
def test_npz_with_cells_out_of_range_is_refused(tmp_path, cells):
    path = tmp_path / "range.npz"
    npz_of(path, points=np.array(TRI.points), cells=np.array(cells, dtype=np.int64))
    refused_quickly(ndmesh.read, path, "refer to points")


@pytest.mark.parametrize(
    ("points", "cells", "match"),
    [
        (np.zeros(6), np.zeros((1, 3), dtype=int), r"\(n, d\)"),
        (np.zeros((3, 2)), np.zeros((1, 4), dtype=int), r"\(m, 3\)"),
        (np.array([["a", "b"]]), np.zeros((1, 3), dtype=int), "real numbers"),
        (np.zeros((3, 2), dtype=complex), np.zeros((1, 3), dtype=int), "real numbers"),
    ],
)
def test_npz_with_wrong_shapes_or_types_is_refused(tmp_path, points, cells, match):
    path = tmp_path / "shape.npz"
    npz_of(path, points=points, cells=cells)
    refused_quickly(ndmesh.read, path, match)


def test_npz_cell_array_with_wrong_rows_is_refused(tmp_path):
    path = tmp_path / "rows.npz"
    npz_of(path, points=np.array(TRI.points), cells=np.array(TRI.cells),
           **{"cell_data/q": np.ones(5)})
    refused_quickly(ndmesh.read, path, "one row per cell")


def test_npz_round_trip_still_exact(tmp_path):
    path = tmp_path / "ok.npz"
    ndmesh.write(path, TRI, cell_data={"q": np.array([0.5])}, quality=False)
    mesh, data = ndmesh.read(path, with_cell_data=True)
    np.testing.assert_array_equal(mesh.points, TRI.points)
    np.testing.assert_array_equal(mesh.cells, TRI.cells)
    assert data["q"].tolist() == [0.5]


# -- .vtu -----------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_vtu_with_nonfinite_points_is_refused(tmp_path, bad):
    path = tmp_path / "nan.vtu"
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    points[2, 1] = bad
    meshio.write(path, meshio.Mesh(points, [("tetra", [[0, 1, 2, 3]])]))
    refused_quickly(ndmesh.read, path, "NaN, infinite")


def test_vtu_with_cells_out_of_range_is_refused(tmp_path):
    path = tmp_path / "range.vtu"
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    meshio.write(path, meshio.Mesh(points, [("tetra", [[0, 1, 2, 3]])]))
    text = path.read_bytes()
    m = meshio.read(path)
    m.cells[0].data[0, 3] = 9
    meshio.write(path, m)
    assert path.read_bytes() != text
    refused_quickly(ndmesh.read, path, "refer to points")


# -- PLY and OFF surfaces -----------------------------------------------------------


@pytest.mark.parametrize(("vertices", "faces"), [(4, 10**8), (10**9, 4), (10**4, 10**4)])
@pytest.mark.parametrize("fmt", ["binary_little_endian", "binary_big_endian", "ascii"])
def test_ply_counts_beyond_the_file_are_refused(tmp_path, fmt, vertices, faces):
    path = tmp_path / "claims.ply"
    path.write_bytes(ply_header(fmt, vertices, faces) + bytes(64))
    assert path.stat().st_size < 400
    refused_quickly(guards.check_surface_file, path, "declares")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (b"ply\nformat ascii 1.0\nelement vertex 3\n" + b"comment x\n" * 10**4, "end_header"),
        (b"plx\nformat ascii 1.0\nend_header\n", "start with"),
        (b"ply\nformat ascii 2.0\nend_header\n", "format"),
        (b"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "unexpected"),
        (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "property"),
        (b"ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nend_header\n", "list"),
        (b"ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "unexpected"),
        (b"ply\n\xff\xfe\nend_header\n", "ASCII"),
    ],
)
def test_malformed_ply_headers_are_refused(tmp_path, text, match):
    path = tmp_path / "bad.ply"
    path.write_bytes(text)
    refused_quickly(guards.check_ply_header, path, match)


@pytest.mark.parametrize("fmt", ["binary_little_endian", "ascii"])
def test_valid_ply_passes_and_reads(tmp_path, fmt):
    path = tmp_path / "tet.ply"
    path.write_bytes(tetra_ply(fmt))
    guards.check_surface_file(path)
    vertices, faces = read_triangles(path)
    assert vertices.shape == (4, 3) and faces.shape == (4, 3)


def test_meshio_written_ply_passes(tmp_path):
    path = tmp_path / "m.ply"
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    for binary in (True, False):
        meshio.write(path, meshio.Mesh(points, [("triangle", [[0, 2, 1], [0, 1, 3]])]),
                     binary=binary)
        guards.check_ply_header(path)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (b"OFF\n", "counts line"),
        (b"OFF\n# only comments\n\n", "counts line"),
        (b"OFF\n3000000000 1 0\n0 0 0\n", "declares"),
        (b"OFF\n4 100000000 0\n0 0 0\n", "declares"),
        (b"OFF\n4 x 0\n", "three integers"),
        (b"NOFF\n", "start with"),
    ],
)
def test_bad_off_headers_are_refused(tmp_path, text, match):
    path = tmp_path / "bad.off"
    path.write_bytes(text)
    refused_quickly(guards.check_surface_file, path, match)


def test_valid_off_passes_and_reads(tmp_path):
    path = tmp_path / "tet.off"
    path.write_bytes(tetra_off())
    guards.check_surface_file(path)
    vertices, faces = read_triangles(path)
    assert vertices.shape == (4, 3) and faces.shape == (4, 3)


def test_other_suffixes_are_not_checked(tmp_path):
    path = tmp_path / "x.stl"
    path.write_bytes(b"anything")
    assert guards.check_surface_file(path) is None


def test_vtu_zlib_bomb_is_refused_block_by_block(tmp_path):
    path = tmp_path / "bomb.vtu"
    vtu_bomb(path)  # a block declared as 32 KiB that inflates to 100 MiB
    assert path.stat().st_size < 2**20
    refused_quickly(ndmesh.read, path, "inflates beyond")


def test_vtu_declaring_more_blocks_than_it_holds_is_refused(tmp_path):
    path = tmp_path / "blocks.vtu"
    vtu_bomb(path, chunks=1)
    raw = path.read_bytes()
    lying = base64_text(np.array([10**9], dtype="<u4").tobytes())
    start = raw.index(b"<Points>")
    start = raw.index(b">", raw.index(b"<DataArray", start)) + 1
    path.write_bytes(raw[:start] + lying + raw[start + len(lying):])
    refused_quickly(ndmesh.read, path, "blocks")


def test_compressed_vtu_written_by_meshio_still_reads(tmp_path):
    path = tmp_path / "ok.vtu"
    points = np.random.default_rng(0).random((5000, 3))
    cells = np.arange(4 * 3000).reshape(-1, 4) % 5000
    for compression in ("zlib", "lzma", None):
        meshio.write(path, meshio.Mesh(points, [("tetra", cells)]), compression=compression)
        mesh = ndmesh.read(path)
        np.testing.assert_array_equal(mesh.points, points)
        np.testing.assert_array_equal(mesh.cells, cells)


@pytest.mark.parametrize("value", [1e308, -1e101, np.nan])
def test_absurd_coordinates_are_refused(tmp_path, value):
    vertices = np.eye(4, 3)
    vertices[2, 1] = value
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    with pytest.raises(MeshIOError, match="beyond"):
        guards.checked_surface(vertices, faces, "s.obj")
    path = tmp_path / "big.npz"
    npz_of(path, points=vertices, cells=faces[:1].repeat(2, axis=0)[:, [0, 1, 2, 2]][:, :4])
    refused_quickly(ndmesh.read, path, "beyond")


def test_surface_faces_must_index_vertices():
    vertices = np.eye(4, 3)
    with pytest.raises(MeshIOError, match="refer to points"):
        guards.checked_surface(vertices, np.array([[0, 1, 4]]), "s.obj")
    with pytest.raises(MeshIOError, match="integer"):
        guards.checked_surface(vertices, np.array([[0, 1, 2.5]]), "s.obj")
    v, f = guards.checked_surface(vertices, np.array([[0, 1, 2]], dtype=np.int32), "s.obj")
    assert v.dtype == np.float64 and f.dtype == np.int64
