"""``ndmesh info`` on surface files: what the surface checks find, not a volume mesh's report."""

import numpy as np
import pytest
from surface_shapes import cube, icosphere

from ndmesh.cli import main


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def write_obj(path, v, f):
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in v] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_stl(path, v, f):
    out = ["solid s"]
    for tri in v[f]:
        out += ["facet normal 0 0 0", " outer loop", *(f"  vertex {x:.17g} {y:.17g} {z:.17g}" for x, y, z in tri),
                " endloop", "endfacet"]
    path.write_text("\n".join(out + ["endsolid s"]) + "\n")
    return path


def field(out, name):
    """The text after ``name:`` on its line."""
    return next(line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith(name + ":"))


def test_a_clean_cube_has_its_edges_corners_and_volume(tmp_path, capsys):
    v, f = cube(n=4, side=2.0)
    rc, out, err = run(capsys, "info", write_stl(tmp_path / "cube.stl", v, f))
    assert rc == 0, err
    assert field(out, "surface").startswith(f"{len(f)} triangles, {len(np.unique(v, axis=0))} distinct")
    assert field(out, "closed").startswith("yes")
    assert field(out, "checks") == "clean closed surface"
    assert field(out, "crossing").startswith("none found")
    # 12 cube edges of 4 segments each, 8 corners; nothing is sharp at 100°
    assert field(out, "features").startswith("48 feature edges in 12 curves, 8 corners")
    assert float(field(out, "encloses").split()[0]) == pytest.approx(8.0)
    assert "tetrahedra" not in out and "quality:" not in out
    rc, out, _ = run(capsys, "info", tmp_path / "cube.stl", "--feature-angle", 100)
    assert rc == 0 and field(out, "features").startswith("0 feature edges in 0 curves, 0 corners")


def test_an_open_sphere_names_its_holes_and_is_described_after_repair(tmp_path, capsys):
    v, f = icosphere(2)
    drop = [0, int(np.argmin(v[f].mean(axis=1) @ v[f[0]].mean(axis=0)))]  # two far-apart faces
    rc, out, err = run(capsys, "info", write_obj(tmp_path / "open.obj", v, np.delete(f, drop, axis=0)))
    assert rc == 0, err
    assert field(out, "closed") == "no: 6 boundary edges in 2 holes (of 3, 3 edges)"
    assert "the surface is open" in field(out, "refused")
    assert field(out, "repaired") == "merged 0 vertices, dropped 0 faces, closed 2 holes"
    closed = float(field(out, "encloses").split()[0])
    full = abs(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum()) / 6
    assert closed == pytest.approx(full, rel=1e-5)  # 6 digits; each hole closed in its own plane


def test_overlapping_shells_and_a_self_intersection_are_named(tmp_path, capsys):
    v, f = icosphere(2)
    two = np.vstack([v, v + [1.0, 0, 0]]), np.vstack([f, f + len(v)])
    rc, out, err = run(capsys, "info", write_obj(tmp_path / "two.obj", *two))
    assert rc == 0, err
    assert field(out, "shells").startswith("2 (1 overlapping pairs)")
    assert field(out, "sign").startswith("winding number")
    assert "refused" not in out
    dented = v.copy()  # a cap pushed in through the far side: one shell that crosses itself
    cap = dented[:, 0] > 0.9
    dented[cap, 0] = 0.9 - 22 * (dented[cap, 0] - 0.9)
    rc, out, _ = run(capsys, "info", write_obj(tmp_path / "dent.obj", dented, f))
    assert rc == 0 and field(out, "crossing").startswith("self-intersecting")
    assert field(out, "shells").startswith("1 (0 overlapping pairs)")


def test_a_sheet_is_refused_even_with_repair(tmp_path, capsys):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    rc, out, err = run(capsys, "info", write_obj(tmp_path / "sheet.obj", v, np.array([[0, 1, 2], [1, 3, 2]])))
    assert rc == 0, err
    assert field(out, "closed").startswith("no: 4 boundary edges in 1 hole")
    assert "encloses no volume" in field(out, "repair")
    assert "features" not in out


def test_an_unreadable_surface_returns_2(tmp_path, capsys):
    path = tmp_path / "bad.off"
    path.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    rc, _, err = run(capsys, "info", path)
    assert rc == 2 and "Traceback" not in err
