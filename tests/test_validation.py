"""The validation harness: quick mode end to end, its pieces, and ndmesh's lead on the small cases."""

import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from extras import needs

from validation import cases, fidelity, harness, tables
from validation.cli import main as validation_main

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One quick-mode run (the CI cases), shared by the tests below."""
    needs("matplotlib")  # the report's histograms
    out = tmp_path_factory.mktemp("validation")
    assert validation_main(["--quick", "--out", str(out), "--timeout", "60"]) == 0
    with open(out / "results.json", encoding="utf-8") as f:
        return out, json.load(f)


def _rows(case):
    return {r["tool"]: r for r in case["rows"]}


# --- the report -------------------------------------------------------------


def test_quick_mode_writes_report_json_and_plots(quick):
    out, results = quick
    names = [c.name for c in cases.QUICK]
    assert [c["name"] for c in results["cases"]] == names
    text = (out / "REPORT.md").read_text(encoding="utf-8")
    for case in results["cases"]:
        assert f"## {case['title']}" in text
        png = out / f"{case['name']}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        import matplotlib.image

        assert matplotlib.image.imread(png).ndim == 3
        assert f"({case['name']}.png)" in text
        # every tool of the case has a row, and a row is ok, failed or not installed
        assert [r["tool"] for r in case["rows"]] == list(cases.Case(case["shape"], case["h"]).tools)
        for r in case["rows"]:
            assert r["status"] in ("ok", "failed", "not installed")
            assert r["status"] == "ok" or r["reason"]
    for key in ("date", "command", "machine", "versions"):
        assert results["meta"][key]
    assert "AGPL-3.0" in text and "MPL-2.0" in text


def test_report_tables_parse(quick):
    out, results = quick
    text = (out / "REPORT.md").read_text(encoding="utf-8")
    header = "| tool | " + " | ".join(h for _, h, _, _ in tables.COLUMNS) + " | status |"
    blocks = text.split(header)[1:]
    assert len(blocks) == len(results["cases"])
    for block, case in zip(blocks, results["cases"]):
        lines = block.strip().splitlines()
        rows = [line for line in lines[1 : 1 + len(case["rows"])]]
        assert all(line.startswith("| ") and line.count(" | ") == len(tables.COLUMNS) + 1 for line in rows)
        ok = [r for r in case["rows"] if r["status"] == "ok"]
        if ok:  # every ranked column has a bold best value
            ranked = sum(rule is not None for *_, rule in tables.COLUMNS)
            assert block.split("\n\n")[0].count("**") >= 2 * ranked


def test_report_only_redraws_through_ndmesh_compare(quick, tmp_path):
    from ndmesh.cli import main as ndmesh_main

    out, results = quick
    (tmp_path / "results.json").write_text(json.dumps(results), encoding="utf-8")
    assert ndmesh_main(["compare", "--report-only", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "REPORT.md").read_text(encoding="utf-8") == (out / "REPORT.md").read_text(encoding="utf-8")


def test_peer_counts_are_calibrated_or_every_run_is_recorded(quick):
    _, results = quick
    for case in results["cases"]:
        for r in case["rows"]:
            if r["status"] == "ok" and not r["tool"].startswith("ndmesh"):
                inside = abs(r["cells_ratio"] - 1) <= harness.TOLERANCE
                assert inside or len(r["runs"]) >= 2, (case["name"], r["tool"], r["runs"])


# --- what ndmesh must keep against the peers (issue 6) ----------------------


def _three_d(results):
    return [c for c in results["cases"] if c["dim"] == 3]


def _ndmesh(case, tool="ndmesh"):
    row = _rows(case)[tool]
    assert row["status"] == "ok", f"{tool} failed on {case['name']}: {row['reason']}"
    return row


def test_ndmesh_meshes_every_quick_case(quick):
    _, results = quick
    for case in results["cases"]:
        nd = _ndmesh(case)
        assert nd["inverted_after_orienting"] == 0 and nd["zero_volume"] == 0


def test_ndmesh_min_dihedral_beats_tetgen(quick):
    _, results = quick
    for case in _three_d(results):
        rows = _rows(case)
        if rows["tetgen"]["status"] != "ok":
            pytest.skip(f"TetGen: {rows['tetgen']['reason']}")
        assert _ndmesh(case)["dihedral_min"] > rows["tetgen"]["dihedral_min"], case["name"]


def test_ndmesh_mean_q_at_least_every_peer(quick):
    # 3-D only: in 2-D gmsh's Frontal-Delaunay is a near-ideal peer (see REPORT.md)
    _, results = quick
    for case in _three_d(results):
        rows = _rows(case)
        for tool, r in rows.items():
            if tool != "ndmesh" and r["status"] == "ok":
                assert _ndmesh(case)["q_mean"] >= r["q_mean"], (case["name"], tool)


def test_ndmesh_volume_error_within_twice_the_best_peer(quick):
    _, results = quick
    for case in _three_d(results):
        rows = _rows(case)
        peers = [abs(r["volume_error"]) for t, r in rows.items() if t != "ndmesh" and r["status"] == "ok"]
        if peers:
            assert abs(_ndmesh(case)["volume_error"]) <= 2 * min(peers) + 1e-12, case["name"]


def test_4d_sliver_removal_does_not_worsen_the_worst_cell(quick):
    _, results = quick
    for case in (c for c in results["cases"] if c["dim"] == 4):
        assert _ndmesh(case)["dihedral_min"] >= _ndmesh(case, "ndmesh-baseline")["dihedral_min"]


# --- pieces -----------------------------------------------------------------


def test_point_simplex_distance_matches_brute_force():
    rng = np.random.default_rng(1)
    for k in (2, 3, 4):  # segment, triangle, tetrahedron in 4-D
        d = 4 if k == 4 else 3
        V = rng.standard_normal((200, k, d))
        x = 2 * rng.standard_normal((200, d))
        got = fidelity.point_simplex_distance(x, V)
        w = rng.dirichlet(np.ones(k), size=20000)  # dense points of each simplex
        brute = np.array([np.linalg.norm(w @ V[i] - x[i], axis=1).min() for i in range(200)])
        assert np.all(got <= brute + 1e-12)
        assert np.all(got >= brute - 0.05 * np.linalg.norm(V, axis=2).max(axis=1))


def test_hausdorff_of_inscribed_octahedron():
    # every vertex on the unit sphere; the farthest points are the face centres
    points = np.vstack([np.eye(3), -np.eye(3)])
    faces = np.array([[a, b, c] for a in (0, 3) for b in (1, 4) for c in (2, 5)])
    case = cases.Case("ball", 0.05)
    out = fidelity.hausdorff(
        points, faces, exact_samples=cases.exact_surface_samples(case, 0.01), spacing=0.01,
        sdf=lambda p: np.linalg.norm(p, axis=1) - 1,
    )
    exact = 1 - 1 / math.sqrt(3)
    assert out["mesh_to_exact"] == pytest.approx(exact, rel=1e-6)
    assert out["exact_to_mesh"] == pytest.approx(exact, rel=1e-3)
    assert out["hausdorff"] == max(out["mesh_to_exact"], out["exact_to_mesh"])


@pytest.mark.parametrize("shape", ["ball", "cube", "cube-minus-ball", "torus", "disk", "square-hole", "ball4", "ball4-minus-ball"])
def test_exact_surface_samples_lie_on_the_surface(shape):
    case = cases.Case(shape, 0.2)
    x = cases.exact_surface_samples(case, 0.1)
    assert x.shape[1] == case.dim and len(x) > 50
    assert np.abs(cases.domain(case).distance(x)).max() < 1e-12


def test_boundary_polygon_and_exact_volumes():
    for shape in ("disk", "square-hole"):
        points, segs, holes = cases.boundary_polygon(cases.Case(shape, 0.1))
        assert np.abs(cases.domain(cases.Case(shape, 0.1)).distance(points)).max() < 1e-12
        assert np.all(np.bincount(segs.ravel()) == 2)  # closed loops
    assert cases.exact_volume(cases.Case("torus", 0.1)) == pytest.approx(2 * math.pi**2 * 0.16)


def test_the_nut_has_a_volume():
    needs("pyvista")  # nut.ply comes with pyvista's examples
    assert cases.exact_volume(cases.Case("nut", 2.5)) > 0


FAKE_TOOL = '''
import os, time
def mesh(case, value, surface=None):
    if value == 1:
        time.sleep(60)
    if value == 2:
        os.abort()
    raise RuntimeError("bad input\\nsecond line")
'''


@pytest.mark.parametrize("value, reason", [(1, "timeout after 2 s"), (2, "crashed (SIGABRT)"), (3, "RuntimeError: bad input")])
def test_hang_crash_and_error_become_reasons(tmp_path, monkeypatch, value, reason):
    (tmp_path / "fake_tool_mod.py").write_text(FAKE_TOOL)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    job = {"tool": "fake", "module": "fake_tool_mod", "case": {"shape": "ball", "h": 0.5},
           "value": value, "out": str(tmp_path / "out.npz")}
    meta, arrays = harness.run_job(job, timeout=2, workdir=str(tmp_path))
    assert arrays is None and meta["error"] == reason


def test_missing_package_is_not_installed(monkeypatch):
    from validation.tools import load

    monkeypatch.setattr(load("tetgen"), "PACKAGE", "no_such_package_for_ndmesh_tests")
    row = harness.run_tool(cases.Case("ball", 0.3), "tetgen", 100, surface=None, surface_error=None,
                           timeout=5, max_runs=1, workdir=".", fidelity={})
    assert row["status"] == "not installed" and "pip install" in row["reason"]


def test_verdict_names_every_column_ndmesh_loses():
    base = {"status": "ok", "seconds": 1.0, "vertices": 10, "cells": 20, "cells_ratio": 1.0, "q_min": 0.5,
            "q_p1": 0.6, "q_mean": 0.9, "eta_mean": 0.9, "dihedral_min": 20.0, "dihedral_max": 150.0,
            "below_10": 0, "volume_error": -1e-3, "hausdorff": 1e-3}
    case = {"rows": [{**base, "tool": "ndmesh", "label": "ndmesh"},
                     {**base, "tool": "peer", "label": "Peer", "seconds": 0.1, "volume_error": 5e-4}]}
    assert list(tables.losses({"cases": [{**case, "name": "c", "title": "C"}]})) == ["time s", "volume error"]
    lines = tables.verdict(case)
    assert "time s" in lines[1] and "Peer" in lines[1]
    assert "volume error" in lines[2]
    assert len(lines) == 3
    table = tables.case_table(case)
    assert "**0.10**" in table and "**+5.00e-04**" in table and "**0.900**" in table


def test_ndmesh_never_imports_tetgen_or_validation():
    code = "import sys, ndmesh, ndmesh.cli, ndmesh.cli.compare; print('tetgen' in sys.modules, 'validation' in sys.modules)"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split() == ["False", "False"]
    for path in (ROOT / "ndmesh").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "import tetgen" not in text and "from tetgen" not in text, path


def test_compare_has_the_same_options_as_python_m_validation():
    import argparse

    from ndmesh.cli import compare
    from validation import cli

    a, b = argparse.ArgumentParser(), argparse.ArgumentParser()
    compare.add_args(a)
    cli.add_args(b)
    assert {x.dest for x in a._actions} == {x.dest for x in b._actions}


def test_tetgen_leaves_the_hole_of_cube_minus_ball_empty(tmp_path):
    needs("tetgen")
    needs("gmsh")
    case = cases.Case("cube-minus-ball", 0.4)
    shape = {"shape": case.shape, "h": case.h}
    surface = str(tmp_path / "surface.npz")
    meta, _ = harness.run_job({"tool": "surface", "case": shape, "out": surface}, timeout=60, workdir=str(tmp_path))
    assert "error" not in meta
    job = {"tool": "tetgen", "case": shape, "value": 0.01, "surface": surface, "out": str(tmp_path / "tg.npz")}
    meta, arrays = harness.run_job(job, timeout=60, workdir=str(tmp_path))
    from validation.measure import prepared

    mesh, _ = prepared(arrays["points"], arrays["cells"])
    volume = mesh.volumes().sum()
    assert volume == pytest.approx(cases.exact_volume(case), rel=0.02)  # the filled ball would add 7 %


def test_compare_quick_never_writes_over_the_committed_report(tmp_path, monkeypatch, capsys):
    from ndmesh.cli import main as ndmesh_main
    from validation import report

    written = []

    def write(results, out, **options):
        written.append(out)
        return os.path.join(out, "REPORT.md")

    monkeypatch.setattr(harness, "run_all", lambda *args, **kwargs: [])
    monkeypatch.setattr(report, "write", write)
    monkeypatch.chdir(ROOT)  # in the source tree, where the committed report is
    assert ndmesh_main(["compare", "--quick"]) == 0
    assert written == [str(ROOT / "validation-quick")]
    assert "the full report" in capsys.readouterr().err  # says where it wrote, and what it kept
    for argv in (["compare", "--quick", "--out", "validation"], ["--quick", "--out", "validation"]):
        run = ndmesh_main if argv[0] == "compare" else validation_main
        assert run(argv) == 2
        assert "would replace the full report" in capsys.readouterr().err
    assert written == [str(ROOT / "validation-quick")]
