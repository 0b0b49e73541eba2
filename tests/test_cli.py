"""The ndmesh command line, called through main() with return codes and captured output."""

import io as stdio
import itertools

import numpy as np
import pytest
from scipy.spatial import Delaunay
from stages import inverting_stage

import ndmesh
from ndmesh import io as nio
from ndmesh.cli import generate as generate_cmd
from ndmesh.cli import main
from ndmesh.mesh import Mesh
from ndmesh.simplices import oriented


def lattice_mesh(dim, n=3):
    g = np.linspace(0.0, 1.0, n)
    p = np.array(list(itertools.product(*[g] * dim)))
    p = p + 0.01 * np.sin(np.arange(p.size)).reshape(p.shape)
    return Mesh(p, oriented(p, Delaunay(p).simplices), {"h": 0.5, "converged": True})


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


# -- generate ---------------------------------------------------------------


def test_generate_disk(tmp_path, capsys):
    out_file = tmp_path / "disk.vtu"
    rc, out, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.2, "-o", out_file)
    assert rc == 0, err
    mesh = nio.read(out_file)
    assert mesh.dim == 2 and len(mesh.cells) > 50
    assert f"{len(mesh.points)} vertices" in out and f"{len(mesh.cells)} cells" in out
    assert "converged" in out
    # every point lies in the closed unit disk and the area approaches pi
    assert (np.linalg.norm(mesh.points, axis=1) <= 1 + 1e-9).all()
    assert 0.9 * np.pi < mesh.volumes().sum() <= np.pi


def test_generate_writes_npz_with_run_info(tmp_path, capsys):
    out_file = tmp_path / "sq.npz"
    rc, _, err = run(
        capsys, "generate", "box", "--dim", 2, "--h", 0.25, "--seed", 4, "-o", out_file
    )
    assert rc == 0, err
    mesh = nio.read(out_file)
    assert mesh.info["seed"] == 4 and mesh.info["h"] == 0.25
    assert mesh.volumes().sum() == pytest.approx(1.0)


def test_generate_default_output_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.3, "--quiet")
    assert rc == 0, err
    assert nio.read(tmp_path / "ball.vtu").dim == 2


def test_generate_quiet_prints_nothing(tmp_path, capsys):
    rc, out, err = run(
        capsys, "generate", "box", "--dim", 2, "--h", 0.3, "-q", "-o", tmp_path / "b.vtu"
    )
    assert rc == 0 and out == "" and err == ""


def test_generate_geometry_file(tmp_path, capsys):
    src = tmp_path / "shapes.py"
    src.write_text(
        "import ndmesh\n"
        "ring = ndmesh.Ball([0, 0], 1.0) - ndmesh.Ball([0, 0], 0.5)\n"
        "def square():\n"
        "    return ndmesh.Box([0, 0], [2, 1])\n"
        "def broken():\n"
        "    return 1 / 0\n"
        "number = 3\n"
    )
    rc, _, err = run(
        capsys, "generate", "--geometry", f"{src}:ring", "--h", 0.2, "-o", tmp_path / "r.msh"
    )
    assert rc == 0, err
    ring = nio.read(tmp_path / "r.msh")
    r = np.linalg.norm(ring.points, axis=1)
    assert r.min() >= 0.5 - 1e-6 and r.max() <= 1 + 1e-6
    rc, _, err = run(
        capsys, "generate", "--geometry", f"{src}:square", "--h", 0.3, "-o", tmp_path / "s.vtu"
    )
    assert rc == 0, err
    assert nio.read(tmp_path / "s.vtu").volumes().sum() == pytest.approx(2.0)
    for name, message in [
        ("broken", "ZeroDivisionError"),
        ("nope", "defines no 'nope'"),
        ("number", "not an ndmesh Geometry"),
    ]:
        rc, _, err = run(capsys, "generate", "--geometry", f"{src}:{name}", "--h", 0.3)
        assert rc == 2 and message in err, err
    rc, _, err = run(capsys, "generate", "--geometry", f"{src}:ring", "--dim", 3, "--h", 0.3)
    assert rc == 2 and "does not match" in err
    rc, _, err = run(capsys, "generate", "--geometry", tmp_path / "missing.py:x", "--h", 0.3)
    assert rc == 2 and "no such file" in err
    rc, _, err = run(capsys, "generate", "--geometry", "no_colon", "--h", 0.3)
    assert rc == 2 and "FILE.py:NAME" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["torus", "--dim", "2", "--h", "0.3"], "3 dimensions"),
        (["ball", "--dim", "5", "--h", "0.3"], "not --dim 5"),
        (["ball", "--dim", "4", "--h", "0.3", "-o", "x.vtu"], ".npz"),
        (["ball", "--h", "-1"], "positive"),
        (["ball", "--h", "0.3", "--max-iter", "0"], "--max-iter"),
        (["--h", "0.3"], "either a SHAPE"),
        (["ball", "--h", "0.3", "-o", "x.unknown"], "supported"),
        (["ball"], "--h"),  # argparse usage error
        (["sphere", "--h", "0.3"], "invalid choice"),
    ],
)
def test_generate_bad_input_returns_2(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, "generate", *argv)
    assert rc == 2 and message in err, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_progress_bar_on_a_terminal(tmp_path, capsys, monkeypatch):
    from rich.console import Console

    buf = stdio.StringIO()
    monkeypatch.setattr(
        generate_cmd, "_console", lambda: Console(file=buf, force_terminal=True, width=100)
    )
    rc, _, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.3, "-o", tmp_path / "b.vtu")
    assert rc == 0, err
    assert "meshing" in buf.getvalue() and "points" in buf.getvalue()
    buf.truncate(0)
    buf.seek(0)
    run(capsys, "generate", "ball", "--dim", 2, "--h", 0.3, "-q", "-o", tmp_path / "b.vtu")
    assert buf.getvalue() == ""


