"""Quality reports: text and rich tables, histograms, pictures, and ``ndmesh quality``."""

import itertools
import json
from io import StringIO

import numpy as np
import pytest
from extras import needs
from scipy.spatial import Delaunay

from ndmesh import io, quality
from ndmesh.cli import main
from ndmesh.errors import NdmeshError
from ndmesh.mesh import Mesh
from ndmesh.quality import report, statistics
from ndmesh.simplices import oriented


def lattice_mesh(d, n=4, seed=0, h=None):
    rng = np.random.default_rng(seed)
    g = np.array(list(itertools.product(*[np.linspace(0, 1, n)] * d)))
    p = g + rng.uniform(-0.15, 0.15, g.shape) / n
    return Mesh(p, oriented(p, Delaunay(p).simplices), {"h": h or 1 / (n - 1)})


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def image(path):
    """RGB pixels ``(h, w, 3)`` of a PNG, as uint8."""
    import matplotlib.image

    rgb = matplotlib.image.imread(path)[..., :3]
    return np.round(rgb * 255).astype(np.uint8)


def share_near(rgb, color, tol=40):
    """Fraction of pixels within ``tol`` of ``color`` in every channel."""
    return (np.abs(rgb.astype(int) - np.array(color)).max(axis=-1) <= tol).mean()


TAB_BLUE, TAB_ORANGE = (31, 119, 180), (255, 127, 14)


# -- the report record ------------------------------------------------------------


def test_str_is_a_table_with_every_metric():
    r = quality.summary(lattice_mesh(3))
    text = str(r)
    rows = text.splitlines()
    for name in ("radius ratio q", "mean ratio η", "min dihedral", "max dihedral",
                 "edge ratio", "radius–edge", "edge length / h"):  # fmt: skip
        line = next(row for row in rows if row.startswith(name))
        assert len(line.split()) >= 7  # a value in every statistic column
    header = next(row for row in rows if row.startswith("metric"))
    assert header.split() == ["metric", *statistics.STATS]
    assert f"{r.n_cells:,} cells" in text and "0 inverted" in text
    assert f"q < 0.3: {r.counts['q < 0.3']}" in text


def test_line_has_the_summary_numbers():
    r = quality.summary(lattice_mesh(3))
    line = r.line()
    q = r.metrics["radius_ratio"]
    assert f"q min {q['min']:.2f} mean {q['mean']:.2f}" in line
    assert f"max {r.metrics['max_dihedral_deg']['max']:.1f}°" in line
    assert line.endswith(f"{r.counts['dihedral < 10°']} cells < 10°")
    assert "| angle min" in quality.summary(lattice_mesh(2)).line()


def test_stats_of_known_values():
    s = statistics.stats(np.arange(101.0))
    assert s == {
        "min": 0,
        "p1": 1,
        "p5": 5,
        "mean": 50,
        "p95": 95,
        "p99": 99,
        "max": 100,
    }


def test_rich_tables_one_and_several():
    from rich.console import Console

    a, b = quality.summary(lattice_mesh(3)), quality.summary(lattice_mesh(3, seed=1))
    console = Console(width=150, record=True, file=StringIO())
    console.print(report.rich_table([a], ["one.vtu"]))
    single = console.export_text()
    assert "one.vtu" in single and "radius ratio q" in single
    assert statistics._fmt(a.metrics["radius_ratio"]["mean"]) in single
    console.print(report.rich_table([a, b], ["one.vtu", "two.vtu"]))
    both = console.export_text()
    row = next(line for line in both.splitlines() if "radius ratio q mean" in line)
    assert statistics._fmt(a.metrics["radius_ratio"]["mean"]) in row
    assert statistics._fmt(b.metrics["radius_ratio"]["mean"]) in row


# -- images --------------------------------------------------------------------------


def test_histograms_are_real_plots(tmp_path):
    needs("matplotlib")
    meshes = [lattice_mesh(3), lattice_mesh(3, n=5, seed=2)]
    arrays = [quality.cell_arrays(m) for m in meshes]
    report.histograms(tmp_path / "one.png", arrays[:1], ["a"])
    report.histograms(tmp_path / "two.png", arrays, ["a", "b"])
    one, two = image(tmp_path / "one.png"), image(tmp_path / "two.png")
    assert one.shape[0] > 300 and one.shape[1] > 900
    assert share_near(one, (255, 255, 255), 5) < 0.97  # not an empty canvas
    assert share_near(one, TAB_BLUE) > 1e-3 and share_near(one, TAB_ORANGE) < 1e-5
    assert share_near(two, TAB_BLUE) > 1e-3 and share_near(two, TAB_ORANGE) > 1e-3
    assert sorted(f.name for f in tmp_path.iterdir()) == [
        "one.png",
        "two.png",
    ]  # no temp files


def test_picture_shows_the_coloured_mesh_and_the_worst_cells(tmp_path):
    needs("pyvista")
    mesh = lattice_mesh(3, n=6)
    report.picture(tmp_path / "pic.png", mesh, window_size=(500, 400))
    rgb = image(tmp_path / "pic.png")
    assert rgb.shape == (400, 500, 3)
    assert share_near(rgb, (255, 255, 255), 5) < 0.95
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50  # shaded, coloured cells
    red = (rgb[..., 0] > 150) & (rgb[..., 1] < 60) & (rgb[..., 2] < 60)
    assert red.mean() > 1e-4  # the worst cells are highlighted
    with pytest.raises(NdmeshError, match="4-D"):
        report.picture(tmp_path / "x.png", lattice_mesh(4, n=2))


