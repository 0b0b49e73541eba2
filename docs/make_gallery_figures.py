"""Make the gallery's pictures: python docs/make_gallery_figures.py (needs the viz extra).

Runs every script in examples/ in a temporary folder, reads the mesh it
wrote and draws it to docs/gallery/<script>.png: a 2-D mesh whole, a 3-D
mesh clipped through its middle and coloured by radius ratio, a 4-D mesh as
slices at fixed last coordinate. A script that writes a picture of its own
(the 4-D slice examples) keeps it: that PNG is copied to docs/ under its
own name, where docs/slices.md shows it too. The site's gallery page
(docs/hooks/site.py) finds the pictures by these names. Name scripts on the
command line to redo only those.
"""

import contextlib
import io
import os
import pathlib
import runpy
import shutil
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ndmesh  # noqa: E402
from ndmesh.quality import radius_ratio  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"
OUT = HERE / "gallery"


def draw_2d(mesh, path):
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.triplot(mesh.points[:, 0], mesh.points[:, 1], mesh.cells, lw=0.5, color="k")
    ax.set_aspect("equal")
    ax.axis("off")
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def draw_3d(mesh, path):
    import pyvista as pv

    grid = mesh.to_pyvista()
    grid.cell_data["radius_ratio"] = radius_ratio(mesh.points, mesh.cells)
    centre = mesh.points.mean(axis=0)
    clipped = grid.clip(normal=(1, 1, 0), origin=centre, crinkle=True)
    plotter = pv.Plotter(off_screen=True, window_size=(640, 560))
    plotter.add_mesh(clipped, scalars="radius_ratio", cmap="viridis", clim=(0.3, 1),
                     show_edges=True, edge_color="black", line_width=0.5)
    plotter.camera_position = "iso"
    plotter.screenshot(str(path))
    plotter.close()


def draw_4d(mesh, path):
    from ndmesh.slice_picture import slice_picture

    lo, hi = mesh.points[:, 3].min(), mesh.points[:, 3].max()
    values = lo + (hi - lo) * np.array([0.2, 0.4, 0.6, 0.8])
    slice_picture([mesh.slice(3, t) for t in values], str(path),
                  titles=[f"x3 = {t:.2f}" for t in values], size=(1400, 400))


@contextlib.contextmanager
def _inside(folder):
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def figure(script):
    with tempfile.TemporaryDirectory() as tmp, _inside(tmp):
        with contextlib.redirect_stdout(io.StringIO()):
            runpy.run_path(str(script), run_name="__main__")
        written = {p.suffix: p for p in pathlib.Path(tmp).iterdir()}
        if ".png" in written:  # the script drew its own picture
            shutil.copy(written[".png"], HERE / written[".png"].name)
            return HERE / written[".png"].name
        mesh = ndmesh.read(written[".npz"] if ".npz" in written else written[".vtu"])
        path = OUT / f"{script.stem}.png"
        {2: draw_2d, 3: draw_3d, 4: draw_4d}[mesh.dim](mesh, path)
        return path


def main(names):
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    OUT.mkdir(exist_ok=True)
    scripts = sorted(EXAMPLES.glob("*.py"))
    for script in scripts:
        if not names or script.stem in names:
            print(script.name, "->", figure(script).relative_to(HERE.parent))


if __name__ == "__main__":
    main(sys.argv[1:])
