"""``ndmesh info`` and ``ndmesh quality`` print the validity checks of any mesh file."""

import itertools
import json

import meshio
import numpy as np
import pytest
from scipy.spatial import Delaunay

from ndmesh import io as nio
from ndmesh.cli import main
from ndmesh.mesh import Mesh
from ndmesh.simplices import oriented


def lattice_mesh(dim, n=3):
    g = np.linspace(0.0, 1.0, n)
    p = np.array(list(itertools.product(*[g] * dim)))
    p = p + 0.01 * np.sin(np.arange(p.size)).reshape(p.shape)
    return Mesh(p, oriented(p, Delaunay(p).simplices), {"h": 0.5})


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def pinched():
    """Two tetrahedra that share only the edge (0, 1)."""
    p = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.0]])
    return p, oriented(p, [[0, 1, 2, 3], [0, 1, 4, 5]])


def inverted(dim=3):
    """A lattice mesh with every cell's orientation reversed."""
    mesh = lattice_mesh(dim)
    cells = np.array(mesh.cells)
    return mesh.points, cells[:, [1, 0, *range(2, dim + 1)]]


def vtu_by_meshio(path, points, cells):
    """A .vtu written by meshio itself, as another tool would."""
    kind = {2: "triangle", 3: "tetra"}[points.shape[1]]
    meshio.write(path, meshio.Mesh(points, [(kind, np.asarray(cells))]))
    return path


def check_block(out):
    """The ``checks:`` line and the indented failure lines after it."""
    lines = out.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("checks:"))
    block = [lines[i]]
    for line in lines[i + 1:]:
        if not line.startswith("  "):
            break
        block.append(line.strip())
    return block


@pytest.mark.parametrize("dim", [2, 3, 4])
def test_info_says_a_good_mesh_passes(tmp_path, capsys, dim):
    nio.write(tmp_path / "m.npz", lattice_mesh(dim))
    rc, out, err = run(capsys, "info", tmp_path / "m.npz")
    assert rc == 0, err
    assert check_block(out) == ["checks:    ok (oriented, closed)"]
    assert "volume:" in out and "boundary:" in out  # the rest of the report stays


def test_info_names_an_inverted_file(tmp_path, capsys):
    p, c = inverted()
    rc, out, _ = run(capsys, "info", vtu_by_meshio(tmp_path / "neg.vtu", p, c))
    assert rc == 0
    head, line = check_block(out)
    assert "INVALID" in head and "1 of 2" in head
    assert line.startswith(f"oriented: {len(c)} of {len(c)} cells") and "all are inverted" in line
    assert f"({len(c)} negatively oriented cells)" in out


def test_info_names_a_pinched_edge_and_where(tmp_path, capsys):
    p, c = pinched()
    rc, out, _ = run(capsys, "info", vtu_by_meshio(tmp_path / "pinch.vtu", p, c))
    assert rc == 0
    head, line = check_block(out)
    assert "INVALID" in head
    assert line.startswith("closed: 1 boundary edge not") and "(0, 0, 0.5)" in line


@pytest.mark.parametrize("make", [inverted, pinched])
def test_info_and_quality_agree(tmp_path, capsys, make):
    path = vtu_by_meshio(tmp_path / "bad.vtu", *make())
    _, info_out, _ = run(capsys, "info", path)
    rc, quality_out, err = run(capsys, "quality", path, "--json", tmp_path / "q.json")
    assert rc == 0, err
    info_lines = check_block(info_out)
    lines = quality_out.splitlines()
    head = next(k for k, line in enumerate(lines) if line.startswith("checks: bad.vtu:"))
    assert lines[head].split(":", 2)[2].strip() == info_lines[0].split(":", 1)[1].strip()
    assert [x.strip() for x in lines[head + 1:head + len(info_lines)]] == info_lines[1:]
    (entry,) = json.loads((tmp_path / "q.json").read_text())["reports"]
    assert entry["checks"]["valid"] is False


def mostly_inverted(dim=3):
    """A lattice mesh with every cell but a few reversed: ``(points, cells, few)``."""
    points, cells = inverted(dim)
    few = [0, 3]
    cells[few] = lattice_mesh(dim).cells[few]
    return points, cells, len(few)


@pytest.mark.parametrize("make", [inverted, mostly_inverted])
def test_info_and_quality_state_the_same_orientation_facts(tmp_path, capsys, make):
    points, cells, *few = make()
    few = few[0] if few else 0
    path = vtu_by_meshio(tmp_path / "neg.vtu", points, cells)
    rc, info_out, err = run(capsys, "info", path)
    assert rc == 0, err
    rc, quality_out, err = run(capsys, "quality", path, "--json", tmp_path / "q.json")
    assert rc == 0, err
    (note,) = [line.split(":", 1)[1].strip() for line in info_out.splitlines() if line.startswith("note:")]
    assert f"({len(cells) - few} of {len(cells)})" in note and f"leaves {few} inverted" in note
    assert f"note: {path}: {note}" in quality_out.replace("\n", " ")
    # the numbers behind the note: quality counts those cells as inverted, as info's line does
    (entry,) = json.loads((tmp_path / "q.json").read_text())["reports"]
    assert entry["n_inverted"] == few
    (line,) = [x for x in info_out.splitlines() if x.startswith("quality:")]
    q = entry["metrics"]["radius_ratio"]
    assert f"q min {q['min']:.2f} mean {q['mean']:.2f}" in line
    assert line.endswith(f"| {entry['counts']['dihedral < 10°']} cells < 10°")


def test_a_few_inverted_cells_are_measured_as_they_are(tmp_path, capsys):
    mesh = lattice_mesh(3)
    cells = np.array(mesh.cells)
    cells[:2] = cells[:2, [1, 0, 2, 3]]
    path = vtu_by_meshio(tmp_path / "few.vtu", mesh.points, cells)
    _, info_out, _ = run(capsys, "info", path)
    rc, quality_out, _ = run(capsys, "quality", path, "--json", tmp_path / "q.json")
    assert rc == 0 and "note:" not in info_out and "reversed" not in quality_out
    (entry,) = json.loads((tmp_path / "q.json").read_text())["reports"]
    assert entry["n_inverted"] == 2 and "(2 negatively oriented cells)" in info_out


def test_quality_says_a_good_mesh_passes(tmp_path, capsys):
    nio.write(tmp_path / "m.vtu", lattice_mesh(3))
    rc, out, err = run(capsys, "quality", tmp_path / "m.vtu", "--json", tmp_path / "q.json")
    assert rc == 0, err
    assert "checks: m.vtu: ok (oriented, closed)" in out and "INVALID" not in out
    (entry,) = json.loads((tmp_path / "q.json").read_text())["reports"]
    assert entry["checks"] == {
        "valid": True,
        "oriented": {"ok": True, "count": 0, "first": []},
        "closed": {"ok": True, "count": 0, "first": []},
    }


def test_quality_still_measures_an_inverted_file_flipped(tmp_path, capsys):
    p, c = inverted(2)
    Mesh(p, c).write(tmp_path / "neg.npz")
    rc, out, _ = run(capsys, "quality", tmp_path / "neg.npz")
    assert rc == 0 and "every cell reversed" in out and "all are inverted" in out
