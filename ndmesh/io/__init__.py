"""Reading and writing meshes; the format follows the file suffix.

=========================  =========  ==========================================
suffix                     dims       notes
=========================  =========  ==========================================
``.npz``                   any        native, exact, keeps ``info`` (JSON part)
``.vtu``                   2, 3       VTK XML, with cell arrays; keeps ``h``,
                                      ``seed``, the version (field data)
``.vtk``                   2, 3       VTK legacy binary, with cell arrays;
                                      keeps ``h``, ``seed``, the version
``.msh``                   2, 3       Gmsh 2.2 binary (``version="4.1"``: 4.1;
                                      reads both); keeps the same record
``.xdmf``                  2, 3       XDMF 3, data inline (needs h5py: the
                                      ``xdmf`` extra); keeps the same record
``.mesh``                  2, 3       Medit, no cell arrays, no groups
``.stl`` ``.obj``          3          the outward boundary surface only
=========================  =========  ==========================================

:data:`FORMATS` maps each suffix to its ``(reader, writer)`` pair. A reader
takes a path and returns ``(Mesh, cell_data)``; a writer takes
``(path, mesh, cell_data, **options)``. Writes are atomic (temp file beside
the target, then rename), and every failure is a :class:`MeshIOError`.

A mesh's ``boundary_groups`` (named sets of boundary facets) go into every
format but ``.mesh``, ``.stl`` and ``.obj``, and come back on reading:
``.npz`` stores the index arrays, ``.msh`` named physical groups, ``.vtu``,
``.vtk`` and ``.xdmf`` a block of boundary facets with cell arrays (see
:mod:`ndmesh.io.groups` and ``docs/boundary-groups.md``).

The ``radius_ratio`` cell array is ndmesh's ``q = d·r/R`` in ``(0, 1]`` (1 for
the regular simplex); VTK's own ``radius_ratio`` filter reports ``R/(d·r) = 1/q``.
"""

from __future__ import annotations

import importlib.util
import os
from functools import partial
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import MeshIOError, MissingDependencyError, NdmeshError
from ..mesh import Mesh
from . import meshio_io, npz, surface
from .atomic import atomic_path


def _meshio(fmt):
    return partial(meshio_io.read, file_format=fmt), partial(meshio_io.write, file_format=fmt)


def _surface(fmt):
    return partial(meshio_io.read, file_format=fmt), partial(surface.write, file_format=fmt)


FORMATS = {
    ".npz": (npz.read, npz.write),
    ".vtu": _meshio("vtu"),
    ".vtk": _meshio("vtk"),
    ".msh": _meshio("gmsh"),
    ".xdmf": _meshio("xdmf"),
    ".mesh": _meshio("medit"),
    ".stl": _surface("stl"),
    ".obj": _surface("obj"),
}
# Dimensions each suffix can write (None: any); missing suffixes take 2 and 3.
DIMS = {".npz": None, ".stl": (3,), ".obj": (3,)}
# Suffixes whose files carry per-cell arrays.
CELL_ARRAYS = {".npz", ".vtu", ".vtk", ".msh", ".xdmf"}


def _suffix(path):
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in FORMATS:
        raise MeshIOError(
            f"unknown mesh file suffix {suffix or '(none)'!r} in {os.fspath(path)!r}; "
            f"supported: {', '.join(sorted(FORMATS))}"
        )
    return suffix


# What a suffix's writer needs beyond the core: (module, extra, message).
NEEDS = {".xdmf": ("h5py", "xdmf", meshio_io.XDMF_NEEDS)}


PathLike = str | os.PathLike[str]


def check_writable(path: PathLike, dim: int) -> str:
    """Raise :class:`MeshIOError` unless a ``dim``-D mesh can be written to ``path``.

    Lets a caller fail before spending time on a mesh it cannot save: the
    suffix, the dimensions it holds, the folder, and the optional package
    its writer needs (:data:`NEEDS`: h5py for ``.xdmf``, a
    :class:`~ndmesh.errors.MissingDependencyError` naming the extra).
    """
    suffix = _suffix(path)
    if suffix in NEEDS:
        module, extra, message = NEEDS[suffix]
        if importlib.util.find_spec(module) is None:
            raise MissingDependencyError(
                f"{message}: pip install 'ndmesh[{extra}]' (or write .vtu, .msh or .npz)"
            )
    dims = DIMS.get(suffix, (2, 3))
    if dims is not None and dim not in dims:
        hint = "write .npz" if dim > 3 else "write .vtu, .msh or .npz"
        raise MeshIOError(
            f"{suffix} files hold {' or '.join(map(str, dims))}-D meshes, not {dim}-D: {hint}"
        )
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise MeshIOError(f"cannot write {path}: the folder {folder} does not exist")
    return suffix


