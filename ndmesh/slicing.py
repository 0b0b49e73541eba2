"""Exact slices of 3-D and 4-D simplex meshes by a hyperplane ``n·x = c``.

Every vertex gets a side ``-1``, ``0`` or ``+1`` from its signed distance
``s = n·x - c``; a vertex with ``|s| <= tol · L`` (``L`` the largest extent
of the mesh's bounding box) counts as *on the plane*. The slice then is the
exact section of the mesh whose on-plane vertices have been snapped onto the
plane:

* a cell with vertices on both sides (``-1`` and ``+1``) gives one cell, whose
  points are the crossings of its cut edges (one shared point per edge of the
  mesh) and its on-plane vertices (one shared point per vertex). With ``a``
  vertices on one side, ``b`` on the other and ``z`` on the plane, the cell is
  the product of an ``(a-1)``- and a ``(b-1)``-simplex joined with a
  ``(z-1)``-simplex. From a 4-simplex: a tetrahedron (one vertex alone on its
  side), a wedge (2 and 3) or, only when a vertex lies on the plane, a pyramid
  (2, 1 and 2). From a tetrahedron: a triangle, or a quadrilateral (2 and 2).
* a facet that lies in the plane (``d`` vertices on it) is one cell of the
  slice, taken once; its parent is the lower id of the cells that share it.
* a cell that only touches the plane (no vertex on the other side, fewer than
  ``d`` on it) gives nothing.

So the slice is conforming and has no duplicate points, no duplicate cells
and no zero-volume cells. Its cells are oriented positively in VTK's node
order (``tetra``, ``wedge``, ``pyramid``; ``triangle``, ``quad``
counterclockwise). ``split=True`` cuts every wedge into 3 tetrahedra, every
pyramid into 2 and every quadrilateral into 2 triangles, each quadrilateral
face by its diagonal through the face's lowest point id; faces shared by
neighbours are then cut alike, so the simplex slice is conforming too, and the
lowest-id rule never leaves a wedge that cannot be split (Dompierre et al.
1999, "How to subdivide pyramids, prisms and hexahedra into tetrahedra").
"""

from dataclasses import dataclass, field

import numpy as np

from .errors import NdmeshError
from .polytopes import boundary, oriented, simplices_of

VTK_TYPES = {"tetra": 10, "wedge": 13, "pyramid": 14, "triangle": 5, "quad": 9}
TYPES = {4: ("tetra", "wedge", "pyramid"), 3: ("triangle", "quad")}


@dataclass(frozen=True, eq=False)
class Slice:
    """The section of a d-D mesh by a hyperplane: a conforming (d-1)-D mesh.

    Attributes
    ----------
    points : (k, d - 1) float
        Coordinates in the plane's frame (for ``axis=i``: the other axes).
    ambient : (k, d) float
        The same points in the parent's space.
    cells : dict of str to (m_t, n_t) int
        meshio cell type (``tetra``, ``wedge``, ``pyramid``; ``triangle``,
        ``quad``) to its cells, VTK node order, positively oriented.
    cell_data : dict of str to dict of str to (m_t,) array
        Name to cell type to values: ``parent`` (the cut cell's id),
        ``parent_<metric>`` (the parent's quality and volume), ``volume``,
        ``radius_ratio``, ``mean_ratio`` (a wedge, pyramid or quad: the worst
        of the simplices of its split).
    boundary : (b, d - 1) int
        The slice's boundary simplices (triangles or segments, outward).
    normal : (d,) float
        Unit normal of the plane ``normal · x = offset``.
    offset : float
    frame : (d - 1, d) float
        Orthonormal rows spanning the plane: ``points = ambient @ frame.T``.
    """

    points: np.ndarray
    ambient: np.ndarray
    cells: dict
    cell_data: dict
    boundary: np.ndarray
    normal: np.ndarray
    offset: float
    frame: np.ndarray = field(repr=False)

    @property
    def dim(self):
        """The slice's dimension, d - 1."""
        return self.points.shape[1]

    def volume(self):
        """The total (d-1)-volume of the slice."""
        return float(sum(v.sum() for v in self.cell_data["volume"].values()))

    def vtk_points(self):
        """``(k, 3)`` points for VTK: the plane's frame for a 3-D slice, the
        parent's space for a 2-D slice (so it shows in place)."""
        return self.points if self.dim == 3 else self.ambient

    def to_meshio(self):
        """A ``meshio.Mesh`` with one block per cell type and the cell data.

        meshio's wedge has the other orientation (its VTU writer reverses
        each triangle), so wedges are handed over as ``[0, 2, 1, 3, 5, 4]``.
        """
        import meshio

        kinds = list(self.cells)
        order = {"wedge": [0, 2, 1, 3, 5, 4]}
        return meshio.Mesh(
            self.vtk_points(),
            [(k, self.cells[k][:, order.get(k, slice(None))]) for k in kinds],
            cell_data={n: [d[k] for k in kinds] for n, d in self.cell_data.items()}
            if kinds
            else {},
        )

    def boundary_to_meshio(self):
        """The boundary as a ``meshio.Mesh`` (triangles, or lines for a 2-D slice)."""
        import meshio

        kind = "triangle" if self.dim == 3 else "line"
        return meshio.Mesh(self.vtk_points(), [(kind, self.boundary)])

    def to_pyvista(self):
        """A ``pyvista.UnstructuredGrid`` with the cell data (the ``viz`` extra)."""
        from .errors import require

        pv = require("pyvista", "viz")
        kinds = list(self.cells)
        if not kinds:
            return pv.UnstructuredGrid()
        grid = pv.UnstructuredGrid(
            {VTK_TYPES[k]: self.cells[k] for k in kinds}, np.array(self.vtk_points())
        )
        # UnstructuredGrid sorts nothing: its cells come in the order of the dict.
        for name, values in self.cell_data.items():
            grid.cell_data[name] = np.concatenate([values[k] for k in kinds])
        return grid


