"""The native ``.npz`` format: exact float64 points and int64 cells in any dimension.

Arrays in the archive:

- ``points`` ``(n, d) float64`` and ``cells`` ``(m, d + 1) int64``;
- ``cell_data/<name>`` ``(m,)`` or ``(m, k)`` per-cell arrays;
- ``boundary_groups/<name>`` ``(k,) int64``: a boundary group, indices into
  ``mesh.boundary_facets()``;
- ``info``: the JSON text of the JSON-able part of ``Mesh.info``, with
  ``ndmesh_version``, the version of ndmesh that wrote the file;
- ``format``: the text ``"ndmesh-npz 1"``.

Nothing is pickled; arrays are read with ``allow_pickle=False``, and only
after their declared sizes passed :mod:`ndmesh.io.guards`.
"""

import json
import logging
import zipfile

import numpy as np

from ..errors import MeshIOError, NdmeshError
from ..mesh import Mesh
from . import guards

log = logging.getLogger(__name__)

MAGIC = "ndmesh-npz 1"
CELL_DATA = "cell_data/"
GROUPS = "boundary_groups/"


def jsonable(value):
    """The JSON-able part of ``value``; raises ``TypeError`` if there is none.

    numpy scalars become Python numbers and arrays become (nested) lists;
    dict entries with non-string keys or non-JSON-able values are dropped.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise TypeError(f"array of {value.dtype}")
        return value.tolist()
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            try:
                if not isinstance(k, str):
                    raise TypeError(f"key {k!r}")
                out[k] = jsonable(v)
            except TypeError as exc:
                log.debug("not stored in .npz info: %r (%s)", k, exc)
        return out
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    raise TypeError(type(value).__name__)


def write(path, mesh, cell_data, *, compressed=True):
    """Write any-dimensional ``mesh`` and ``cell_data`` to ``path``.

    Parameters
    ----------
    path : str
    mesh : Mesh
    cell_data : dict of str to (m,) or (m, k) array
    compressed : bool
        zip-deflate the arrays (lossless either way).
    """
    from .. import __version__

    info = jsonable(dict(mesh.info)) | {"ndmesh_version": __version__}
    arrays = {
        "format": np.array(MAGIC),
        "points": np.asarray(mesh.points, dtype=np.float64),
        "cells": np.asarray(mesh.cells, dtype=np.int64),
        "info": np.array(json.dumps(info, allow_nan=True)),
    }
    for name, a in cell_data.items():
        arrays[CELL_DATA + name] = np.asarray(a)
    for name, idx in mesh.boundary_groups.items():
        arrays[GROUPS + name] = np.asarray(idx, dtype=np.int64)
    save = np.savez_compressed if compressed else np.savez
    with open(path, "wb") as f:
        save(f, **arrays)


def read(path):
    """Read an ndmesh ``.npz`` file, checking sizes before inflating anything.

    The zip directory's sizes and each array's ``.npy`` header are checked
    first (:mod:`ndmesh.io.guards`: at most 256 MiB or 50 times the file
    size); then points must be finite reals and cells integers indexing them.

    Returns
    -------
    mesh : Mesh
        With the stored ``info`` and ``boundary_groups``.
    cell_data : dict of str to (m,) or (m, k) array
    """
    with open(path, "rb") as f:
        if f.read(6) == b"\x93NUMPY":
            raise MeshIOError(f"{path} holds a single .npy array, not an ndmesh .npz archive")
    try:
        with zipfile.ZipFile(path) as archive:
            guards.check_zip_sizes(archive, path)
            names = [n[: -len(".npy")] for n in archive.namelist() if n.endswith(".npy")]
            missing = {"points", "cells"} - set(names)
            if missing:
                raise MeshIOError(
                    f"{path} is a .npz archive but not an ndmesh mesh: it lacks "
                    f"{sorted(missing)} (found {sorted(names)})"
                )
            arrays = {n: guards.read_npy_member(archive, n, path) for n in names}
        info = json.loads(str(arrays["info"])) if "info" in arrays else {}
    except MeshIOError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError, RecursionError) as exc:
        raise MeshIOError(
            f"could not read {path}: not a valid ndmesh .npz file (corrupt, "
            f"truncated or another format): {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(info, dict):
        raise MeshIOError(f"{path}: the stored info is not a JSON object")
    points = guards.checked_points(arrays["points"], path)
    cells = guards.checked_cells(arrays["cells"], len(points), points.shape[1], path)
    cell_data = {}
    for name, a in arrays.items():
        if not name.startswith(CELL_DATA):
            continue
        if a.ndim not in (1, 2) or len(a) != len(cells):
            raise MeshIOError(
                f"{path}: cell array {name[len(CELL_DATA):]!r} has shape {a.shape}, "
                f"it needs one row per cell ({len(cells)})"
            )
        cell_data[name[len(CELL_DATA) :]] = a
    groups = {name[len(GROUPS):]: a for name, a in arrays.items() if name.startswith(GROUPS)}
    try:
        return Mesh(points, cells, info, groups), cell_data
    except NdmeshError as exc:
        raise MeshIOError(f"{path}: {exc}") from exc
