"""Exact slices of 3-D and 4-D meshes, their .pvd series, and ``ndmesh slice``."""

import itertools
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from extras import needs
from scipy.spatial import cKDTree

import ndmesh
from ndmesh.cli import main
from ndmesh.errors import NdmeshError
from ndmesh.mesh import Mesh
from ndmesh.polytopes import FACES
from ndmesh.quality import measures
from ndmesh.simplices import oriented


def kuhn_lattice(dim, k=3):
    """[0, 1]^dim as k^dim vertices on an exact lattice, d! simplices per cube."""
    g = np.linspace(0.0, 1.0, k)
    p = np.array(list(itertools.product(*[g] * dim)))
    index = {tuple(np.rint(q * (k - 1)).astype(int)): i for i, q in enumerate(p)}
    cells = []
    for corner in itertools.product(range(k - 1), repeat=dim):
        for perm in itertools.permutations(range(dim)):
            v = list(corner)
            simplex = [index[tuple(v)]]
            for axis in perm:
                v[axis] += 1
                simplex.append(index[tuple(v)])
            cells.append(simplex)
    return Mesh(p, oriented(p, np.array(cells)))


@pytest.fixture(scope="module")
def ball4():
    return ndmesh.generate(ndmesh.Ball([0, 0, 0, 0], 1.0), 0.35)


@pytest.fixture(scope="module")
def cube3():
    return ndmesh.generate(ndmesh.Box([0, 0, 0], [1, 1, 1]), 0.25)


def assert_clean_and_conforming(s):
    """No duplicate points or cells, no zero-volume cells, faces shared at most
    twice, and a closed boundary."""
    pts = s.points
    if len(pts) > 1:
        assert cKDTree(pts).query(pts, k=2)[0][:, 1].min() > 1e-9
    every = [np.sort(c, axis=1).tolist() for c in s.cells.values()]
    rows = [tuple(r) for block in every for r in block]
    assert len(rows) == len(set(rows)), "duplicate cells"
    for kind, c in s.cells.items():
        size = np.abs(s.cell_data["volume"][kind])
        scale = np.ptp(pts[c], axis=1).max(axis=1) ** s.dim
        assert (s.cell_data["volume"][kind] > 0).all() and (size > 1e-9 * scale).all()
    faces = [
        np.pad(np.sort(c[:, list(f)], axis=1), ((0, 0), (0, 4 - len(f))), constant_values=-1)
        for k, c in s.cells.items()
        for f in FACES[k]
    ]
    if faces:
        assert np.unique(np.concatenate(faces), axis=0, return_counts=True)[1].max() <= 2
    # Every ridge of the boundary is in exactly two boundary facets.
    ridges = [tuple(sorted(f[list(r)])) for f in s.boundary
              for r in itertools.combinations(range(s.dim), s.dim - 1)]  # fmt: skip
    _, counts = np.unique(np.array(ridges), axis=0, return_counts=True)
    assert (counts == 2).all()


def test_slices_integrate_to_the_4d_volume(ball4):
    t = np.linspace(-1.0, 1.0, 41)
    volumes = [ball4.slice(3, v).volume() for v in t]
    assert np.trapezoid(volumes, t) == pytest.approx(ball4.volumes().sum(), rel=0.01)


@pytest.mark.parametrize("t", [0.0, 0.3, 0.6, -0.8])
def test_slice_of_the_4_ball_is_a_3_ball(ball4, t):
    s = ball4.slice(3, t)
    # The mesh's own accuracy: how far inside the unit sphere its boundary facets come.
    facets = ball4.points[ball4.boundary_facets()]
    normals = np.linalg.svd(facets[:, 1:] - facets[:, :1])[2][:, -1]
    inner = np.abs(np.einsum("ij,ij->i", normals, facets[:, 0])).min()
    r_out, r_in = np.sqrt(1 - t**2), np.sqrt(inner**2 - t**2)
    radius = np.linalg.norm(s.points[np.unique(s.boundary)], axis=1)
    assert radius.max() <= r_out + 1e-9 and radius.min() >= r_in - 1e-6
    assert 4 / 3 * np.pi * r_in**3 * (1 - 1e-9) <= s.volume() <= 4 / 3 * np.pi * r_out**3
    assert np.allclose(s.ambient[:, 3], t) and np.allclose(s.points, s.ambient[:, :3])
    assert set(s.cells) <= {"tetra", "wedge"}
    assert_clean_and_conforming(s)


def test_cube_slices_have_the_right_areas(cube3):
    for axis, value in itertools.product(range(3), [0.0, 0.1234, 0.5, 1.0]):
        s = cube3.slice(axis, value)
        assert s.volume() == pytest.approx(1.0, abs=1e-12)
        edges = s.points[s.boundary]
        assert np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1).sum() == pytest.approx(4.0)
        assert set(s.cells) <= {"triangle", "quad"}
        assert np.allclose(s.vtk_points()[:, axis], value)
        assert_clean_and_conforming(s)
    # The cube cut through its centre normal to a diagonal: a regular hexagon of side 1/√2.
    s = cube3.slice(normal=[1, 1, 1], offset=1.5)
    assert s.volume() == pytest.approx(3 * np.sqrt(3) / 4, rel=1e-12)
    split = cube3.slice(normal=[1, 1, 1], offset=1.5, split=True)
    assert set(split.cells) == {"triangle"} and split.volume() == pytest.approx(s.volume())