def _plane(dim, axis, value, normal, offset):
    """Unit normal ``(d,)``, offset and frame ``(d - 1, d)`` of the cutting plane."""
    if dim not in TYPES:
        raise NdmeshError(f"slices are made of 3-D and 4-D meshes, this one is {dim}-D")
    if (axis is None) == (normal is None):
        raise NdmeshError("give either axis and value, or normal and offset")
    if axis is not None:
        if not 0 <= int(axis) < dim or int(axis) != axis:
            raise NdmeshError(f"axis must be an integer in 0..{dim - 1}, got {axis!r}")
        if value is None or offset is not None:
            raise NdmeshError("slice(axis, value) takes a value, not an offset")
        normal, offset = np.eye(dim)[int(axis)], float(value)
    else:
        if offset is None or value is not None:
            raise NdmeshError("slice(normal=..., offset=...) takes an offset, not a value")
        normal = np.asarray(normal, dtype=np.float64)
        length = np.linalg.norm(normal) if normal.shape == (dim,) else 0.0
        if not np.isfinite(length) or length == 0:
            raise NdmeshError(f"normal must be a nonzero vector of length {dim}")
        normal, offset = normal / length, float(offset) / length
    if not np.isfinite(offset):
        raise NdmeshError(f"the slice value must be finite, got {offset}")
    axes = np.flatnonzero(np.abs(normal) == 1.0)
    if len(axes):  # a coordinate plane: the frame is the other axes, in order
        frame = np.delete(np.eye(dim), axes[0], axis=0)
    else:
        frame = np.linalg.svd(normal[None])[2][1:]
    return normal, offset, frame


def _keys(a, b, n):
    """Point keys: ``min·n + max`` for the crossing of edge (a, b), ``v·n + v`` for a vertex."""
    return np.minimum(a, b) * n + np.maximum(a, b)


def _section_cells(cells, side, n):
    """The slice's cells as point keys, by type, with their parent ids.

    Returns a list of ``(type, keys (m_t, n_t) int, parents (m_t,) int)``.
    """
    d = cells.shape[1] - 1
    neg, pos = (side[cells] < 0).sum(1), (side[cells] > 0).sum(1)
    zero = d + 1 - neg - pos
    order = np.argsort(side[cells], axis=1, kind="stable")
    ranked = np.take_along_axis(cells, order, axis=1)  # negative, on-plane, positive
    out = []
    for a, z, b in sorted({*zip(neg.tolist(), zero.tolist(), pos.tolist())}):
        if a == 0 or b == 0:
            continue
        ids = np.flatnonzero((neg == a) & (zero == z) & (pos == b))
        A, Z, B = ranked[ids, :a], ranked[ids, a : a + z], ranked[ids, a + z :]
        on = [_keys(Z[:, i], Z[:, i], n) for i in range(z)]
        if a == 1 or b == 1:
            lone, many = (A, B) if a == 1 else (B, A)
            cross = [_keys(lone[:, 0], many[:, j], n) for j in range(many.shape[1])]
            out.append((TYPES[d][0], np.column_stack(cross + on), ids))
        elif z == 0 and d == 4:  # 2 and 3: a wedge, one triangle per vertex of the pair
            two, three = (A, B) if a == 2 else (B, A)
            rows = [_keys(two[:, i], three[:, j], n) for i in (0, 1) for j in (0, 1, 2)]
            out.append(("wedge", np.column_stack(rows), ids))
        else:  # 2 and 2 (d = 3: a quad; d = 4, one on the plane: a pyramid over it)
            quad = [_keys(A[:, i], B[:, j], n) for i, j in ((0, 0), (0, 1), (1, 1), (1, 0))]
            out.append(("quad" if d == 3 else "pyramid", np.column_stack(quad + on), ids))
    flat = np.flatnonzero(zero == d)  # a facet in the plane, once
    if len(flat):
        rows = ranked[flat]
        facets = np.sort(rows[side[rows] == 0].reshape(-1, d), axis=1)
        facets, first = np.unique(facets, axis=0, return_index=True)
        out.append((TYPES[d][0], _keys(facets, facets, n), flat[first]))
    return out


