"""Render docs/nut.png: pyvista's nut.ply meshed by ndmesh (off-screen).

Run from the repository root: ``python docs/make_nut_figure.py``.
"""

import os

import numpy as np
import pyvista as pv

import ndmesh
from ndmesh.quality import min_max_dihedral

H = 2.0


OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "nut.png")


def main(out=OUT):
    nut = ndmesh.Surface.from_file(os.path.join(os.path.dirname(pv.examples.__file__), "nut.ply"))
    mesh = ndmesh.generate(nut, H)
    grid = mesh.to_pyvista()
    grid.cell_data["min dihedral"] = min_max_dihedral(mesh.points, mesh.cells)[0]
    edges = nut.vertices[nut.feature_edges].reshape(-1, 3)
    lines = np.c_[np.full(len(edges) // 2, 2), np.arange(len(edges)).reshape(-1, 2)].ravel()

    pl = pv.Plotter(off_screen=True, shape=(1, 2), window_size=(1400, 650), border=False)
    pl.subplot(0, 0)
    surface = grid.extract_surface(algorithm="dataset_surface")
    pl.add_mesh(surface, show_edges=True, color="lightsteelblue", edge_color="#202020",
                line_width=0.6)
    pl.add_mesh(pv.PolyData(edges, lines=lines), color="crimson", line_width=3)
    pl.add_text(f"nut.ply, h = {H:g}: {len(mesh.cells):,} tetrahedra\n"
                "red: input feature edges (30°)", font_size=11)
    pl.view_isometric()
    pl.subplot(0, 1)
    cut = grid.clip(normal=(1, 0, 0), origin=nut.vertices.mean(axis=0), crinkle=True)
    pl.add_mesh(cut, scalars="min dihedral", show_edges=True, edge_color="#303030",
                line_width=0.4, cmap="viridis", clim=(20, 70),
                scalar_bar_args={"title": "min dihedral", "vertical": True,
                                 "position_x": 0.84, "position_y": 0.2, "height": 0.6})
    pl.add_text("crinkle clip: interior tetrahedra", font_size=11)
    pl.view_vector((1.0, 0.45, 0.35))
    pl.screenshot(out)


if __name__ == "__main__":
    main()