def test_atomic_write_leaves_no_partial_file(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def fail(tmp):
        with open(tmp, "w") as f:
            f.write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        report._atomic(target, fail)
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]


# -- ndmesh quality -------------------------------------------------------------------


def test_cli_quality_writes_json_plot_vtu_and_picture(tmp_path, capsys):
    needs("matplotlib")
    needs("pyvista")
    mesh = lattice_mesh(3, n=5, h=0.3)
    mesh.write(tmp_path / "m.npz")
    out = {k: tmp_path / f"out.{s}" for k, s in
           (("json", "json"), ("plot", "png"), ("vtu", "vtu"), ("picture", "pic.png"))}  # fmt: skip
    args = [f"--{k}={v}" for k, v in out.items()]
    rc, stdout, err = run(capsys, "quality", tmp_path / "m.npz", *args)
    assert rc == 0, err
    r = quality.summary(mesh)
    assert (
        "radius ratio q" in stdout
        and statistics._fmt(r.metrics["radius_ratio"]["min"]) in stdout
    )
    data = json.loads(out["json"].read_text())
    (entry,) = data["reports"]
    assert entry["label"] == "m.npz" and entry["h"] == 0.3
    for key, st in r.metrics.items():
        assert entry["metrics"][key] == pytest.approx(st), key
    assert entry["counts"] == r.counts
    _, cell_data = io.read(out["vtu"], with_cell_data=True)
    np.testing.assert_allclose(
        cell_data["radius_ratio"], quality.radius_ratio(mesh), rtol=1e-12
    )
    np.testing.assert_allclose(
        cell_data["min_dihedral_deg"], quality.min_max_dihedral(mesh)[0]
    )
    assert share_near(image(out["plot"]), TAB_BLUE) > 1e-3
    assert len(np.unique(image(out["picture"]).reshape(-1, 3), axis=0)) > 50
    for path in out.values():
        assert f"wrote {path}" in stdout


def test_cli_quality_compares_files_side_by_side(tmp_path, capsys):
    needs("matplotlib")  # --plot
    a, b = lattice_mesh(3), lattice_mesh(3, n=5, seed=3)
    a.write(tmp_path / "a.vtu")
    b.write(tmp_path / "b.msh")
    rc, stdout, err = run(capsys, "quality", tmp_path / "a.vtu", tmp_path / "b.msh",
                          "--json", tmp_path / "q.json", "--vtu", tmp_path / "o.vtu",
                          "--plot", tmp_path / "h.png")  # fmt: skip
    assert rc == 0, err
    header = next(line for line in stdout.splitlines() if "a.vtu" in line)
    assert "b.msh" in header
    reports = json.loads((tmp_path / "q.json").read_text())["reports"]
    assert [e["n_cells"] for e in reports] == [len(a.cells), len(b.cells)]
    assert io.read(tmp_path / "o-a.vtu").cells.shape == a.cells.shape
    assert io.read(tmp_path / "o-b.vtu").cells.shape == b.cells.shape
    rgb = image(tmp_path / "h.png")
    assert share_near(rgb, TAB_BLUE) > 1e-3 and share_near(rgb, TAB_ORANGE) > 1e-3


def test_cli_quality_flips_negatively_oriented_files(tmp_path, capsys):
    mesh = lattice_mesh(2)
    flipped = Mesh(mesh.points, np.array(mesh.cells)[:, [1, 0, 2]])
    flipped.write(tmp_path / "neg.npz")
    rc, stdout, _ = run(
        capsys, "quality", tmp_path / "neg.npz", "--json", tmp_path / "q.json"
    )
    assert rc == 0 and "negatively oriented" in stdout
    (entry,) = json.loads((tmp_path / "q.json").read_text())["reports"]
    assert entry["n_inverted"] == 0
    assert entry["metrics"]["radius_ratio"] == pytest.approx(
        quality.summary(mesh).metrics["radius_ratio"]
    )


def test_cli_quality_4d_and_errors(tmp_path, capsys):
    mesh = lattice_mesh(4, n=3)
    mesh.write(tmp_path / "m4.npz")
    rc, _, err = run(
        capsys, "quality", tmp_path / "m4.npz", "--vtu", tmp_path / "q4.npz"
    )
    assert rc == 0, err
    _, data = io.read(tmp_path / "q4.npz", with_cell_data=True)
    np.testing.assert_allclose(data["mean_ratio"], quality.mean_ratio(mesh), rtol=1e-12)
    rc, _, err = run(
        capsys, "quality", tmp_path / "m4.npz", "--vtu", tmp_path / "q4.vtu"
    )
    assert rc == 2 and ".npz" in err and not (tmp_path / "q4.vtu").exists()
    rc, _, err = run(
        capsys, "quality", tmp_path / "m4.npz", "--picture", tmp_path / "p.png"
    )
    assert rc == 2 and "2-D and 3-D" in err
    rc, _, err = run(
        capsys, "quality", tmp_path / "m4.npz", "--json", tmp_path / "no/q.json"
    )
    assert rc == 2 and "folder" in err
    rc, _, err = run(capsys, "quality", tmp_path / "missing.vtu")
    assert rc == 2 and "no such file" in err
    rc, _, err = run(capsys, "quality", tmp_path / "m4.npz", "--h", "0")
    assert rc == 2 and "--h" in err
