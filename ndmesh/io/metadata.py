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
- ``.vtk`` (legacy, binary) stores the same arrays, but for the note (legacy
  names have no spaces) and with the version's characters as 64-bit integers (VTK's
  and meshio's legacy readers share no 8-bit type), as a ``FIELD FieldData``
  block between the cell types and the cell data, where VTK's reader takes
  it as the grid's field data and meshio's as ``field_data``
  (:func:`add_vtk_fields`).
- ``.msh`` files use their field data for the physical names; the record goes
  in a section ``$NdmeshInfo`` holding one line of JSON, at the end of the
  file. Gmsh and meshio skip sections they do not know (the MSH format says
  so), and :func:`read_record` finds it.
- ``.xdmf`` files get an ``<Information Name="ndmesh" Value="{json}">``
  element in the grid, whose text is an empty ``<main/>`` map: meshio's own
  use of ``Information`` for field data, with no entries.
- ``.mesh`` (Medit) files keep no record, and ``ndmesh quality`` falls back to
  the mean edge length (or ``--h``).
"""

import json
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

    return {**_h_and_seed(info), "ndmesh_version": __version__}


def _h_and_seed(d):
    """``h`` (a positive finite number) and ``seed`` (an int) of the dict ``d``, where
    they are valid."""
    out = {}
    h, seed = d.get("h"), d.get("seed")
    if isinstance(h, numbers.Real) and not isinstance(h, bool) and math.isfinite(h) and h > 0:
        out["h"] = float(h)
    if isinstance(seed, numbers.Integral) and not isinstance(seed, bool):
        out["seed"] = int(seed)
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
    version = np.asarray(field_data.get(PREFIX + "version", []))
    if version.size and np.issubdtype(version.dtype, np.integer) and np.all((version > 0) & (version < 128)):
        out["ndmesh_version"] = version.astype(np.uint8).tobytes().decode("ascii")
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


def add_vtk_fields(path, arrays):
    """Add ``arrays`` (name to 1-D array, names without spaces) to the binary
    legacy VTK file at ``path`` as a ``FIELD FieldData`` block.

    The block goes right after the ``CELL_TYPES`` data: the readers take a
    ``FIELD`` there as the grid's, and one after ``CELL_DATA`` as cell arrays.
    Returns False, leaving the file as it was, when the file is not laid out
    as meshio's binary writer lays it out.
    """
    with open(path, "rb") as f:
        data = f.read()
    at = data.find(b"\nCELL_TYPES ")
    if at < 0 or b"\nBINARY\n" not in data[:at]:
        return False
    line_end = data.index(b"\n", at + 1)
    end = line_end + 1 + 4 * int(data[at + 12:line_end]) + 1  # int32 types, then a newline
    if data[end - 1:end] != b"\n" or not (end == len(data) or data[end:end + 9] in (b"CELL_DATA", b"POINT_DAT")):
        return False
    block = [f"FIELD FieldData {len(arrays)}\n".encode()]
    for name, a in arrays.items():
        a = np.asarray(a).ravel()
        if a.dtype == np.int8:  # VTK's and meshio's legacy readers share no 8-bit type
            a = a.astype(np.int64)
        block += [f"{name} 1 {len(a)} {_VTK_TYPES[a.dtype]}\n".encode(), a.astype(a.dtype.newbyteorder(">")).tobytes(), b"\n"]
    with open(path, "wb") as f:
        f.write(data[:end] + b"".join(block) + data[end:])
    return True


_VTK_TYPES = {np.dtype(np.float64): "double", np.dtype(np.int64): "vtktypeint64"}

MSH_SECTION = "NdmeshInfo"


def add_msh_section(path, info):
    """Append ``record(info)`` to the ``.msh`` file at ``path`` as ``$NdmeshInfo``, one line of JSON."""
    with open(path, "ab") as f:
        f.write(f"${MSH_SECTION}\n{json.dumps(record(info))}\n$End{MSH_SECTION}\n".encode())


XDMF_NAME = "ndmesh"


def add_xdmf_information(path, info):
    """Add ``record(info)`` to the first grid of the XML ``.xdmf`` file at ``path``
    as ``<Information Name="ndmesh" Value="{json}">``."""
    tree = ET.parse(path)
    grid = tree.getroot().find("./Domain/Grid")
    if grid is None:
        raise ValueError(f"{path} has no Domain/Grid element")
    item = ET.Element("Information", {"Name": XDMF_NAME, "Value": json.dumps(record(info))})
    item.text = "<main/>"  # meshio parses the text as its map of field data: none here
    grid.insert(0, item)
    tree.write(path, encoding="utf-8", xml_declaration=True)


def _checked(rec):
    """The known keys of a record read as JSON, with the types :func:`record` writes."""
    if not isinstance(rec, dict):
        return {}
    out = _h_and_seed(rec)
    if isinstance(rec.get("ndmesh_version"), str):
        out["ndmesh_version"] = rec["ndmesh_version"]
    return out


def read_record(path, file_format):
    """The record a ``.msh`` or ``.xdmf`` file at ``path`` keeps, or ``{}``.

    ``.vtu`` and ``.vtk`` files keep theirs as field data, which meshio reads
    (:func:`from_field_data`).
    """
    try:
        if file_format == "gmsh":
            with open(path, "rb") as f:
                f.seek(0, 2)
                f.seek(max(0, f.tell() - 4096))
                tail = f.read().decode("ascii", "replace")
            start = tail.rfind(f"${MSH_SECTION}\n")
            stop = tail.rfind(f"$End{MSH_SECTION}")
            if start < 0 or stop < start:
                return {}
            return _checked(json.loads(tail[start + len(MSH_SECTION) + 2:stop]))
        if file_format == "xdmf":
            for item in ET.parse(path).getroot().iter("Information"):
                if item.get("Name") == XDMF_NAME:
                    return _checked(json.loads(item.get("Value", "")))
    except (OSError, ValueError, RecursionError, ET.ParseError):  # a damaged record is no record
        return {}
    return {}
