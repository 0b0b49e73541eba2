"""A series of slices as a ParaView collection: one ``.vtu`` per slice, and a ``.pvd``.

The collection ``slices.pvd`` lists, for each slice, two datasets at the
slice's coordinate as its time: part 0 the slice (``slices/slices_000.vtu``,
with its cell data), part 1 its boundary triangles
(``slices/slices_000_boundary.vtu``). ParaView plays the time steps as an
animation and shows the two parts as blocks. Every file is written atomically
(:mod:`ndmesh.io.atomic`), the ``.pvd`` last, so a collection on disk only
ever names files that are complete.
"""

import os
from xml.sax.saxutils import quoteattr

from ..errors import MeshIOError
from .atomic import atomic_path
from .meshio_io import quiet_meshio


def _write_vtu(path, mesh):
    import meshio

    with atomic_path(path) as tmp, quiet_meshio():
        meshio.write(tmp, mesh, file_format="vtu")


def write_slices(path, slices, times=None):
    """Write slices as a ``.pvd`` collection with one ``.vtu`` per slice and boundary.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.pvd`` file; the ``.vtu`` files go in the folder beside it named
        after its stem.
    slices : sequence of Slice
    times : (s,) float, optional
        The time of each slice; its offset along the normal by default.

    Returns
    -------
    list of str
        The files written, the ``.pvd`` last.
    """
    path = os.fspath(path)
    if not path.endswith(".pvd"):
        raise MeshIOError(f"a slice series is written as .pvd, got {path}")
    times = [float(t) for t in ([s.offset for s in slices] if times is None else times)]
    if len(times) != len(slices):
        raise MeshIOError(f"{len(slices)} slices but {len(times)} times")
    folder, stem = os.path.split(os.path.abspath(path[: -len(".pvd")]))
    os.makedirs(os.path.join(folder, stem), exist_ok=True)
    width = max(3, len(str(len(slices) - 1)))
    written, rows = [], []
    for i, (piece, t) in enumerate(zip(slices, times)):
        for part, (suffix, mesh) in enumerate(
            (("", piece.to_meshio()), ("_boundary", piece.boundary_to_meshio()))
        ):
            rel = f"{stem}/{stem}_{i:0{width}d}{suffix}.vtu"
            _write_vtu(os.path.join(folder, rel), mesh)
            written.append(os.path.join(folder, rel))
            rows.append(
                f'    <DataSet timestep="{t!r}" group="" part="{part}" file={quoteattr(rel)}/>'
            )
    text = "\n".join(
        [
            '<?xml version="1.0"?>',
            '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
            "  <Collection>",
            *rows,
            "  </Collection>",
            "</VTKFile>",
            "",
        ]
    )
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    written.append(os.path.abspath(path))
    return written
