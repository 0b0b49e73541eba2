"""2-D and 3-D meshes through meshio: VTU, legacy VTK, Gmsh, XDMF, Medit.

meshio knows triangles and tetrahedra but no 4-simplex, so only ``dim`` 2 and
3 go through here (the native ``.npz`` takes any dimension). Points of a 2-D
mesh are padded with a zero z for the formats that need three coordinates, and
the zero z is dropped again on reading.
"""

import contextlib
import io
import logging
import warnings

import numpy as np

from ..errors import MeshIOError, require
from ..mesh import Mesh
from .guards import checked_cells, checked_points
from .vtu_check import check_vtu_inflation

log = logging.getLogger(__name__)

CELL_TYPE = {2: "triangle", 3: "tetra"}

# meshio's name of each format, and the options that make it round-trip:
# Gmsh 2.2 binary (meshio's ASCII writers print numpy 2 floats as
# "np.float64(..)" in the cell data and cannot read them back), XDMF with the
# data inline (the default HDF5 sidecar file would defeat the atomic rename).
FORMATS = {
    "vtu": {},
    "vtk": {"binary": True},
    "gmsh": {"file_format": "gmsh22", "binary": True},
    "xdmf": {"data_format": "XML"},
    "medit": {},
}
NEEDS_3D_POINTS = {"vtu", "vtk", "gmsh", "stl", "obj"}


