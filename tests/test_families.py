"""The shape-family benchmark (benchmarks/families.py): its facts, and a quick run."""

import ndmesh
import numpy as np
import pytest
from benchmarks import families


def test_crease_angle_of_a_wedge():
    a = np.radians(30)
    leaves = [
        ndmesh.Box([-1, -1, -1], [1, 1, 1]),
        ndmesh.HalfSpace([0, -1, 0], 0),
        ndmesh.HalfSpace([-np.sin(a), np.cos(a), 0], 0),
    ]
    wedge = leaves[0] & leaves[1] & leaves[2]
    assert families.crease_angle(wedge, leaves, np.random.default_rng(0)) == pytest.approx(30, abs=1)


def test_exact_volumes():
    boxes = [(np.zeros(3), np.ones(3)), (np.array([0.5, 0, 0]), np.array([2.0, 0.5, 0.5]))]
    union = ndmesh.Box(*boxes[0]) | ndmesh.Box(*boxes[1])
    assert families._box_volume(union, boxes) == pytest.approx(1 + 0.25)
    cube = np.vstack([np.eye(3), -np.eye(3)])
    assert families._polytope_volume(cube, np.ones(6)) == pytest.approx(8)


def test_targets():
    assert families.target_angle(3, 90) == 25
    assert families.target_angle(3, 30) == pytest.approx(12)
    assert families.target_angle(4, 5) == 10


def test_timeout_is_an_outcome():
    r = families.run("csg4", 0, quick=True, timeout=0.5)
    assert r["status"] == "timeout" and families.verdict(4, r) == ["timeout"]


def test_quick_run(tmp_path, capsys):
    out = tmp_path / "results.md"
    assert families.main(["--quick", "--families", "slanted", "lblock", "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert text.startswith("# ndmesh shape families")
    assert "--quick --families slanted lblock" in text
    rows = [ln for ln in text.splitlines() if ln.startswith(("| slanted |", "| lblock |"))]
    assert len(rows) == 4  # one run and one summary row each
    assert all("| ok" in ln for ln in rows[:2])
