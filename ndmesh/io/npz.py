"""The native ``.npz`` format: exact float64 points and int64 cells in any dimension.

Arrays in the archive:

- ``points`` ``(n, d) float64`` and ``cells`` ``(m, d + 1) int64``;
- ``cell_data/<name>`` ``(m,)`` or ``(m, k)`` per-cell arrays;
- ``info``: the JSON text of the JSON-able part of ``Mesh.info``;
- ``format``: the text ``"ndmesh-npz 1"``.

Nothing is pickled; files are loaded with ``allow_pickle=False``.
"""

import json
import logging
import zipfile

import numpy as np

from ..errors import MeshIOError
from ..mesh import Mesh

log = logging.getLogger(__name__)

MAGIC = "ndmesh-npz 1"
CELL_DATA = "cell_data/"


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
    info = jsonable(dict(mesh.info))
    arrays = {
        "format": np.array(MAGIC),
        "points": np.asarray(mesh.points, dtype=np.float64),
        "cells": np.asarray(mesh.cells, dtype=np.int64),
        "info": np.array(json.dumps(info, allow_nan=True)),
    }
    for name, a in cell_data.items():
        arrays[CELL_DATA + name] = np.asarray(a)
    save = np.savez_compressed if compressed else np.savez
    with open(path, "wb") as f:
        save(f, **arrays)


def read(path):
    """Read an ndmesh ``.npz`` file.

    Returns
    -------
    mesh : Mesh
        With the stored ``info``.
    cell_data : dict of str to array
    """
    try:
        # Open the file here: np.load leaks its handle when the zip is broken.
        with open(path, "rb") as f:
            z = np.load(f, allow_pickle=False)
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise MeshIOError(f"{path} holds a single .npy array, not an ndmesh .npz archive")
            with z:
                missing = {"points", "cells"} - set(z.files)
                if missing:
                    raise MeshIOError(
                        f"{path} is a .npz archive but not an ndmesh mesh: it lacks "
                        f"{sorted(missing)} (found {z.files})"
                    )
                points, cells = z["points"], z["cells"]
                info = json.loads(str(z["info"])) if "info" in z.files else {}
                cell_data = {k[len(CELL_DATA) :]: z[k] for k in z.files if k.startswith(CELL_DATA)}
    except MeshIOError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        # np.load calls any non-zip content "pickled data"; say what it means here.
        raise MeshIOError(
            f"could not read {path}: not a valid ndmesh .npz file (corrupt, "
            f"truncated or another format): {exc}"
        ) from exc
    if not isinstance(info, dict):
        raise MeshIOError(f"{path}: the stored info is not a JSON object")
    return Mesh(points, cells, info), cell_data
