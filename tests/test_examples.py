"""Every script in examples/ runs and writes a valid mesh."""

import pathlib
import runpy

import pytest

import ndmesh

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(script), run_name="__main__")
    written = [p for p in tmp_path.iterdir() if p.suffix in (".vtu", ".npz")]
    assert written, "the example wrote no mesh"
    for path in written:
        mesh = ndmesh.read(path)
        assert len(mesh.cells) > 0 and (mesh.volumes() > 0).all()


def test_there_are_examples():
    assert len(EXAMPLES) >= 8
