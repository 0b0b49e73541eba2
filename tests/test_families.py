"""The shape-family benchmark (benchmarks/families.py): its facts, and a quick run."""

import ndmesh
import numpy as np
import pytest
from benchmarks import families, families_sweeps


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


@pytest.mark.parametrize("name", ["extrusion", "revolution"])
def test_sweep_members_know_their_features_and_volume(name):
    for seed in range(4):
        geom, _, facts = families.family(name)[1](np.random.default_rng(seed), 5000)
        assert np.abs(geom(facts["corners"])).max(initial=0.0) < 1e-12
        assert np.abs(geom(facts["edges"])).max() < 1e-12
        lo, hi = geom.bbox
        x = lo + np.random.default_rng(seed).random((100_000, 3)) * (hi - lo)
        estimate = (geom(x) < 0).mean() * np.prod(hi - lo)
        assert facts["volume"] == pytest.approx(estimate, rel=0.03)
        assert families.target_angle(3, facts["angle"]) >= 0.4 * families_sweeps.MIN_ANGLE


def test_feature_gaps_measure_the_distance_to_boundary_edges():
    box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    mesh = ndmesh.generate(box, 0.5, seed=0)
    edge = np.linspace([0, 0, 0], [1, 0, 0], 50)
    assert families_sweeps.feature_gaps(mesh.points, mesh.cells, box.corners(), edge) == (0.0, 0.0)
    corner_gap, edge_gap = families_sweeps.feature_gaps(
        mesh.points, mesh.cells, box.corners() + [0.01, 0, 0], edge + [0, -0.02, 0.0])  # outside: the box edge is nearest
    assert corner_gap == pytest.approx(0.01) and edge_gap == pytest.approx(0.02)


@pytest.mark.parametrize("name", ["implicit-lens", "implicit-quadric", "implicit-planes", "cusp-point", "cone"])
def test_implicit_members_know_their_features(name):
    for seed in range(4):
        geom, h, facts = families.family(name)[1](np.random.default_rng(seed), 5000)
        assert np.abs(geom(facts["corners"])).max(initial=0.0) < 1e-9
        assert np.abs(geom(facts["edges"])).max(initial=0.0) < 1e-9
        # the -plain twin is the same member, built not to look for its features
        twin, h2, _ = families.family(name + "-plain")[1](np.random.default_rng(seed), 5000)
        assert geom.auto and not twin.auto and h2 == h
        x = np.random.default_rng(seed).uniform(*geom.bbox, (100, 3))
        assert np.array_equal(twin(x), geom(x))


@pytest.mark.parametrize("name", sorted(set(families.FAMILIES) - {"csg3", "csg4"}))
def test_seeds_beyond_the_table_draw_members(name):
    """Members of seeds 4-11 build: coincident's ball member once drew its centre from an
    empty range at seed 9. (The random CSG trees of csg3/csg4 take seconds each to draw;
    the fuzz suite builds random trees.)"""
    dim, make = families.family(name)
    for seed in range(4, 12):
        geom, h, _ = make(np.random.default_rng(seed))
        assert h > 0 and geom.dim == dim