@contextlib.contextmanager
def quiet_meshio():
    """Route meshio's printed chatter and numpy warnings to ``logging``.

    meshio prints its warnings with rich on stderr (and some errors on
    stdout); the library must not print.
    """
    buf = io.StringIO()
    with (
        contextlib.redirect_stderr(buf),
        contextlib.redirect_stdout(buf),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore", RuntimeWarning)  # e.g. STL header probing
        try:
            yield
        finally:
            text = buf.getvalue().strip()
            if text:
                log.warning("meshio: %s", " ".join(text.split()))


def _padded(points):
    """``(n, 3)`` points: 2-D points get a zero z column."""
    if points.shape[1] == 3:
        return points
    return np.column_stack([points, np.zeros(len(points))])


def to_meshio(mesh, *, cell_data=None):
    """A ``meshio.Mesh`` with one triangle (2-D) or tetra (3-D) block.

    Parameters
    ----------
    mesh : Mesh
        ``points : (n, 2 or 3) float``, ``cells : (m, d + 1) int``.
    cell_data : dict of str to (m,) or (m, k) array, optional

    Examples
    --------
    >>> m = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    >>> to_meshio(m).cells[0].type
    'triangle'
    """
    import meshio

    if mesh.dim not in CELL_TYPE:
        raise MeshIOError(
            f"meshio formats hold 2-D and 3-D meshes only, this one is {mesh.dim}-D: "
            "write it as .npz instead"
        )
    data = {name: [np.asarray(a)] for name, a in (cell_data or {}).items()}
    return meshio.Mesh(
        np.array(mesh.points), [(CELL_TYPE[mesh.dim], np.array(mesh.cells))], cell_data=data
    )


def to_pyvista(mesh):
    """A ``pyvista.UnstructuredGrid`` of the mesh (needs the ``viz`` extra).

    Parameters
    ----------
    mesh : Mesh
        2-D or 3-D; 2-D points are placed in the z = 0 plane.
    """
    pv = require("pyvista", "viz")
    if mesh.dim not in CELL_TYPE:
        raise MeshIOError(f"pyvista shows 2-D and 3-D meshes, this one is {mesh.dim}-D")
    kind = pv.CellType.TRIANGLE if mesh.dim == 2 else pv.CellType.TETRA
    return pv.UnstructuredGrid({kind: np.array(mesh.cells)}, _padded(mesh.points))


FACET_TYPE = {2: "line", 3: "triangle"}


def _add_boundary_block(m, mesh, tags):
    """Append the boundary facets as a second cell block carrying their patch ids.

    The facets get ``boundary_id`` = tag (the cells -1), other cell arrays
    NaN (or -1) on them. For Gmsh they get the physical group tag + 1 instead
    (the cells are volume group 1), named in ``field_data``, and the other
    cell arrays are left out: meshio reads no element data of mixed blocks.
    """
    import meshio

    facets = mesh.boundary_facets()
    b = len(facets)
    gmsh = "gmsh:physical" in m.cell_data
    if gmsh:  # meshio cannot read element data of mixed blocks back: keep the groups
        dropped = [k for k in m.cell_data if not k.startswith("gmsh:")]
        for k in dropped:
            del m.cell_data[k]
        if dropped:
            log.info(".msh with boundary tags: cell arrays %s not written", dropped)
    for name, blocks in m.cell_data.items():
        a = np.asarray(blocks[0])
        fill = np.nan if np.issubdtype(a.dtype, np.floating) else -1
        if name in ("gmsh:physical", "gmsh:geometrical"):
            fill = 0  # replaced below
        blocks.append(np.full((b,) + a.shape[1:], fill, dtype=a.dtype))
    m.cells.append(meshio.CellBlock(FACET_TYPE[mesh.dim], np.asarray(facets)))
    ids = np.asarray(tags, dtype=np.int32)
    if not gmsh:
        m.cell_data["boundary_id"] = [np.full(len(mesh.cells), -1, dtype=np.int32), ids]
    else:
        for name in ("gmsh:physical", "gmsh:geometrical"):
            m.cell_data[name][1] = ids + 1
        m.field_data = {"domain": np.array([1, mesh.dim])}
        m.field_data.update(
            {f"boundary_{k}": np.array([k + 1, mesh.dim - 1]) for k in np.unique(ids).tolist()}
        )


def write(path, mesh, cell_data, *, file_format, boundary_tags=None, **options):
    """Write a 2-D or 3-D mesh with meshio.

    Parameters
    ----------
    path : str
    mesh : Mesh
    cell_data : dict of str to (m,) array
    file_format : str
        A key of :data:`FORMATS`.
    boundary_tags : (b,) int, optional
        Patch id of each of ``mesh.boundary_facets()`` (see
        :func:`ndmesh.tags.boundary_tags`); the facets are then written as a
        second cell block, see :func:`_add_boundary_block`.
    **options
        Passed to meshio's writer, overriding the defaults in :data:`FORMATS`.
    """
    import meshio

    m = to_meshio(mesh, cell_data=cell_data)
    if file_format in NEEDS_3D_POINTS:
        m.points = _padded(m.points)
    if file_format == "gmsh":  # explicit tags, else meshio warns and pads zeros
        ones = np.ones(len(mesh.cells), dtype=np.int32)
        m.cell_data.update({"gmsh:physical": [ones], "gmsh:geometrical": [ones]})
    if boundary_tags is not None:
        _add_boundary_block(m, mesh, boundary_tags)
    opts = {"file_format": file_format, **FORMATS[file_format], **options}
    if file_format == "xdmf":
        _require_h5py()
    with quiet_meshio():
        meshio.write(path, m, **opts)
    if file_format == "vtu" and "radius_ratio" in cell_data:
        _add_vtu_note(path, QUALITY_NOTE)


QUALITY_NOTE = "ndmesh radius_ratio = d*r_in/R_circ in [0,1], 1 = regular; VTK radius_ratio = 1/q"


def _add_vtu_note(path, note):
    """Add a field-data array whose *name* is ``note`` to a VTU that meshio wrote.

    meshio's VTU writer drops field data, and its reader rejects string
    arrays, so the note is the name of a one-value Int8 array: ParaView lists
    it with the field data and meshio reads it back.
    """
    with open(path, "rb") as f:
        text = f.read()
    tag = text.find(b"<UnstructuredGrid>")
    if tag < 0:
        return
    end = tag + len(b"<UnstructuredGrid>")
    block = (
        f'\n<FieldData>\n<DataArray type="Int8" Name="{note}" NumberOfTuples="1" '
        'format="ascii">1</DataArray>\n</FieldData>'
    ).encode("ascii")
    with open(path, "wb") as f:
        f.write(text[:end] + block + text[end:])


def _require_h5py():
    try:
        import h5py  # noqa: F401  (meshio's XDMF reader and writer import it)
    except ImportError as exc:
        raise MeshIOError(
            "meshio needs h5py for .xdmf files: pip install h5py (or use .vtu, .msh or .npz)"
        ) from exc


def read(path, *, file_format):
    """Read a triangle (2-D) or tetrahedron (3-D) mesh with meshio.

    Returns
    -------
    mesh : Mesh
    cell_data : dict of str to (m,) array
        The file's cell arrays, without format bookkeeping such as
        ``gmsh:physical`` (names with a colon) or STL facet normals.
    """
    import meshio

    if file_format == "xdmf":
        _require_h5py()
    if file_format == "vtu":
        check_vtu_inflation(path)  # meshio inflates compressed blocks without a limit
    # The format's own reader: meshio.read() calls sys.exit on a bad file.
    with quiet_meshio():
        m = getattr(meshio, file_format).read(path)
    return from_meshio(m, source=path)


def from_meshio(m, *, source="the file"):
    """``(Mesh, cell_data)`` from a ``meshio.Mesh``: tetrahedra, else planar triangles.

    Parameters
    ----------
    m : meshio.Mesh
    source : str
        Named in error messages.

    Raises
    ------
    MeshIOError
        NaN or infinite points, float cells, or cells indexing missing points
        (see :mod:`ndmesh.io.guards`).
    """
    points = checked_points(m.points, source, dims=(2, 3))
    types = [b.type for b in m.cells]
    if "tetra" in types and points.shape[1] == 3:
        kind = "tetra"
    elif "triangle" in types:
        kind = "triangle"
        if points.shape[1] == 3:
            if np.any(points[:, 2] != 0):
                raise MeshIOError(
                    f"{source} holds triangles in 3-D space but no tetrahedra: it is a "
                    "surface, not a volume mesh; read it with ndmesh.io.read_surface"
                )
            points = points[:, :2]
    else:
        raise MeshIOError(
            f"{source} has no triangle or tetrahedron cells (found {sorted(set(types))}); "
            "ndmesh reads simplex meshes only"
        )
    picked = [i for i, t in enumerate(types) if t == kind]
    cells = np.concatenate([np.asarray(m.cells[i].data) for i in picked])
    cell_data = {}
    for name, blocks in m.cell_data.items():
        if ":" in name or name in ("facet_normals", "boundary_id"):
            continue
        arr = np.concatenate([np.asarray(blocks[i]) for i in picked])
        cell_data[name] = arr.astype(arr.dtype.newbyteorder("="))
    return Mesh(points, checked_cells(cells, len(points), points.shape[1], source)), cell_data