def _point_coordinates(keys, points, s):
    """Coordinates ``(k, d)`` of the points with the given unique keys."""
    n = len(points)
    a, b = keys // n, keys % n
    t = np.zeros(len(keys))
    cut = a != b
    t[cut] = s[a[cut]] / (s[a[cut]] - s[b[cut]])
    return points[a] + t[:, None] * (points[b] - points[a])


def _own_arrays(kind, c, P):
    """``volume``, ``radius_ratio``, ``mean_ratio`` ``(m,)`` of the cells ``c``."""
    from .quality.measures import simplex_metrics

    simplex, owner = simplices_of(kind, c, P)
    m = simplex_metrics(P[simplex], keys=("volume", "radius_ratio", "mean_ratio"))
    volume = np.bincount(owner, weights=m["volume"], minlength=len(c))
    out = {"volume": volume}
    for key in ("radius_ratio", "mean_ratio"):
        worst = np.ones(len(c))
        np.minimum.at(worst, owner, m[key])
        out[key] = worst
    return out


def slice_mesh(mesh, axis=None, value=None, *, normal=None, offset=None, split=False,
               tol=1e-9, cell_data=None):  # fmt: skip
    """The exact section of a 3-D or 4-D mesh by a hyperplane (see the module doc).

    Parameters
    ----------
    mesh : Mesh
        ``points (n, d)``, ``cells (m, d + 1)``, ``d`` 3 or 4.
    axis : int, optional
        Cut the plane ``x[axis] = value``; or give ``normal`` and ``offset``.
    value : float, optional
    normal : (d,) float, optional
        The plane ``normal · x = offset`` (need not be a unit vector).
    offset : float, optional
    split : bool
        Cut wedges, pyramids and quadrilaterals into simplices, conformingly.
    tol : float
        Vertices within ``tol`` times the bounding box's largest extent of the
        plane count as on it.
    cell_data : dict of str to (m,) array, optional
        More per-cell arrays of the mesh, carried to the slice as ``parent_<name>``.

    Returns
    -------
    Slice

    Examples
    --------
    >>> import ndmesh
    >>> cube = ndmesh.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3]])
    >>> round(slice_mesh(cube, 2, 0.5).volume(), 6)
    0.125
    """
    from .quality.measures import cell_arrays

    points, cells, n = mesh.points, mesh.cells, len(mesh.points)
    normal, offset, frame = _plane(mesh.dim, axis, value, normal, offset)
    s = points @ normal - offset
    scale = float(np.ptp(points, axis=0).max()) if n else 0.0
    side = np.where(np.abs(s) <= tol * scale, 0, np.sign(s)).astype(np.int8)
    parts = _section_cells(cells, side, n)
    keys, inverse = np.unique(
        np.concatenate([k.ravel() for _, k, _ in parts] or [np.zeros(0, np.int64)]),
        return_inverse=True,
    )
    ambient = _point_coordinates(keys, points, s)
    P = ambient @ frame.T
    by_type, start = {}, 0
    for kind, k, ids in parts:
        c = inverse.ravel()[start : start + k.size].reshape(k.shape)
        start += k.size
        c = oriented(kind, c, P)
        if split:
            c, owner = simplices_of(kind, c, P)
            kind, ids = TYPES[mesh.dim][0], ids[owner]
        old_c, old_ids = by_type.get(kind, (np.zeros((0, c.shape[1]), np.int64), ids[:0]))
        by_type[kind] = (np.concatenate([old_c, c]), np.concatenate([old_ids, ids]))
    kinds = [k for k in TYPES[mesh.dim] if k in by_type]
    cells_out = {k: by_type[k][0] for k in kinds}
    data = {"parent": {k: by_type[k][1] for k in kinds}}
    cut = np.unique(np.concatenate([ids for _, _, ids in parts] or [np.zeros(0, np.int64)]))
    parent_arrays = cell_arrays(points, cells[cut])
    parent_arrays.update({k: np.asarray(v)[cut] for k, v in (cell_data or {}).items()})
    for name, values in parent_arrays.items():
        data[f"parent_{name}"] = {k: values[np.searchsorted(cut, data["parent"][k])] for k in kinds}
    own = {k: _own_arrays(k, cells_out[k], P) for k in kinds}
    for name in ("volume", "radius_ratio", "mean_ratio"):
        data[name] = {k: own[k][name] for k in kinds}
    return Slice(P, ambient, cells_out, data, boundary(cells_out, P), normal, offset, frame)
