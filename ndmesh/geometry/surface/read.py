"""Reading triangle surfaces from files, through meshio or (for .vtp) pyvista.

========  ============================================
suffix    reader
========  ============================================
.stl      own reader for ASCII (every solid), meshio for binary
.ply      meshio (extra vertex and face properties are ignored)
.obj      own reader (texture coordinates, normals, groups ignored)
.off      meshio
.vtk      meshio, pyvista if meshio fails
.vtp      pyvista (the ``viz`` extra)
========  ============================================

Quads and polygons are split into triangle fans.
"""

import os

import numpy as np

from ...errors import MeshIOError, NdmeshError, require
from ...io import guards
from .formats import is_ascii_stl, read_ascii_stl, read_obj

MESHIO = {".stl": "stl", ".ply": "ply", ".obj": "obj", ".off": "off", ".vtk": "vtk"}
PYVISTA = {".vtp", ".vtk"}


def _fans(blocks):
    """Triangles from meshio cell blocks ``[(type, (k, c) int)]``."""
    tris = []
    for kind, data in blocks:
        data = np.asarray(data, dtype=np.int64)
        if kind == "triangle":
            tris.append(data)
        elif kind in ("quad", "polygon") or kind.startswith("polygon"):
            for j in range(1, data.shape[1] - 1):
                tris.append(data[:, [0, j, j + 1]])
    return np.concatenate(tris) if tris else np.empty((0, 3), dtype=np.int64)


def _read_meshio(path, fmt):
    import meshio

    from ...io.meshio_io import quiet_meshio

    with quiet_meshio():
        m = getattr(meshio, fmt).read(path)  # not meshio.read(): it may sys.exit
    return np.asarray(m.points, dtype=np.float64), _fans((b.type, b.data) for b in m.cells)


def _read_pyvista(path):
    pv = require("pyvista", "viz")
    data = pv.read(path)
    if not isinstance(data, pv.PolyData):
        try:
            data = data.extract_surface(algorithm="dataset_surface")
        except TypeError:  # pyvista before 0.47 has no algorithm keyword
            data = data.extract_surface()
    data = data.triangulate()
    faces = np.asarray(data.faces, dtype=np.int64)
    if len(faces) and (faces.reshape(-1, 4)[:, 0] != 3).any():
        raise MeshIOError(f"{path}: could not split the polygons into triangles")
    return np.asarray(data.points, dtype=np.float64), faces.reshape(-1, 4)[:, 1:]


def read_triangles(path):
    """The triangles of a surface file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    vertices : (n, 3) float
    faces : (m, 3) int
    """
    path = os.fspath(path)
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in MESHIO and suffix not in PYVISTA:
        raise MeshIOError(
            f"unknown surface file suffix {suffix or '(none)'!r} in {path!r}; "
            "supported: .stl, .ply, .obj, .off, .vtk, .vtp"
        )
    if not os.path.isfile(path):
        raise MeshIOError(f"no such file: {path}")
    if os.path.getsize(path) == 0:
        raise MeshIOError(f"{path} is empty: it holds no surface")
    guards.check_surface_file(path)  # declared counts against the file size, before any reader
    errors = []
    readers = []
    if suffix == ".obj":
        readers.append(lambda: read_obj(path))
    elif suffix == ".stl" and is_ascii_stl(path):
        readers.append(lambda: read_ascii_stl(path))
    elif suffix in MESHIO:
        readers.append(lambda: _read_meshio(path, MESHIO[suffix]))
    if suffix in PYVISTA:
        readers.append(lambda: _read_pyvista(path))
    for reader in readers:
        try:
            vertices, faces = reader()
            break
        except NdmeshError:
            raise
        except Exception as exc:  # noqa: BLE001  (meshio, numpy, VTK: an unreadable file)
            errors.append(f"{type(exc).__name__}: {exc}")
    else:
        raise MeshIOError(
            f"could not read {path} as a {suffix} surface (corrupt, truncated or another "
            f"format?): {'; '.join(errors)}"
        )
    if vertices.ndim != 2 or vertices.shape[1] not in (2, 3) or len(faces) == 0:
        raise MeshIOError(f"{path} holds no triangles (an empty or point-only surface)")
    if vertices.shape[1] == 2:
        vertices = np.column_stack([vertices, np.zeros(len(vertices))])
    return guards.checked_surface(vertices, faces, path)
