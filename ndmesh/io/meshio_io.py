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

from ..errors import MeshIOError, MissingDependencyError, require
from ..mesh import Mesh
from . import groups, metadata
from .guards import checked_cells, checked_points
from .metadata import QUALITY_NOTE  # noqa: F401  (the note on radius_ratio in .vtu files)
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
    """A ``meshio.Mesh`` with one triangle (2-D) or tetra (3-D) block, and the boundary groups.

    Parameters
    ----------
    mesh : Mesh
        ``points : (n, 2 or 3) float``, ``cells : (m, d + 1) int``.
    cell_data : dict of str to (m,) or (m, k) array, optional

    Returns
    -------
    meshio.Mesh
        When ``mesh.boundary_groups`` is not empty, the boundary facets
        ``(b, d)`` follow as a second block (lines or triangles, in
        ``mesh.boundary_facets()`` order) and ``cell_sets[name]`` is
        ``[empty, indices]``, per block; cell arrays are NaN (or -1) there.
        ``skfem.MeshTet.from_meshio`` reads the groups as ``boundaries``.

    Examples
    --------
    >>> m = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    >>> to_meshio(m).cells[0].type
    'triangle'
    >>> to_meshio(m.with_boundary_groups({"bottom": [0]})).cell_sets["bottom"][1].tolist()
    [0]
    """
    import meshio

    if mesh.dim not in CELL_TYPE:
        raise MeshIOError(
            f"meshio formats hold 2-D and 3-D meshes only, this one is {mesh.dim}-D: "
            "write it as .npz instead"
        )
    data = {name: [np.asarray(a)] for name, a in (cell_data or {}).items()}
    m = meshio.Mesh(
        np.array(mesh.points), [(CELL_TYPE[mesh.dim], np.array(mesh.cells))], cell_data=data
    )
    if mesh.boundary_groups:
        groups.add_cell_sets(m, mesh)
    return m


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


# Formats that keep the boundary groups (see ndmesh.io.groups).
GROUP_FORMATS = {"vtu", "vtk", "xdmf", "gmsh"}
GMSH_VERSIONS = {"2.2": "gmsh22", "4.1": "gmsh"}


def write(path, mesh, cell_data, *, file_format, boundary_tags=None, version=None, **options):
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
        :func:`ndmesh.tags.boundary_tags`): written as the groups
        ``boundary_<id>`` of number ``id`` instead of ``mesh.boundary_groups``.
    version : str, optional
        ``.msh`` only: ``"2.2"`` (the default) or ``"4.1"``.
    **options
        Passed to meshio's writer, overriding the defaults in :data:`FORMATS`.

    Notes
    -----
    How each format holds the groups: :mod:`ndmesh.io.groups`. Medit files
    hold none (logged). Every format but Medit's keeps ``h``, ``seed`` and the
    ndmesh version (:mod:`ndmesh.io.metadata`).
    """
    import meshio

    numbers = None
    if boundary_tags is not None:
        ids = np.asarray(boundary_tags)
        numbers = {f"boundary_{k}": k for k in np.unique(ids).tolist()}
        mesh = mesh.with_boundary_groups(
            {name: np.flatnonzero(ids == k) for name, k in numbers.items()}
        )
    if version is not None and (file_format != "gmsh" or version not in GMSH_VERSIONS):
        raise MeshIOError(f"version= is an option of .msh files, '2.2' or '4.1'; got {version!r}")
    if mesh.boundary_groups and file_format not in GROUP_FORMATS:
        log.info("%s files hold no boundary groups: %s not written", file_format,
                 list(mesh.boundary_groups))
        mesh = mesh.with_boundary_groups({})
    numbered = groups.numbered(mesh, numbers)
    opts = {"file_format": file_format, **FORMATS[file_format], **options}
    version = version or "2.2"
    if file_format == "gmsh":
        opts["file_format"] = GMSH_VERSIONS[version]
    if file_format == "gmsh" and numbered:
        m = groups.gmsh_mesh(mesh, _padded(mesh.points), cell_data, numbered, version=version)
    else:
        m = to_meshio(mesh, cell_data=cell_data)
        if file_format in NEEDS_3D_POINTS:
            m.points = _padded(m.points)
        if file_format == "gmsh":  # explicit tags, else meshio warns and pads zeros
            ones = np.ones(len(mesh.cells), dtype=np.int32)
            m.cell_data.update({"gmsh:physical": [ones], "gmsh:geometrical": [ones]})
        elif numbered:
            groups.add_arrays(m, mesh, numbered, file_format)
    if file_format == "xdmf":
        _require_h5py()
    if file_format == "vtk":  # meshio names int32 "vtktypeint32", which VTK's legacy reader refuses
        m.cell_data = {
            name: [b.astype(np.int64) if np.issubdtype(b.dtype, np.integer) else b for b in map(np.asarray, blocks)]
            for name, blocks in m.cell_data.items()
        }
    with quiet_meshio():
        meshio.write(path, m, **opts)
    _add_record(path, file_format, mesh.info, quality="radius_ratio" in cell_data)


def _add_record(path, file_format, info, *, quality):
    """Write h, seed and version into the file meshio wrote (see :mod:`ndmesh.io.metadata`)."""
    if file_format == "vtu":  # meshio's writer drops field data
        metadata.add_vtu_fields(path, metadata.field_arrays(info, quality=quality))
    elif file_format == "vtk":
        if not metadata.add_vtk_fields(path, metadata.field_arrays(info)):
            log.info("%s: not laid out as expected; h, seed and version not written", path)
    elif file_format == "gmsh":
        metadata.add_msh_section(path, info)
    elif file_format == "xdmf":
        metadata.add_xdmf_information(path, info)


XDMF_NEEDS = ".xdmf files need h5py, the xdmf extra"


def _require_h5py():
    try:
        import h5py  # noqa: F401  (meshio's XDMF reader and writer import it)
    except ImportError as exc:
        raise MissingDependencyError(
            f"{XDMF_NEEDS}: pip install 'ndmesh[xdmf]' (or use .vtu, .msh or .npz)"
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
    mesh, cell_data = from_meshio(m, source=path, file_format=file_format)
    kept = metadata.read_record(path, file_format)  # .msh and .xdmf
    if kept:
        mesh = mesh.with_info(**kept)
    return mesh, cell_data


def from_meshio(m, *, source="the file", file_format=None):
    """``(Mesh, cell_data)`` from a ``meshio.Mesh``: tetrahedra, else planar triangles.

    The boundary groups come from the facet blocks' cell sets, Gmsh
    physical groups or ``skfem:b:`` arrays (see :mod:`ndmesh.io.groups`);
    ``info`` gets ``h``, ``seed`` and ``ndmesh_version`` from the field
    data of a ``.vtu`` or ``.vtk`` file (see :mod:`ndmesh.io.metadata`;
    :func:`read` adds those of ``.msh`` and ``.xdmf`` files).

    Parameters
    ----------
    m : meshio.Mesh
    source : str
        Named in error messages.
    file_format : str, optional
        meshio's name of the file's format (legacy ``"vtk"`` escapes spaces
        in the names of groups).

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
    info = metadata.from_field_data(m.field_data)  # h, seed, version from a .vtu or .vtk
    mesh = Mesh(points, checked_cells(cells, len(points), points.shape[1], source), info)
    found = groups.read_groups(m, mesh, picked, source=source, file_format=file_format)
    return (mesh.with_boundary_groups(found) if found else mesh), cell_data