def test_generate_3d_shapes(tmp_path, capsys):
    for shape, volume in [("cylinder", np.pi * 0.25), ("ball", 4 / 3 * np.pi)]:
        path = tmp_path / f"{shape}.npz"
        rc, _, err = run(capsys, "generate", shape, "--h", 0.35, "--max-iter", 40, "-q", "-o", path)
        assert rc == 0, err
        mesh = nio.read(path)
        assert mesh.dim == 3
        assert 0.75 * volume < mesh.volumes().sum() < 1.05 * volume


def test_generate_reports_the_sliver_stage(tmp_path, capsys):
    path = tmp_path / "ball.npz"
    rc, out, err = run(capsys, "generate", "ball", "--h", 0.3, "-o", path)
    assert rc == 0, err
    report = nio.read(path).info["slivers"]
    line = next(x for x in out.splitlines() if x.startswith("slivers:"))
    assert f"-> {report['min_dihedral_after']:.1f}°" in line and f"{report['flips']} flips" in line
    rc, out, _ = run(capsys, "generate", "ball", "--h", 0.3, "--no-slivers", "-o", path)
    assert rc == 0 and "slivers:" not in out


# -- info ---------------------------------------------------------------------


def test_info(tmp_path, capsys):
    mesh = lattice_mesh(3)
    path = tmp_path / "m.npz"
    nio.write(path, mesh)
    rc, out, err = run(capsys, "info", path)
    assert rc == 0, err
    assert f"{len(mesh.points)} vertices, {len(mesh.cells)} tetrahedra" in out
    assert f"{len(mesh.boundary_facets())} facets" in out
    assert "3-D" in out and "converged=True" in out
    assert f"{mesh.volumes().sum():.6g}" in out


def test_info_4d_and_surface(tmp_path, capsys):
    nio.write(tmp_path / "m4.npz", lattice_mesh(4))
    rc, out, _ = run(capsys, "info", tmp_path / "m4.npz")
    assert rc == 0 and "4-simplices" in out
    nio.write(tmp_path / "s.stl", lattice_mesh(3))
    rc, out, _ = run(capsys, "info", tmp_path / "s.stl")
    assert rc == 0 and "closed" in out and "triangles" in out


