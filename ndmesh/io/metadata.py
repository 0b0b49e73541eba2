"""The record of a run that a file keeps: the mesh size ``h``, the ``seed``, the ndmesh version.

``mesh.info`` holds the whole record of a run; a file keeps what a reader
needs to measure the mesh again: ``h`` (``ndmesh quality FILE`` divides the
edge lengths by it), ``seed``, and ``ndmesh_version``, the version of
ndmesh that wrote the file. Reading puts them back into ``mesh.info``.

- ``.npz`` stores all of ``info`` as JSON, with ``ndmesh_version`` added.
- ``.vtu`` stores them as VTK *field data*: the ``<FieldData>`` block of the
  grid, which ParaView lists as field data, pyvista as ``grid.field_data``
  and meshio reads as ``meshio.Mesh.field_data``. The arrays are
  ``ndmesh:h`` (one Float64), ``ndmesh:seed`` (one Int64) and
  ``ndmesh:version`` (the text as Int8 characters, VTK's way of keeping a
  string there), and, when the file has quality arrays, the one-value array
  named :data:`QUALITY_NOTE`, which says how ndmesh's ``radius_ratio`` differs
  from VTK's. meshio's VTU writer drops field data, so :func:`add_vtu_fields`
  adds the block to the XML it wrote, through :mod:`xml.etree`.
- meshio writes no field data to ``.vtk``, ``.xdmf`` or ``.mesh`` files, and
  ``.msh`` files use theirs for the physical names: those files keep no
  record, and ``ndmesh quality`` falls back to the mean edge length (or
  ``--h``).
"""

import math
import numbers
import xml.etree.ElementTree as ET

import numpy as np

PREFIX = "ndmesh:"
QUALITY_NOTE = "ndmesh radius_ratio = d*r_in/R_circ in [0,1], 1 = regular; VTK radius_ratio = 1/q"


def record(info):
    """The part of ``info`` that files keep, with this ndmesh's version: a dict
    with ``h`` (a positive number; absent for a size function), ``seed`` (an
    int, when there is one) and ``ndmesh_version``."""
    from .. import __version__

    out = {}
    h = info.get("h")
    if isinstance(h, numbers.Real) and not isinstance(h, bool) and math.isfinite(h) and h > 0:
        out["h"] = float(h)
    seed = info.get("seed")
    if isinstance(seed, numbers.Integral) and not isinstance(seed, bool):
        out["seed"] = int(seed)
    out["ndmesh_version"] = __version__
    return out


def field_arrays(info, *, quality=False):
    """``record(info)`` as VTK field arrays: name to ``(k,)`` array."""
    rec = record(info)
    arrays = {}
    if "h" in rec:
        arrays[PREFIX + "h"] = np.array([rec["h"]], dtype=np.float64)
    if "seed" in rec:
        arrays[PREFIX + "seed"] = np.array([rec["seed"]], dtype=np.int64)
    arrays[PREFIX + "version"] = np.frombuffer(rec["ndmesh_version"].encode("ascii"), dtype=np.int8)
    if quality:
        arrays[QUALITY_NOTE] = np.array([1], dtype=np.int8)
    return arrays


def from_field_data(field_data):
    """The record back from a file's field data (``meshio.Mesh.field_data``).

    Unknown names (Gmsh physical names, other tools' arrays) are left out.
    """
    out = {}
    h = field_data.get(PREFIX + "h")
    if h is not None and np.size(h) == 1 and np.issubdtype(np.asarray(h).dtype, np.floating):
        out["h"] = float(np.asarray(h).ravel()[0])
    seed = field_data.get(PREFIX + "seed")
    if seed is not None and np.size(seed) == 1 and np.issubdtype(np.asarray(seed).dtype, np.integer):
        out["seed"] = int(np.asarray(seed).ravel()[0])
    version = field_data.get(PREFIX + "version")
    if version is not None and np.asarray(version).dtype == np.int8:
        out["ndmesh_version"] = np.asarray(version).tobytes().decode("ascii", "replace")
    return out


_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int64): "Int64", np.dtype(np.int8): "Int8"}


def add_vtu_fields(path, arrays):
    """Add ``arrays`` (name to 1-D array) as the ``<FieldData>`` block of the VTU at ``path``.

    The file is parsed and written back with :mod:`xml.etree` (meshio writes
    its binary arrays inline as base64 text, so the XML holds all of it);
    a ``<FieldData>`` block already there is replaced.
    """
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    tree = ET.parse(path, parser=parser)
    grid = tree.getroot().find("UnstructuredGrid")
    if grid is None:
        raise ValueError(f"{path} has no UnstructuredGrid element")
    for old in grid.findall("FieldData"):
        grid.remove(old)
    block = ET.Element("FieldData")
    block.text = block.tail = "\n"
    for name, a in arrays.items():
        a = np.asarray(a).ravel()
        item = ET.SubElement(
            block, "DataArray",
            {"type": _TYPES[a.dtype], "Name": name, "NumberOfTuples": str(len(a)), "format": "ascii"},
        )
        item.text = " ".join(repr(float(x)) if a.dtype.kind == "f" else str(int(x)) for x in a)
        item.tail = "\n"
    grid.insert(0, block)
    tree.write(path, encoding="utf-8", xml_declaration=True)
