"""Regenerate the README pictures: python docs/make_figures.py (needs the viz extra)."""

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ndmesh  # noqa: E402

HERE = pathlib.Path(__file__).parent


def picture_2d():
    hole = ndmesh.Ball([0, 0], 0.4)
    domain = ndmesh.Box([-1, -1], [1, 1]) - hole
    mesh = ndmesh.generate(domain, lambda p: np.minimum(0.04 + 0.3 * np.maximum(hole(p), 0), 0.15))
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.triplot(mesh.points[:, 0], mesh.points[:, 1], mesh.cells, lw=0.5, color="k")
    ax.set_aspect("equal")
    ax.axis("off")
    fig.savefig(HERE / "square_with_hole.png", dpi=120, bbox_inches="tight")


def picture_3d():
    import pyvista as pv

    mesh = ndmesh.generate(ndmesh.Box([-1, -1, -1], [1, 1, 1]) - ndmesh.Ball([0, 0, 0], 0.5), 0.12)
    grid = mesh.to_pyvista()
    from ndmesh.quality import radius_ratio

    grid.cell_data["radius_ratio"] = radius_ratio(mesh.points, mesh.cells)
    clipped = grid.clip(normal=(1, 1, 0), origin=(0, 0, 0), crinkle=True)
    plotter = pv.Plotter(off_screen=True, window_size=(800, 700))
    plotter.add_mesh(clipped, scalars="radius_ratio", cmap="viridis", clim=(0.3, 1),
                     show_edges=True, edge_color="black", line_width=0.5)
    plotter.camera_position = "iso"
    plotter.screenshot(str(HERE / "box_minus_ball.png"))


if __name__ == "__main__":
    picture_2d()
    picture_3d()
