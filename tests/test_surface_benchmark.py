"""The surface benchmark's measures (benchmarks/surface_fidelity.py) and its table, on exact shapes."""

import numpy as np
import pytest
from scipy.spatial import Delaunay
from surface_shapes import cube, icosphere

import ndmesh
from benchmarks import surface_fidelity as sf
from benchmarks import surfaces


@pytest.fixture(scope="module")
def sphere():
    v, f = icosphere(2)
    return v, f, ndmesh.Surface(v, f)


@pytest.fixture(scope="module")
def unit_cube():
    """The unit cube as a surface, and as the cone of its triangles from its centre."""
    s = ndmesh.Surface(*cube(n=2))
    p = np.vstack([s.vertices, [[0.5, 0.5, 0.5]]])
    return s, p, np.c_[s.faces[:, [0, 2, 1]], np.full(len(s.faces), len(s.vertices))]


def test_identical_surfaces_are_zero_apart(sphere):
    v, f, s = sphere
    d = sf.hausdorff(v, f, s, spacing=0.05)
    assert d["hausdorff"] < 1e-12


@pytest.mark.parametrize("shift", [[0.05, 0, 0], [0.02, -0.03, 0.01]])
def test_a_shifted_sphere_is_the_shift_apart(sphere, shift):
    v, f, s = sphere
    d = sf.hausdorff(v + shift, f, s, spacing=0.05)
    # a convex polyhedron and its translate: each one-sided distance is the shift
    assert d["mesh_to_input"] == pytest.approx(np.linalg.norm(shift), rel=1e-9)
    assert d["input_to_mesh"] == pytest.approx(np.linalg.norm(shift), rel=1e-9)


def test_the_volume_error_of_an_exact_cube_is_zero(unit_cube):
    s, p, c = unit_cube
    assert abs(sf.volume_error(p, c, s.volume)) < 1e-12
    assert sf.volume_error(p * [1, 1, 1.01], c, s.volume) == pytest.approx(0.01)


def test_the_exact_cube_measures_valid_and_on_its_edges(unit_cube):
    s, p, c = unit_cube
    for cells in (c, c[:, [1, 0, 2, 3]]):  # either orientation convention
        r = sf.measured(p, cells, s, h=0.5)
        assert r["valid"] and not r["failed"]
        assert r["fidelity"]["hausdorff"] < 1e-12 and abs(r["volume_error"]) < 1e-12
        assert r["features"]["hausdorff"] < 1e-12 and r["features"]["sharp_edges"] == 24
        assert r["features"]["input_to_edges"] < 1e-12
    grown = 0.5 + 1.04 * (p - 0.5)  # the cube [-0.02, 1.02]^3
    f = sf.measured(grown, c, s, h=0.5)["features"]
    assert f["input_to_mesh"] == pytest.approx(0.02 * np.sqrt(2), rel=1e-9)  # edge to edge
    assert f["input_to_edges"] == pytest.approx(0.02 * np.sqrt(2), rel=1e-9)
    assert f["mesh_to_input"] == pytest.approx(0.02 * np.sqrt(3), rel=1e-9)  # corner to corner


def test_segments_are_cut_within_each_edge():
    pts = np.array([[0, 0, 0], [1, 0, 0], [5, 5, 5], [5, 5, 6.5]], float)
    q, pieces = sf._pieces(pts, np.array([[0, 1], [2, 3]]), 0.3)
    lengths = np.linalg.norm(q[pieces[:, 1]] - q[pieces[:, 0]], axis=1)
    assert lengths.max() <= 0.3 + 1e-12 and lengths.sum() == pytest.approx(2.5)


def test_a_quick_run_writes_its_table(tmp_path, capsys):
    folder = tmp_path / "models"
    folder.mkdir()
    ndmesh.generate(ndmesh.Box([0, 0, 0], [1, 1, 1]), 0.3).write(folder / "cube.stl")
    out = tmp_path / "table.md"
    assert surfaces.main([str(folder), "--tools", "ndmesh", "--quick", "--timeout", "120", "--out", str(out)]) == 0
    capsys.readouterr()
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# Surface files") and "python -m benchmarks.surfaces" in text
    row = next(line for line in text.splitlines() if line.startswith("| cube.stl | ndmesh |"))
    assert "| ok" in row and "| ✓ |" in row


def test_the_scale_benchmark_splits_into_the_same_closed_surface(sphere):
    from benchmarks import surface_scale

    v, f, s = sphere
    v4, f4 = surface_scale.split(v, f)
    assert len(f4) == 4 * len(f) and len(v4) == len(v) + len(f) * 3 // 2  # one new vertex per edge
    t = ndmesh.Surface(v4, f4)
    assert t.volume == pytest.approx(s.volume, rel=1e-12) and t.area == pytest.approx(s.area, rel=1e-12)
    assert (t.report["non_manifold_edges"], t.report["shells"], t.report["vertices_merged"]) == (0, 1, 0)
