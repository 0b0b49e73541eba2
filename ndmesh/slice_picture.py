"""A picture of a few slices side by side, rendered off-screen (the ``viz`` extra)."""

import numpy as np

from .errors import require


def slice_picture(slices, path, *, titles=None, size=(1600, 450), scalars="mean_ratio"):
    """Render slices in a row of views and save the picture as ``path`` (PNG).

    Parameters
    ----------
    slices : sequence of Slice
        3-D slices (e.g. of a space-time mesh); each view shows the slice's
        cells coloured by ``scalars`` with its boundary as a light surface.
    path : str or os.PathLike
    titles : sequence of str, optional
        One per slice; ``t = <offset>`` by default.
    size : (2,) int
        Window size in pixels.
    scalars : str
        The cell array that colours the cells, on one common range.
    """
    pv = require("pyvista", "viz")
    titles = [f"t = {s.offset:.2f}" for s in slices] if titles is None else titles
    plotter = pv.Plotter(off_screen=True, shape=(1, len(slices)), window_size=list(size))
    points = np.concatenate([s.vtk_points() for s in slices if len(s.points)] or [np.zeros((1, 3))])
    lo, hi = points.min(axis=0), points.max(axis=0)
    for i, (piece, title) in enumerate(zip(slices, titles)):
        plotter.subplot(0, i)
        plotter.add_text(title, font_size=12)
        if piece.cells:
            grid = piece.to_pyvista()
            clipped = grid.clip(normal="y", origin=(lo + hi) / 2, crinkle=True)
            plotter.add_mesh(
                clipped, scalars=scalars, clim=(0, 1), cmap="viridis", show_edges=True,
                show_scalar_bar=i == len(slices) - 1,
            )  # fmt: skip
            outline = pv.PolyData(np.array(piece.vtk_points()), _faces(piece.boundary))
            plotter.add_mesh(outline, color="lightgray", opacity=0.25)
        plotter.add_mesh(pv.Box(np.ravel(np.column_stack([lo, hi]))), style="wireframe")
        plotter.view_isometric()
    plotter.link_views()
    plotter.screenshot(str(path))
    plotter.close()
    return str(path)


def _faces(triangles):
    """VTK's flat face list ``(4b,)`` for triangles ``(b, 3)``."""
    return np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
