"""The README's Python quick start runs as written."""

import pathlib
import re

import ndmesh

README = pathlib.Path(__file__).parent.parent / "README.md"


def test_quick_start_runs(tmp_path, monkeypatch, capsys):
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has no Python quick start"
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "ball.vtu").exists() and (tmp_path / "ball4.npz").exists()
    back = ndmesh.read(tmp_path / "ball4.npz")
    assert back.dim == 4 and (back.volumes() > 0).all()