def _check_readable(path):
    path = os.fspath(path)
    suffix = _suffix(path)
    if not os.path.exists(path):
        raise MeshIOError(f"no such file: {path}")
    if not os.path.isfile(path):
        raise MeshIOError(f"{path} is not a file")
    if os.path.getsize(path) == 0:
        raise MeshIOError(f"{path} is empty")
    return path, suffix


@overload
def read(path: PathLike, *, with_cell_data: Literal[False] = False) -> Mesh: ...
@overload
def read(path: PathLike, *, with_cell_data: Literal[True]) -> tuple[Mesh, dict[str, NDArray[Any]]]: ...


def read(
    path: PathLike, *, with_cell_data: bool = False
) -> Mesh | tuple[Mesh, dict[str, NDArray[Any]]]:
    """Read a mesh; the format follows the suffix (see the module table).

    Parameters
    ----------
    path : str or os.PathLike
    with_cell_data : bool
        Also return the file's per-cell arrays.

    Returns
    -------
    mesh : Mesh
        Triangles for planar data, tetrahedra for 3-D, any simplex for ``.npz``.
    cell_data : dict of str to (m,) array
        Only with ``with_cell_data=True``.

    Examples
    --------
    >>> mesh = read("ball.vtu")  # doctest: +SKIP
    """
    path, suffix = _check_readable(path)
    reader = FORMATS[suffix][0]
    try:
        mesh, cell_data = reader(path)
    except (MeshIOError, MissingDependencyError):  # already say what to do
        raise
    except Exception as exc:  # meshio, numpy, XML, zip: all mean a bad file
        raise MeshIOError(
            f"could not read {path} as {suffix} (corrupt, truncated or another "
            f"format?): {type(exc).__name__}: {exc}"
        ) from exc
    return (mesh, cell_data) if with_cell_data else mesh


