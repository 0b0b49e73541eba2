"""Boundary groups in meshio meshes and in the files meshio writes.

In memory a group is a name and the indices of its facets in
``mesh.boundary_facets()`` (:attr:`ndmesh.Mesh.boundary_groups`). Outside:

``meshio.Mesh`` (:func:`add_cell_sets`)
    The boundary facets as a second cell block (lines in 2-D, triangles in
    3-D, in ``boundary_facets()`` order) and ``cell_sets[name] = [empty,
    indices]``: meshio's convention, which ``skfem.Mesh.from_meshio`` reads.
``.vtu``, ``.vtk``, ``.xdmf`` (:func:`add_arrays`)
    The same facet block, the cell array ``boundary_id`` (the group's number
    on its facets, -1 on the cells and on facets in no group: threshold it in
    ParaView) and one array ``skfem:b:<name>`` per group in scikit-fem's own
    encoding (per cell, bit ``j`` is set when the cell's local facet ``j``,
    in scikit-fem's numbering, is in the group), so ``skfem.Mesh.load``
    reads the names. Legacy ``.vtk`` allows no spaces in array names: there
    a space is written ``%20`` (and ``%`` as ``%25``).
``.msh`` (:func:`gmsh_mesh`)
    One facet block per group, in the physical group of tag number + 1 named
    in ``$PhysicalNames`` (meshio's ``field_data``: name to ``[tag, dim]``);
    the cells form the physical group ``domain`` whose tag is one more than
    the largest boundary tag, so no two groups share a tag. Gmsh 4.1 files
    also get one geometrical entity per group (``gmsh:dim_tags``); they list
    the nodes entity by entity, so a 4.1 file read back numbers the vertices
    in that order (the same mesh and groups, renumbered).

:func:`read_groups` takes them back from any of these, the first it finds of:
cell sets (Gmsh 4.1), named physical groups (Gmsh 2.2), ``skfem:b:`` arrays,
and ``boundary_id`` (older ndmesh files; named ``boundary_<id>``). Facets of
the file that are not boundary facets of the mesh (interfaces) are left out.
"""

import logging

import numpy as np

from ..errors import MeshIOError
from ..simplices import boundary_facets

log = logging.getLogger(__name__)

FACET_TYPE = {2: "line", 3: "triangle"}
SKFEM = "skfem:b:"
# scikit-fem's local facet number of the facet opposite the cell's vertex i
# (RefTri.facets [[0, 1], [1, 2], [0, 2]], RefTet.facets [[0, 1, 2], [0, 1, 3], ...]),
# with the vertices ordered as it orders them: MeshTri1 sorts each triangle's
# vertex numbers (sort_t=True), MeshTet1 keeps the tetrahedra as given.
SKFEM_FACET = {2: np.array([1, 2, 0]), 3: np.array([3, 2, 1, 0])}
SKFEM_SORTS = {2: True, 3: False}
VOLUME_NAME = "domain"


def numbered(mesh, numbers=None):
    """``[(name, number, indices)]`` of ``mesh.boundary_groups``.

    Parameters
    ----------
    mesh : Mesh
    numbers : dict of str to int, optional
        The number of each group (its ``boundary_id``; Gmsh tag number + 1);
        by default its position.
    """
    numbers = numbers or {}
    return [
        (name, int(numbers.get(name, k)), idx)
        for k, (name, idx) in enumerate(mesh.boundary_groups.items())
    ]


def _padded(cell_data, b):
    """Each cell array with a second block of ``b`` fill values (NaN, or -1 for integers)."""
    out = {}
    for name, blocks in cell_data.items():
        a = np.asarray(blocks[0])
        fill = np.nan if np.issubdtype(a.dtype, np.floating) else -1
        out[name] = [a, np.full((b,) + a.shape[1:], fill, dtype=a.dtype)]
    return out


def add_cell_sets(m, mesh):
    """Append the facet block and the groups as ``cell_sets`` to ``m`` (one volume block)."""
    import meshio

    facets = mesh.boundary_facets()
    m.cells.append(meshio.CellBlock(FACET_TYPE[mesh.dim], facets))
    m.cell_data = _padded(m.cell_data, len(facets))
    m.cell_sets = {
        name: [np.empty(0, dtype=np.int64), np.array(idx)]
        for name, idx in mesh.boundary_groups.items()
    }


def _skfem_order(cells, d):
    """The cells' vertices in the order scikit-fem numbers their facets by."""
    return np.sort(cells, axis=1) if SKFEM_SORTS[d] else np.asarray(cells)


