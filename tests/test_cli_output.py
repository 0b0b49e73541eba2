"""What the command line prints besides its results: a progress bar through every stage,
``-v`` and ``-q``, each warning once, and the extras a writer needs checked before meshing."""

import io as stdio
import re
import sys

import numpy as np
import pytest
from rich.console import Console
from stages import inverting_stage

import ndmesh
from ndmesh import io as nio
from ndmesh.cli import generate as generate_cmd
from ndmesh.cli import main
from ndmesh.cli.output import STAGE_LABELS
from ndmesh.settings import Settings


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def terminal(monkeypatch):
    """Make ``generate`` draw its bar into a string, as on a terminal."""
    buf = stdio.StringIO()
    monkeypatch.setattr(
        generate_cmd, "_console", lambda: Console(file=buf, force_terminal=True, width=120)
    )
    return buf


@pytest.mark.parametrize("dim", [2, 3])
def test_the_progress_bar_names_every_stage(tmp_path, capsys, monkeypatch, dim):
    buf = terminal(monkeypatch)
    rc, _, err = run(capsys, "generate", "ball", "--dim", dim, "--h", 0.4, "-o", tmp_path / "b.npz")
    assert rc == 0, err
    shown = buf.getvalue()
    for name in ["lattice", "loop", "final", *Settings.for_dim(dim).stages, "checks", "groups"]:
        assert STAGE_LABELS[name] in shown, name
    max_iter = Settings.for_dim(dim).max_iter
    assert re.search(rf"\b1/{max_iter}\b", shown)  # the loop counts its iterations


def test_the_bar_is_off_with_quiet_and_off_a_terminal(tmp_path, capsys, monkeypatch):
    buf = terminal(monkeypatch)
    run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-q", "-o", tmp_path / "b.npz")
    assert buf.getvalue() == ""
    monkeypatch.setattr(generate_cmd, "_console", lambda: Console(file=buf, force_terminal=False))
    run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-o", tmp_path / "b.npz")
    assert buf.getvalue() == ""


def test_verbose_prints_each_stage_as_it_starts(tmp_path, capsys):
    rc, out, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-v", "-o", tmp_path / "b.npz")
    assert rc == 0, err
    lines = [line for line in err.splitlines() if "stage:" in line]
    assert [line.rsplit("stage: ", 1)[1] for line in lines] == [
        "lattice", "loop", "final", "polish2d", "checks", "groups"
    ]
    assert "vertices" in out  # the summary stays
    rc, _, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-o", tmp_path / "b.npz")
    assert rc == 0 and "stage:" not in err


def test_very_verbose_adds_the_debug_records(tmp_path, capsys):
    _, _, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-v", "-o", tmp_path / "b.npz")
    _, _, err2 = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-vv", "-o", tmp_path / "b.npz")
    assert "lattice:" not in err and "lattice:" in err2  # "lattice: n points" is DEBUG


@pytest.mark.parametrize("quiet", [[], ["-q"]])
def test_a_convergence_warning_prints_once_even_with_quiet(tmp_path, capsys, quiet):
    argv = ["generate", "ball", "--dim", 2, "--h", 0.2, "--max-iter", 2, *quiet, "-o", tmp_path / "b.npz"]
    rc, out, err = run(capsys, *argv)
    assert rc == 0
    warnings = [line for line in err.splitlines() if line.startswith("ndmesh: warning:")]
    assert len(warnings) == 1 and "without converging" in warnings[0]
    assert (out == "") == bool(quiet)


def test_an_invalid_mesh_warning_prints_with_quiet(tmp_path, capsys, monkeypatch):
    from ndmesh.improve import STAGES

    monkeypatch.setitem(STAGES, "polish2d", inverting_stage)
    argv = ["generate", "box", "--dim", 2, "--h", 0.3, "-q", "--allow-invalid", "-o", tmp_path / "b.npz"]
    rc, out, err = run(capsys, *argv)
    assert rc == 0 and out == ""
    assert err.count("ndmesh: warning:") == 1 and "oriented" in err


def test_verbose_and_quiet_exclude_each_other(tmp_path, capsys):
    rc, _, err = run(capsys, "generate", "ball", "--h", 0.4, "-v", "-q", "-o", tmp_path / "b.npz")
    assert rc == 2 and "not allowed with" in err and not (tmp_path / "b.npz").exists()


def test_the_handler_is_gone_after_the_command(tmp_path, capsys):
    import logging

    before = list(logging.getLogger("ndmesh").handlers), logging.getLogger("ndmesh").level
    run(capsys, "generate", "ball", "--dim", 2, "--h", 0.4, "-v", "-o", tmp_path / "b.npz")
    assert (list(logging.getLogger("ndmesh").handlers), logging.getLogger("ndmesh").level) == before


def test_size_is_another_name_for_h(tmp_path, capsys):
    run(capsys, "generate", "ball", "--dim", 2, "--h", 0.3, "-q", "-o", tmp_path / "a.npz")
    run(capsys, "generate", "ball", "--dim", 2, "--size", 0.3, "-q", "-o", tmp_path / "b.npz")
    a, b = nio.read(tmp_path / "a.npz"), nio.read(tmp_path / "b.npz")
    assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)
    rc, out, _ = run(capsys, "generate", "--help")
    assert rc == 0 and "--size" in out and "mesh size" in out


def test_xdmf_without_h5py_fails_before_meshing(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "h5py", None)  # as if it were not installed

    def never(*args, **kwargs):
        raise AssertionError("meshing started")

    monkeypatch.setattr("ndmesh.pipeline.generate", never)
    out = tmp_path / "b.xdmf"
    rc, _, err = run(capsys, "generate", "ball", "--dim", 2, "--h", 0.3, "-o", out)
    assert rc == 2 and "h5py" in err and "ndmesh[xdmf]" in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_check_writable_names_the_extra(tmp_path, monkeypatch):
    from ndmesh.errors import MissingDependencyError

    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(MissingDependencyError, match=r"ndmesh\[xdmf\]"):
        nio.check_writable(tmp_path / "m.xdmf", 3)
    assert nio.check_writable(tmp_path / "m.vtu", 3) == ".vtu"  # the others need nothing


def test_reading_xdmf_without_h5py_names_the_extra(tmp_path, monkeypatch):
    from ndmesh.errors import MissingDependencyError

    path = tmp_path / "m.xdmf"
    path.write_text("<Xdmf/>")
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(MissingDependencyError, match=r"ndmesh\[xdmf\]"):
        nio.read(path)


@pytest.mark.parametrize("option, module", [("--plot", "matplotlib"), ("--picture", "pyvista")])
def test_quality_outputs_without_their_extra_fail_before_the_table(tmp_path, capsys, monkeypatch,
                                                                   option, module):
    nio.write(tmp_path / "m.npz", ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.5))
    monkeypatch.setitem(sys.modules, module, None)  # as if it were not installed
    rc, out, err = run(capsys, "quality", tmp_path / "m.npz", option, tmp_path / "q.png")
    assert rc == 2 and module in err and "ndmesh[viz]" in err
    assert out == "" and not (tmp_path / "q.png").exists()
