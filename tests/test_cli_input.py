"""Bad command-line input: one line on stderr, status 2, and no file harmed."""

import os
import re
import signal
from pathlib import Path

import numpy as np
import pytest
from hostile_files import tetra_ply
from surface_shapes import cube

from ndmesh import io as nio
from ndmesh.cli import main
from ndmesh.mesh import Mesh

TET = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3]])


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(rc, err):
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ball", "--h", "0.3", "--seed", "-1"], "--seed"),
        (["ball", "--h", "0.3", "--seed", "1.5"], "--seed"),
        (["ball", "--h", "0.3", "--seed", "x"], "--seed"),
        (["ball", "--h", "0.3", "--max-iter", "ten"], "--max-iter"),
        (["ball", "--h", "0.3", "--max-iter", "0"], "--max-iter"),
        (["ball", "--h", "abc"], "--h"),
        (["ball", "--h", "nan"], "--h"),
        (["ball", "--h", "inf"], "--h"),
        (["ball"], "--h"),
        (["ball", "--h", "0.3", "--feature-angle", "nan"], "--feature-angle"),
        (["ball", "--h", "0.3", "--feature-angle", "500"], "--feature-angle"),
        (["ball", "--h", "0.3", "--dim", "two"], "--dim"),
        (["ball", "--h", "0.3", "--bogus"], "unrecognized"),
    ],
)
def test_generate_input_errors_are_one_line(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, "generate", *argv)
    one_line_error(rc, err)
    assert message in err and out == ""
    assert list(tmp_path.iterdir()) == []


def test_a_tiny_h_on_a_surface_is_one_line(tmp_path, capsys):
    """A cube STL at h=1e-8 died with a 30-line traceback at 2.6 GB RSS."""
    stl = tmp_path / "cube.stl"
    _stl(stl, *cube(2))
    rc, _, err = run(capsys, "generate", "--surface", stl, "--h", "1e-8", "-o", tmp_path / "x.vtu")
    one_line_error(rc, err)
    assert "max_points" in err and not (tmp_path / "x.vtu").exists()


def _stl(path, v, f):
    with open(path, "w") as out:
        out.write("solid s\n")
        for tri in v[f]:
            out.write(" facet normal 0 0 0\n  outer loop\n")
            out.writelines(f"   vertex {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in tri)
            out.write("  endloop\n endfacet\n")
        out.write("endsolid s\n")


def test_usage_errors_are_one_line(capsys):
    for argv in ([], ["frobnicate"], ["convert"]):
        rc, _, err = run(capsys, *argv)
        one_line_error(rc, err)
        assert "usage" in err


def test_help_warns_that_geometry_runs_code(capsys):
    rc, out, _ = run(capsys, "generate", "--help")
    assert rc == 0
    text = " ".join(out.split())
    assert "--geometry" in text and "RUNS the file's Python code" in text


@pytest.mark.parametrize("page", ["README.md", "docs/cli.md"])
def test_the_docs_warn_that_geometry_runs_code(page):
    """Issue 26: the README and the docs did not say that ``--geometry`` executes the file."""
    root = Path(__file__).resolve().parents[1]
    text = " ".join((root / page).read_text().split())
    assert "--geometry" in text and re.search(r"runs (the file's|its) code", text, re.IGNORECASE)


@pytest.mark.parametrize("code", ["0", "1", "'bye'", ""])
def test_geometry_file_that_exits_is_an_input_error(tmp_path, capsys, code):
    src = tmp_path / "shapes.py"
    src.write_text(f"import sys\nsys.exit({code})\n")
    rc, _, err = run(capsys, "generate", "--geometry", f"{src}:domain", "--h", 0.3)
    one_line_error(rc, err)
    assert "sys.exit" in err and f"{src}:2" in err


def test_geometry_function_that_exits_is_an_input_error(tmp_path, capsys):
    src = tmp_path / "shapes.py"
    src.write_text("import sys\n\ndef domain():\n    sys.exit(3)\n")
    rc, _, err = run(capsys, "generate", "--geometry", f"{src}:domain", "--h", 0.3)
    one_line_error(rc, err)
    assert f"{src}:4" in err


def test_multiline_error_messages_are_joined(tmp_path, capsys):
    src = tmp_path / "shapes.py"
    src.write_text("raise ValueError('first\\nsecond')\n")
    rc, _, err = run(capsys, "generate", "--geometry", f"{src}:domain", "--h", 0.3)
    one_line_error(rc, err)
    assert "first second" in err


@pytest.mark.parametrize("suffix", [".ply", ".stl"])
def test_generate_refuses_to_overwrite_its_surface(tmp_path, capsys, suffix):
    """``generate --surface cube.stl -o cube.stl`` overwrote its input (issue 26)."""
    surface = tmp_path / f"tet{suffix}"
    if suffix == ".ply":
        surface.write_bytes(tetra_ply())
    else:
        _stl(surface, *cube(2))
    before = surface.read_bytes()
    for output in (surface, tmp_path / "." / surface.name):
        rc, _, err = run(capsys, "generate", "--surface", surface, "--h", 0.3, "-o", output)
        one_line_error(rc, err)
        assert "--force" in err
    link = tmp_path / f"link{suffix}"
    link.symlink_to(surface)
    rc, _, err = run(capsys, "generate", "--surface", surface, "--h", 0.3, "-o", link)
    one_line_error(rc, err)
    assert surface.read_bytes() == before


def test_generate_refuses_to_overwrite_its_geometry_file(tmp_path, capsys):
    src = tmp_path / "shapes.py"
    src.write_text("import ndmesh\ndomain = ndmesh.Ball([0, 0], 1.0)\n")
    rc, _, err = run(capsys, "generate", "--geometry", f"{src}:domain", "--h", 0.3, "-o", src)
    one_line_error(rc, err)
    assert "--geometry" in err and "import ndmesh" in src.read_text()


def test_convert_refuses_in_place_unless_forced(tmp_path, capsys):
    path = tmp_path / "tet.npz"
    nio.write(path, TET)
    before = path.read_bytes()
    rc, _, err = run(capsys, "convert", path, path)
    one_line_error(rc, err)
    assert path.read_bytes() == before
    rc, _, err = run(capsys, "convert", path, path, "--force", "-q")
    assert rc == 0, err
    np.testing.assert_array_equal(nio.read(path).cells, TET.cells)


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_a_write_removes_the_temp_file(tmp_path, capsys, monkeypatch, signum,
                                                        status):
    source, target = tmp_path / "tet.npz", tmp_path / "tet.vtu"
    nio.write(source, TET)
    target.write_bytes(b"the old file")
    reader = nio.FORMATS[".vtu"][0]
    seen = []

    def killed_midway(path, mesh, cell_data, **options):
        with open(path, "wb") as f:
            f.write(b"half a file")
        seen.append(os.path.basename(path))
        os.kill(os.getpid(), signum)

    monkeypatch.setitem(nio.FORMATS, ".vtu", (reader, killed_midway))
    handler = signal.getsignal(signal.SIGTERM)
    # A process started in the background (nohup, `&`) ignores SIGINT, and Python then installs
    # no KeyboardInterrupt handler; Ctrl-C in a terminal reaches one that has it.
    interactive = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        rc, _, err = run(capsys, "convert", source, target, "--force")
    finally:
        signal.signal(signal.SIGINT, interactive)
    assert rc == status and len(err.strip().splitlines()) == 1, err
    assert seen and seen[0].startswith(".tet.tmp")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tet.npz", "tet.vtu"]
    assert target.read_bytes() == b"the old file"
    assert signal.getsignal(signal.SIGTERM) is handler
