"""The README's Python quick start and the Python in the docs pages run as written."""

import pathlib
import re

import pytest
from extras import EXTRAS, needs

import ndmesh

ROOT = pathlib.Path(__file__).parent.parent
README = ROOT / "README.md"
PAGES = sorted((ROOT / "docs").rglob("*.md"))
PYTHON = re.compile(r"^```python[^\n]*\n(.*?)^```", flags=re.S | re.M)


def python_blocks(path):
    return PYTHON.findall(path.read_text(encoding="utf-8"))


def test_quick_start_runs(tmp_path, monkeypatch, capsys):
    blocks = python_blocks(README)
    assert blocks, "the README has no Python quick start"
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "ball.vtu").exists() and (tmp_path / "ball4.npz").exists()
    back = ndmesh.read(tmp_path / "ball4.npz")
    assert back.dim == 4 and (back.volumes() > 0).all()


def test_the_guide_has_python():
    assert sum(len(python_blocks(p)) for p in PAGES) >= 8


@pytest.mark.parametrize(
    "page", [p for p in PAGES if python_blocks(p)], ids=lambda p: p.relative_to(ROOT).as_posix()
)
def test_docs_page_runs(page, tmp_path, monkeypatch, capsys):
    """A page's blocks run in order in one namespace, in an empty folder, like a notebook."""
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__main__"}
    blocks = python_blocks(page)
    for module in EXTRAS:  # a page that uses an extra's module skips without it
        uses = rf"^\s*(import|from) {module}\b" + ("|pyvista" if module == "pyvista" else "")
        if any(re.search(uses, block, re.M) for block in blocks):
            needs(module)
    for k, block in enumerate(blocks, 1):
        exec(compile(block, f"{page.relative_to(ROOT)} (Python block {k})", "exec"), namespace)  # noqa: S102