def _skfem_facets(mesh):
    """Owning cell ``(b,)`` and scikit-fem's local number ``(b,)`` of each boundary facet."""
    facets, owner = boundary_facets(mesh.cells, with_cells=True)
    corners = _skfem_order(mesh.cells[owner], mesh.dim)
    on_facet = (corners[:, :, None] == facets[:, None, :]).any(axis=2)
    return owner, SKFEM_FACET[mesh.dim][np.argmin(on_facet, axis=1)]


def array_name(name, file_format):
    """The cell-array name of a group: ``skfem:b:<name>`` (spaces escaped in legacy VTK)."""
    if file_format == "vtk":
        name = name.replace("%", "%25").replace(" ", "%20")
    return SKFEM + name


def add_arrays(m, mesh, groups, file_format):
    """Turn ``m``'s cell sets (from :func:`add_cell_sets`) into cell arrays.

    Parameters
    ----------
    m : meshio.Mesh
        With the volume block and the facet block.
    mesh : Mesh
    groups : list of (str, int, (k,) int)
        From :func:`numbered`.
    file_format : str
        ``"vtu"``, ``"vtk"`` or ``"xdmf"``.
    """
    m.cell_sets = {}
    n, b = len(mesh.cells), len(m.cells[1].data)
    ids = np.full(b, -1, dtype=np.int32)
    for _, number, idx in reversed(groups):  # a facet in two groups shows the first
        ids[idx] = number
    m.cell_data["boundary_id"] = [np.full(n, -1, dtype=np.int32), ids]
    owner, local = _skfem_facets(mesh)
    bit = 1 << local
    for name, _, idx in groups:
        code = np.zeros(n, dtype=np.int32)
        np.bitwise_or.at(code, owner[idx], bit[idx].astype(np.int32))
        m.cell_data[array_name(name, file_format)] = [code, np.zeros(b, dtype=np.int32)]


def _volume_name(names):
    name, k = VOLUME_NAME, 1
    while name in names:
        k += 1
        name = f"{VOLUME_NAME} {k}"
    return name


def _node_entities(mesh, groups, volume_tag):
    """``gmsh:dim_tags (n, 2)``: a Gmsh 4.1 entity per node, every entity with a node.

    meshio's 4.1 writer lists only the entities that hold nodes, so each group
    (smallest first) and then the volume get a node of their own; the other
    nodes of a group's facets go to the first group that has them, the rest
    to the volume.
    """
    d = mesh.dim
    facets = mesh.boundary_facets()
    dim_tags = np.tile([d, volume_tag], (len(mesh.points), 1))
    for _, number, idx in reversed(groups):
        dim_tags[np.unique(facets[idx])] = [d - 1, number + 1]
    own = np.zeros(len(mesh.points), dtype=bool)
    for _, number, idx in sorted(groups, key=lambda g: len(np.unique(facets[g[2]]))):
        free = np.setdiff1d(facets[idx], np.flatnonzero(own))
        if len(free) == 0:
            raise MeshIOError(
                "these boundary groups are too small to be Gmsh 4.1 entities (each needs a "
                "vertex of its own): write Gmsh 2.2 (the default)"
            )
        own[free[0]] = True
        dim_tags[free[0]] = [d - 1, number + 1]
    if not (dim_tags[:, 0] == d).any():
        if own.all():
            raise MeshIOError("no vertex is left for the volume's Gmsh 4.1 entity: write Gmsh 2.2")
        dim_tags[np.argmin(own)] = [d, volume_tag]
    return dim_tags


def gmsh_mesh(mesh, points, cell_data, groups, *, version):
    """A ``meshio.Mesh`` for Gmsh with the groups as named physical groups.

    Parameters
    ----------
    mesh : Mesh
    points : (n, 3) float
        The points, padded to 3-D.
    cell_data : dict of str to (m,) array
        Kept in 4.1 files only: meshio cannot read 2.2 element data of
        several blocks back.
    groups : list of (str, int, (k,) int)
        From :func:`numbered`.
    version : str
        ``"2.2"`` or ``"4.1"``.
    """
    import meshio

    d = mesh.dim
    facets = mesh.boundary_facets()
    volume_tag = max((number for _, number, _ in groups), default=-1) + 2
    blocks = [meshio.CellBlock({2: "triangle", 3: "tetra"}[d], np.array(mesh.cells))]
    tags = [np.full(len(mesh.cells), volume_tag, dtype=np.int32)]
    for _, number, idx in groups:
        blocks.append(meshio.CellBlock(FACET_TYPE[d], facets[idx]))
        tags.append(np.full(len(idx), number + 1, dtype=np.int32))
    field_data = {name: np.array([number + 1, d - 1]) for name, number, _ in groups}
    field_data[_volume_name(field_data)] = np.array([volume_tag, d])
    data = {"gmsh:physical": tags, "gmsh:geometrical": [t.copy() for t in tags]}
    point_data = {}
    if version == "4.1":
        point_data["gmsh:dim_tags"] = _node_entities(mesh, groups, volume_tag)
        for name, a in cell_data.items():
            a = np.asarray(a)
            fill = np.nan if np.issubdtype(a.dtype, np.floating) else -1
            data[name] = [a] + [
                np.full((len(i),) + a.shape[1:], fill, dtype=a.dtype) for _, _, i in groups
            ]
    elif cell_data:
        log.info(".msh 2.2 with boundary groups: cell arrays %s not written", sorted(cell_data))
    return meshio.Mesh(points, blocks, cell_data=data, field_data=field_data, point_data=point_data)


