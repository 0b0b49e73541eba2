"""Boundary surfaces of 3-D meshes as STL or OBJ triangle files (through meshio).

These formats hold a triangulated surface, not a volume mesh: writing stores
the outward-oriented boundary triangles of a tetrahedral mesh, and
:func:`read_surface` returns them back as ``(points, triangles)``.
"""

import numpy as np

from ..errors import MeshIOError
from ..simplices import compacted
from .meshio_io import quiet_meshio

# meshio's name of each format and the options we write it with.
FORMATS = {"stl": {"binary": True}, "obj": {}}


def boundary_surface(mesh):
    """The outward boundary triangles of a 3-D mesh, compacted.

    Parameters
    ----------
    mesh : Mesh
        A 3-D mesh with positively oriented cells.

    Returns
    -------
    points : (k, 3) float
    triangles : (b, 3) int
    """
    if mesh.dim != 3:
        raise MeshIOError(
            f"STL and OBJ hold the boundary surface of a 3-D mesh; this mesh is "
            f"{mesh.dim}-D: write .vtu, .msh or .npz instead"
        )
    return compacted(mesh.points, mesh.boundary_facets())


def write(path, mesh, cell_data, *, file_format, **options):
    """Write the boundary surface of a 3-D mesh; ``cell_data`` is not stored.

    Parameters
    ----------
    path : str
    mesh : Mesh
    cell_data : dict
        Ignored: the surface has other cells than the mesh.
    file_format : {"stl", "obj"}
    **options
        Passed to meshio's writer (e.g. ``binary=False`` for ASCII STL).
    """
    import meshio

    points, triangles = boundary_surface(mesh)
    surface = meshio.Mesh(points, [("triangle", triangles)])
    with quiet_meshio():
        meshio.write(path, surface, file_format=file_format, **{**FORMATS[file_format], **options})


def read_surface(path, *, file_format):
    """Read a triangle surface.

    Returns
    -------
    points : (n, 3) float
        STL stores float32 coordinates.
    triangles : (k, 3) int
    """
    import meshio

    with quiet_meshio():
        m = getattr(meshio, file_format).read(path)  # meshio.read() may sys.exit
    tris = [np.asarray(b.data) for b in m.cells if b.type == "triangle"]
    if not tris:
        raise MeshIOError(f"{path} holds no triangles")
    points = np.asarray(m.points, dtype=np.float64)
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    return points, np.concatenate(tris).astype(np.int64)