def test_info_prints_a_quality_line(tmp_path, capsys):
    nio.write(tmp_path / "m.vtu", lattice_mesh(2))
    rc, out, _ = run(capsys, "info", tmp_path / "m.vtu")
    assert rc == 0 and "quality:" in out and "q min" in out


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("missing.vtu", None, "no such file"),
        ("bad.vtu", b"\x00garbage", "could not read"),
        ("bad.npz", b"garbage" * 20, "could not read"),
        ("x.txt", b"1 2 3", "supported"),
    ],
)
def test_info_bad_files_return_2(tmp_path, capsys, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    rc, _, err = run(capsys, "info", path)
    assert rc == 2 and message in err and "Traceback" not in err


# -- convert ------------------------------------------------------------------


def test_convert_round_trip_and_cell_data(tmp_path, capsys):
    mesh = lattice_mesh(3)
    marker = np.arange(len(mesh.cells), dtype=float)
    nio.write(tmp_path / "a.vtu", mesh, cell_data={"marker": marker})
    rc, out, err = run(capsys, "convert", tmp_path / "a.vtu", tmp_path / "b.npz")
    assert rc == 0, err
    assert "b.npz" in out
    rc, _, err = run(capsys, "convert", tmp_path / "b.npz", tmp_path / "c.msh")
    assert rc == 0, err
    back, data = nio.read(tmp_path / "c.msh", with_cell_data=True)
    np.testing.assert_array_equal(back.points, mesh.points)
    np.testing.assert_array_equal(back.cells, mesh.cells)
    np.testing.assert_array_equal(data["marker"], marker)
    if nio.quality_arrays(mesh):  # recomputed, when ndmesh.quality provides them
        assert "radius_ratio" in data
    rc, _, _ = run(capsys, "convert", "--no-quality", tmp_path / "b.npz", tmp_path / "d.vtu")
    assert rc == 0
    assert set(nio.read(tmp_path / "d.vtu", with_cell_data=True)[1]) == {"marker"}


def test_convert_any_dim_through_npz_and_surfaces(tmp_path, capsys):
    nio.write(tmp_path / "m4.npz", lattice_mesh(4))
    rc, _, _ = run(capsys, "convert", tmp_path / "m4.npz", tmp_path / "copy.npz")
    assert rc == 0
    np.testing.assert_array_equal(nio.read(tmp_path / "copy.npz").cells, lattice_mesh(4).cells)
    rc, _, err = run(capsys, "convert", tmp_path / "m4.npz", tmp_path / "m4.vtu")
    assert rc == 2 and ".npz" in err and not (tmp_path / "m4.vtu").exists()
    nio.write(tmp_path / "m3.vtu", lattice_mesh(3))
    rc, _, _ = run(capsys, "convert", tmp_path / "m3.vtu", tmp_path / "m3.stl")
    assert rc == 0
    assert len(nio.read_surface(tmp_path / "m3.stl")[1]) == len(lattice_mesh(3).boundary_facets())
    rc, _, err = run(capsys, "convert", tmp_path / "m3.vtu", tmp_path / "m3.xyz")
    assert rc == 2 and "supported" in err


# -- dispatcher ---------------------------------------------------------------


def test_help_version_and_usage_never_exit(capsys):
    rc, out, _ = run(capsys, "--help")
    assert rc == 0 and "generate" in out and "convert" in out and "info" in out
    rc, out, _ = run(capsys, "--version")
    assert rc == 0 and ndmesh.__version__ in out
    rc, _, err = run(capsys)
    assert rc == 2 and "usage" in err
    rc, _, err = run(capsys, "frobnicate")
    assert rc == 2 and "invalid choice" in err


def test_missing_subcommand_module_is_skipped(tmp_path, capsys, monkeypatch):
    from ndmesh import cli

    monkeypatch.setitem(cli.COMMANDS, "later", "ndmesh.cli.not_written_yet")
    nio.write(tmp_path / "m.vtu", lattice_mesh(2))
    rc, out, _ = run(capsys, "info", tmp_path / "m.vtu")
    assert rc == 0 and "triangles" in out
    rc, _, err = run(capsys, "later")
    assert rc == 2 and "invalid choice" in err


def test_quality_subcommand_is_registered(capsys):
    rc, out, _ = run(capsys, "quality", "--help")
    assert rc == 0 and "usage" in out


def test_generate_reports_non_convergence(tmp_path, capsys):
    rc, out, err = run(
        capsys,
        "generate",
        "ball",
        "--dim",
        2,
        "--h",
        0.2,
        "--max-iter",
        2,
        "-o",
        tmp_path / "b.vtu",
    )
    assert rc == 0
    assert "converged: no" in out and "warning" in err
    assert nio.read(tmp_path / "b.vtu").dim == 2


def test_generate_refuses_an_invalid_mesh_unless_allowed(tmp_path, capsys, monkeypatch):
    from ndmesh.improve import STAGES

    monkeypatch.setitem(STAGES, "polish2d", inverting_stage)
    out = tmp_path / "b.vtu"
    rc, _, err = run(capsys, "generate", "box", "--dim", 2, "--h", 0.3, "-o", out)
    assert rc == 2 and "oriented" in err and not out.exists()
    rc, _, err = run(capsys, "generate", "box", "--dim", 2, "--h", 0.3, "-q", "--allow-invalid", "-o", out)
    assert rc == 0 and out.exists()
    assert "warning" in err and "oriented" in err  # -q keeps the warning