def read_surface(path: PathLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Read an STL or OBJ triangle surface.

    Returns
    -------
    points : (n, 3) float
    triangles : (k, 3) int
    """
    path, suffix = _check_readable(path)
    if suffix not in (".stl", ".obj"):
        raise MeshIOError(f"read_surface reads .stl and .obj files, not {suffix}")
    try:
        return surface.read_surface(path, file_format=suffix[1:])
    except MeshIOError:
        raise
    except Exception as exc:
        raise MeshIOError(f"could not read {path}: {type(exc).__name__}: {exc}") from exc


def quality_arrays(mesh: Mesh) -> dict[str, NDArray[np.float64]]:
    """Per-cell quality arrays from :func:`ndmesh.quality.cell_arrays`, if it exists.

    Returns
    -------
    dict of str to (m,) float
        Empty when ``ndmesh.quality`` (or its ``cell_arrays``) is not available.
    """
    try:
        from .. import quality
    except ModuleNotFoundError as exc:
        if exc.name != "ndmesh.quality":
            raise
        return {}
    cell_arrays = getattr(quality, "cell_arrays", None)
    if cell_arrays is None or len(mesh.cells) == 0:
        return {}
    return dict(cell_arrays(mesh.points, mesh.cells))


def _cell_data(mesh, suffix, quality, extra):
    if suffix not in CELL_ARRAYS:
        return {}
    data = quality_arrays(mesh) if quality else {}
    for name, a in (extra or {}).items():
        shape = getattr(a, "shape", None)
        if not isinstance(name, str) or shape is None or len(shape) not in (1, 2):
            raise MeshIOError(f"cell_data[{name!r}] must be an (m,) or (m, k) array")
        if shape[0] != len(mesh.cells):
            raise MeshIOError(
                f"cell_data[{name!r}] has {shape[0]} rows but the mesh has {len(mesh.cells)} cells"
            )
        data[name] = a
    return data


# Suffixes that can carry the boundary facets and their patch ids.
BOUNDARY_TAGS = {".vtu", ".vtk", ".msh", ".xdmf"}
# Suffixes that keep a mesh's boundary groups.
GROUPS = BOUNDARY_TAGS | {".npz"}


def _checked_tags(mesh, suffix, tags):
    if suffix not in BOUNDARY_TAGS:
        raise MeshIOError(
            f"{suffix} files cannot hold boundary tags: write {', '.join(sorted(BOUNDARY_TAGS))}"
        )
    t = np.asarray(tags)
    n = len(mesh.boundary_facets())
    if t.shape != (n,) or not np.issubdtype(t.dtype, np.integer) or (n and t.min() < 0):
        raise MeshIOError(
            f"boundary_tags must be {n} non-negative integers, one per boundary facet "
            f"(from ndmesh.tags.boundary_tags), got shape {t.shape}"
        )
    return t


def write(
    path: PathLike,
    mesh: Mesh,
    *,
    quality: bool = True,
    cell_data: dict[str, ArrayLike] | None = None,
    boundary_tags: ArrayLike | None = None,
    **options: Any,
) -> None:
    """Write ``mesh`` atomically; the format follows the suffix (see the module table).

    Parameters
    ----------
    path : str or os.PathLike
    mesh : Mesh
    quality : bool
        Attach the per-cell quality arrays (``radius_ratio``, ``mean_ratio``,
        ``min_dihedral_deg``, ``max_dihedral_deg``, ``volume``) to formats
        with cell arrays, when :mod:`ndmesh.quality` provides them.
    cell_data : dict of str to (m,) array, optional
        More per-cell arrays; they win over quality arrays of the same name.
    boundary_tags : (b,) int, optional
        Patch id of each of ``mesh.boundary_facets()`` (see
        :func:`ndmesh.tags.boundary_tags`), written instead of
        ``mesh.boundary_groups`` as groups ``boundary_<id>`` (Gmsh physical
        tag id + 1, ``boundary_id`` = id); ``.vtu``, ``.vtk``, ``.msh`` and
        ``.xdmf`` only.
    **options
        Passed to the format's writer, e.g. ``binary=False`` for ``.vtk``,
        ``version="4.1"`` for ``.msh``.

    Notes
    -----
    ``mesh.boundary_groups`` are written to every format but ``.mesh``,
    ``.stl`` and ``.obj``. The boundary facets then follow the cells as a
    second cell block (triangles in 3-D, lines in 2-D). In ``.vtu``, ``.vtk``
    and ``.xdmf`` they carry the cell array ``boundary_id``, the group's
    position (-1 on the volume cells; in ParaView, threshold ``boundary_id``
    ≥ 0 to see the groups), and each group has a cell array
    ``skfem:b:<name>`` that scikit-fem reads. In ``.msh`` they form the
    physical groups of those names, tag position + 1; the cells are the
    physical group ``domain`` with the next free tag. Gmsh 2.2 files with
    groups hold no other cell arrays (meshio cannot read them back).

    Examples
    --------
    >>> write("square.vtu", mesh)  # doctest: +SKIP
    """
    if not isinstance(mesh, Mesh):
        raise MeshIOError(f"write needs an ndmesh.Mesh, got {type(mesh).__name__}")
    path = os.fspath(path)
    suffix = check_writable(path, mesh.dim)
    if len(mesh.cells) == 0 and suffix != ".npz":
        raise MeshIOError(f"the mesh has no cells, {suffix} cannot hold that: write .npz")
    data = _cell_data(mesh, suffix, quality, cell_data)
    writer = FORMATS[suffix][1]
    if boundary_tags is not None:
        options["boundary_tags"] = _checked_tags(mesh, suffix, boundary_tags)
    try:
        with atomic_path(path) as tmp:
            writer(tmp, mesh, data, **options)
    except NdmeshError:
        raise
    except Exception as exc:
        raise MeshIOError(f"could not write {path}: {type(exc).__name__}: {exc}") from exc


__all__ = ["FORMATS", "GROUPS", "check_writable", "quality_arrays", "read", "read_surface", "write"]