@pytest.mark.parametrize("dim", [3, 4])
def test_slices_through_vertices_are_clean(dim):
    lattice = kuhn_lattice(dim)
    cases = [((dim - 1, v), 1.0) for v in (0.0, 0.5, 1.0)]
    cases += [((None, None, [1, 1] + [0] * (dim - 2), c), c) for c in (0.5, 1.0)]
    for args, exact in cases:
        for split in (False, True):
            if args[0] is None:
                s = lattice.slice(normal=args[2], offset=args[3], split=split)
                exact_volume = np.sqrt(2) * exact
            else:
                s = lattice.slice(*args, split=split)
                exact_volume = exact
            assert s.volume() == pytest.approx(exact_volume, rel=1e-12)
            assert_clean_and_conforming(s)
            if split:
                assert set(s.cells) == {"tetra" if dim == 4 else "triangle"}


def test_slice_at_a_vertex_of_a_generated_mesh(ball4):
    t = float(ball4.points[np.argmin(np.abs(ball4.points[:, 3] - 0.2)), 3])
    s = ball4.slice(3, t)
    assert_clean_and_conforming(s)
    near = [ball4.slice(3, t + e).volume() for e in (-1e-7, 1e-7)]
    assert s.volume() == pytest.approx(np.mean(near), rel=1e-5)


def test_split_is_conforming_and_keeps_volume_and_boundary(ball4):
    whole, split = ball4.slice(3, 0.3), ball4.slice(3, 0.3, split=True)
    assert set(split.cells) == {"tetra"} and split.volume() == pytest.approx(whole.volume())
    assert len(split.cells["tetra"]) == (len(whole.cells["tetra"]) + 3 * len(whole.cells["wedge"]))
    assert sorted(map(sorted, whole.boundary.tolist())) == sorted(
        map(sorted, split.boundary.tolist())
    )
    assert_clean_and_conforming(split)


def test_cell_data_carries_the_parents(ball4):
    s = ball4.slice(normal=[0.3, 0, 0.2, 1], offset=0.1)
    quality = measures.cell_arrays(ball4)
    for kind, parent in s.cell_data["parent"].items():
        assert np.array_equal(s.cell_data["parent_volume"][kind], quality["volume"][parent])
        assert np.array_equal(
            s.cell_data["parent_radius_ratio"][kind], quality["radius_ratio"][parent]
        )
        rr = s.cell_data["radius_ratio"][kind]
        assert ((rr > 0) & (rr <= 1 + 1e-12)).all()
    assert np.allclose(s.ambient @ s.normal, s.offset)


def test_the_input_is_not_changed(ball4):
    points, cells = ball4.points.copy(), ball4.cells.copy()
    ball4.slice(3, 0.1, split=True)
    assert np.array_equal(points, ball4.points) and np.array_equal(cells, ball4.cells)


def test_bad_planes_are_refused(ball4, cube3):
    with pytest.raises(NdmeshError):
        ball4.slice(3, 0.1, normal=[0, 0, 0, 1])
    with pytest.raises(NdmeshError):
        ball4.slice(4, 0.1)
    with pytest.raises(NdmeshError):
        ball4.slice(normal=[0, 0, 0, 0], offset=0.0)
    with pytest.raises(NdmeshError):
        Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]]).slice(0, 0.5)
    assert cube3.slice(2, 7.0).volume() == 0.0


def test_cli_writes_a_pvd_that_pyvista_reads(ball4, tmp_path, capsys):
    pv = needs("pyvista")
    source, out = tmp_path / "ball.npz", tmp_path / "slices.pvd"
    ball4.write(source)
    assert main(["slice", str(source), "--axis", "3", "--n", "40", "-o", str(out)]) == 0
    assert "40 slices" in capsys.readouterr().out
    assert main(["slice", str(source), "--at=-0.41,0.1234,0.77", "-o", str(out)]) == 0
    reader = pv.PVDReader(str(out))
    assert reader.time_values == pytest.approx([-0.41, 0.1234, 0.77])
    quality = measures.cell_arrays(ball4)
    for t in reader.time_values:
        reader.set_active_time_value(t)
        grid, boundary = reader.read()
        assert set(grid.celltypes) == {pv.CellType.TETRA, pv.CellType.WEDGE}
        size = grid.compute_cell_sizes()["Volume"]
        assert (size > 0).all() and np.allclose(size, grid.cell_data["volume"])
        assert size.sum() == pytest.approx(ball4.slice(3, t).volume())
        parent = grid.cell_data["parent"]
        assert np.array_equal(grid.cell_data["parent_mean_ratio"], quality["mean_ratio"][parent])
        assert set(boundary.celltypes) == {pv.CellType.TRIANGLE} and boundary.n_cells > 0


def test_cli_refuses_bad_input(ball4, tmp_path, capsys):
    source = tmp_path / "ball.npz"
    ball4.write(source)
    for args in (["-o", str(tmp_path / "x.vtu")], ["--axis", "9"], ["--at", "0,a"],
                 ["--n", "0"]):  # fmt: skip
        assert main(["slice", str(source), *args]) == 2
        assert "error" in capsys.readouterr().err
    flat = tmp_path / "disk.npz"
    Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]]).write(flat)
    assert main(["slice", str(flat)]) == 2


def test_python_m_ndmesh_slice(cube3, tmp_path):
    source = tmp_path / "cube.npz"
    cube3.write(source)
    root = str(pathlib.Path(__file__).resolve().parent.parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, *sys.path])}
    done = subprocess.run(
        [sys.executable, "-m", "ndmesh", "slice", str(source), "--n", "3", "-q"],
        check=False, capture_output=True, text=True, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "cube_slices.pvd").exists()
    assert len(list((tmp_path / "cube_slices").glob("*.vtu"))) == 6
