"""Every script in examples/ runs and writes a valid mesh."""

import pathlib
import runpy

import numpy as np
import pytest

import ndmesh

FOLDER = pathlib.Path(__file__).parent.parent / "examples"
EXAMPLES = sorted(FOLDER.glob("*.py"))
# Examples that need an optional package: script stem -> (module, the extra that has it).
NEEDS = {"poisson_skfem": ("skfem", "test")}


def _needs(script):
    if script.stem in NEEDS:
        module, extra = NEEDS[script.stem]
        reason = f"{script.name} needs {module}: the {extra} extra (pip install 'ndmesh[{extra}]')"
        pytest.importorskip(module, reason=reason)


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path, monkeypatch, capsys):
    _needs(script)
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(script), run_name="__main__")
    written = [p for p in tmp_path.iterdir() if p.suffix in (".vtu", ".npz")]
    assert written, "the example wrote no mesh"
    for path in written:
        mesh = ndmesh.read(path)
        assert len(mesh.cells) > 0 and (mesh.volumes() > 0).all()


def test_there_are_examples():
    assert len(EXAMPLES) >= 8


def test_poisson_example_converges_at_second_order(tmp_path):
    """P1 on the named groups: the L2 error falls like h^2 and the H1 error like h."""
    script = FOLDER / "poisson_skfem.py"
    _needs(script)
    solve = runpy.run_path(str(script))["solve"]
    runs = [solve(h, path=str(tmp_path / f"p{i}.msh")) for i, h in enumerate((0.1, 0.05, 0.025))]
    log_h = np.log([r["h"] for r in runs])
    l2_rate = np.polyfit(log_h, np.log([r["l2"] for r in runs]), 1)[0]
    h1_rate = np.polyfit(log_h, np.log([r["h1"] for r in runs]), 1)[0]
    assert l2_rate >= 1.8 and h1_rate >= 0.9
    for r in runs:  # both groups are there, and only they
        assert set(r["mesh"].boundary_groups) == {"outer", "hole"}