# -- reading ---------------------------------------------------------------------------
def _indices(facets, rows):
    """Index of each of ``rows (r, d)`` in ``facets (b, d)`` as vertex sets, -1 if absent."""
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64)
    both = np.sort(np.concatenate([facets, rows]), axis=1)
    _, inverse = np.unique(both, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    where = np.full(inverse.max() + 1, -1, dtype=np.int64)
    where[inverse[: len(facets)]] = np.arange(len(facets))
    return where[inverse[len(facets) :]]


def _from_cell_sets(m, facet_blocks):
    out = {}
    for name, members in m.cell_sets.items():
        if name.startswith("gmsh:"):
            continue
        rows = [
            np.asarray(m.cells[i].data)[np.asarray(members[i], dtype=np.int64)]
            for i in facet_blocks
            if members[i] is not None and len(members[i])
        ]
        if rows:
            out[name] = np.concatenate(rows)
    return out


def _from_physical(m, facet_blocks, d):
    physical = m.cell_data.get("gmsh:physical")
    if physical is None:
        return {}
    names = {int(v[0]): k for k, v in m.field_data.items() if len(v) >= 2 and int(v[1]) == d - 1}
    out = {}
    for i in facet_blocks:
        tags = np.asarray(physical[i])
        for t in np.unique(tags).tolist():
            rows = np.asarray(m.cells[i].data)[tags == t]
            out.setdefault(names.get(t, f"physical {t}"), []).append(rows)
    return {name: np.concatenate(rows) for name, rows in out.items()}


def _from_skfem(m, cells, volume_blocks, d, escaped):
    out = {}
    opposite = np.argsort(SKFEM_FACET[d])  # local facet j omits vertex opposite[j]
    cells = _skfem_order(cells, d)
    for key, blocks in m.cell_data.items():
        if not key.startswith(SKFEM):
            continue
        name = key[len(SKFEM) :]
        if escaped:
            name = name.replace("%20", " ").replace("%25", "%")
        code = np.concatenate([np.asarray(blocks[i]) for i in volume_blocks]).astype(np.int64)
        rows = [np.delete(cells[(code >> j) & 1 == 1], opposite[j], axis=1) for j in range(d + 1)]
        out[name] = np.concatenate(rows)
    return out


def _from_ids(m, facet_blocks):
    ids = m.cell_data.get("boundary_id")
    if ids is None:
        return {}
    out = {}
    for i in facet_blocks:
        tags = np.asarray(ids[i])
        for t in np.unique(tags[tags >= 0]).tolist():
            out.setdefault(f"boundary_{t}", []).append(np.asarray(m.cells[i].data)[tags == t])
    return {name: np.concatenate(rows) for name, rows in out.items()}


def read_groups(m, mesh, volume_blocks, *, source="the file", file_format=None):
    """The boundary groups that ``m`` holds for ``mesh`` (see the module notes).

    Parameters
    ----------
    m : meshio.Mesh
    mesh : Mesh
        The volume mesh read from ``m``.
    volume_blocks : list of int
        The blocks of ``m`` that hold ``mesh.cells``, in order.
    source : str
        Named in the log.
    file_format : str, optional
        ``"vtk"``: array names have their spaces escaped (:func:`array_name`).

    Returns
    -------
    dict of str to (k,) int64
        Name to sorted indices into ``mesh.boundary_facets()``.
    """
    d = mesh.dim
    facet_blocks = [i for i, b in enumerate(m.cells) if b.type == FACET_TYPE[d]]
    found = (
        _from_cell_sets(m, facet_blocks)
        or _from_physical(m, facet_blocks, d)
        or _from_skfem(m, mesh.cells, volume_blocks, d, escaped=file_format == "vtk")
        or _from_ids(m, facet_blocks)
    )
    facets = mesh.boundary_facets()
    groups = {}
    for name, rows in found.items():
        idx = _indices(facets, np.asarray(rows, dtype=np.int64))
        if (idx < 0).any():
            log.info(
                "%s: %d facets of group %r are not on the boundary, left out",
                source,
                int((idx < 0).sum()),
                name,
            )
        idx = np.unique(idx[idx >= 0])
        if len(idx):
            groups[name] = idx
    return groups
