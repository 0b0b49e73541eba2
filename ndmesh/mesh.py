"""The immutable simplex mesh: points, cells, and what the run that made it did."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import simplices
from .errors import NdmeshError

if TYPE_CHECKING:  # only for the annotations: these load when used
    import meshio
    import pyvista

    from .slicing import Slice


def _frozen(a, dtype):
    a = np.array(a, dtype=dtype, copy=True)
    a.setflags(write=False)
    return a


def grouped(ids, names):
    """Boundary groups from an id per facet and a name per id.

    Parameters
    ----------
    ids : (b,) int
        Per boundary facet, an index into ``names`` (or -1: in no group).
    names : sequence of str
        Ids whose names are equal make one group.

    Returns
    -------
    dict of str to (k,) int64
        Name to the sorted indices of its facets, in the order the names first
        appear in ``names``; names without a facet are left out.

    Examples
    --------
    >>> grouped([0, 2, 1, 2], ["wall", "inlet", "wall"])
    {'wall': array([0, 1, 3]), 'inlet': array([2])}
    """
    unique = list(dict.fromkeys(names))
    position = {name: k for k, name in enumerate(unique)}
    of_id = np.array([position[n] for n in names] + [-1], dtype=np.int64)  # id -1: no group
    group = of_id[np.asarray(ids, dtype=np.int64)]
    out = {}
    for k, name in enumerate(unique):
        idx = np.flatnonzero(group == k)
        if len(idx):
            out[name] = idx
    return out


def _checked_groups(groups, n_facets):
    """``groups`` as a new dict of read-only sorted int64 index arrays, or an error."""
    if not isinstance(groups, dict):
        raise NdmeshError(
            f"boundary_groups must be a dict of name to indices, got {type(groups).__name__}"
        )
    out = {}
    for name, idx in groups.items():
        a = np.asarray(idx)
        integers = a.size == 0 or np.issubdtype(a.dtype, np.integer)
        if not isinstance(name, str) or a.ndim != 1 or not integers:
            raise NdmeshError(
                f"boundary_groups[{name!r}] must be a string key with a 1-D integer array of "
                f"indices into boundary_facets(), got {a.dtype} of shape {a.shape}"
            )
        a = np.unique(a.astype(np.int64))
        if len(a) and (a[0] < 0 or a[-1] >= n_facets):
            raise NdmeshError(
                f"boundary_groups[{name!r}] refers to boundary facets that do not exist "
                f"(the mesh has {n_facets})"
            )
        out[name] = _frozen(a, np.int64)
    return out


@dataclass(frozen=True, eq=False)
class Mesh:
    """A simplex mesh in d dimensions.

    Attributes
    ----------
    points : (n, d) float64, read-only
    cells : (m, d + 1) int64, read-only
    info : dict
        What the run did: ``converged``, ``iterations``, ``retriangulations``,
        ``max_move``, ``history``, ``timings`` and, later stages, their reports.
    boundary_groups : dict of str to (k,) int64, read-only arrays
        Named sets of boundary facets: each name maps to sorted indices into
        the rows of :meth:`boundary_facets` (as scikit-fem's
        ``mesh.boundaries`` index its facets). ``generate`` fills it from the
        domain (see :mod:`ndmesh.tags` and ``Geometry.named``); files keep it
        (see :func:`ndmesh.io.write`). The facets of a group are
        ``mesh.boundary_facets()[mesh.boundary_groups[name]]``.

    Examples
    --------
    >>> m = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    >>> float(m.volumes().sum())
    0.5
    """

    points: NDArray[np.float64]
    cells: NDArray[np.int64]
    info: dict[str, Any] = field(default_factory=dict)
    boundary_groups: dict[str, NDArray[np.int64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        p = _frozen(self.points, np.float64)
        c = _frozen(self.cells, np.int64)
        if p.ndim != 2 or c.ndim != 2 or c.shape[1] != p.shape[1] + 1:
            raise NdmeshError(
                f"a Mesh needs points (n, d) and cells (m, d + 1), got {p.shape} and {c.shape}"
            )
        if len(c) and (c.min() < 0 or c.max() >= len(p)):
            raise NdmeshError("cells refer to points that do not exist")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "cells", c)
        object.__setattr__(self, "info", dict(self.info))
        groups = self.boundary_groups
        if groups:
            groups = _checked_groups(groups, len(self._facets()))
        object.__setattr__(self, "boundary_groups", dict(groups))

    def _facets(self):
        """The boundary facets, computed once (points and cells never change)."""
        cached = self.__dict__.get("_boundary_facets")
        if cached is None:
            cached = simplices.boundary_facets(self.cells)
            cached.setflags(write=False)
            object.__setattr__(self, "_boundary_facets", cached)
        return cached

    @property
    def dim(self) -> int:
        """Space dimension d."""
        return self.points.shape[1]

    def volumes(self) -> NDArray[np.float64]:
        """Signed cell volumes ``(m,)``."""
        return simplices.signed_volumes(self.points, self.cells)

    def edges(self) -> NDArray[np.int64]:
        """Unique edges ``(k, 2) int``."""
        return simplices.edges(self.cells)

    def boundary_facets(self) -> NDArray[np.int64]:
        """Boundary facets ``(b, d) int``, oriented outward; ``boundary_groups`` index its rows."""
        return self._facets().copy()

    def with_info(self, **info: Any) -> Mesh:
        """A copy whose ``info`` has the given entries added."""
        return self._copy({**self.info, **info}, self.boundary_groups)

    def with_boundary_groups(self, groups: dict[str, ArrayLike]) -> Mesh:
        """A copy with these boundary groups (``{}``: none).

        Parameters
        ----------
        groups : dict of str to (k,) int
            Name to indices into the rows of :meth:`boundary_facets`.

        Examples
        --------
        >>> m = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
        >>> m.with_boundary_groups({"bottom": [0]}).boundary_groups["bottom"].tolist()
        [0]
        """
        return self._copy(self.info, groups)

    def _copy(self, info, groups):
        """A Mesh of the same points and cells, reusing the boundary facets found so far."""
        new = Mesh(self.points, self.cells, info)
        cached = self.__dict__.get("_boundary_facets")
        if cached is not None:
            object.__setattr__(new, "_boundary_facets", cached)
        if groups:
            object.__setattr__(new, "boundary_groups", _checked_groups(groups, len(new._facets())))
        return new

    def slice(
        self,
        axis: int | None = None,
        value: float | None = None,
        *,
        normal: ArrayLike | None = None,
        offset: float | None = None,
        split: bool = False,
        tol: float = 1e-9,
    ) -> Slice:
        """The exact section by the plane ``x[axis] = value`` (or ``normal · x = offset``).

        A 4-D mesh gives tetrahedra and wedges (pyramids where a vertex lies
        on the plane), a 3-D mesh triangles and quadrilaterals; ``split=True``
        gives simplices only. See :func:`ndmesh.slicing.slice_mesh`.

        Returns
        -------
        ndmesh.slicing.Slice
            ``points (k, d - 1)``, ``cells`` (type to array), ``cell_data``,
            ``boundary``; ``to_meshio()`` and ``to_pyvista()`` convert it.

        Examples
        --------
        >>> m = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3]])
        >>> round(m.slice(2, 0.5).volume(), 6)
        0.125
        """
        from .slicing import slice_mesh

        return slice_mesh(self, axis, value, normal=normal, offset=offset, split=split, tol=tol)

    def to_meshio(self, *, cell_data: dict[str, ArrayLike] | None = None) -> meshio.Mesh:
        """A ``meshio.Mesh`` (2-D triangles or 3-D tetrahedra).

        Parameters
        ----------
        cell_data : dict of str to (m,) array, optional
        """
        from .io.meshio_io import to_meshio

        return to_meshio(self, cell_data=cell_data)

    def to_pyvista(self) -> pyvista.UnstructuredGrid:
        """A ``pyvista.UnstructuredGrid`` (needs the ``viz`` extra)."""
        from .io.meshio_io import to_pyvista

        return to_pyvista(self)

    def write(self, path: str | os.PathLike[str], **options: Any) -> None:
        """Write the mesh; the format follows the suffix (see :func:`ndmesh.write`)."""
        from .io import write

        write(path, self, **options)

    def __repr__(self) -> str:
        groups = f", groups={list(self.boundary_groups)}" if self.boundary_groups else ""
        return f"Mesh(dim={self.dim}, points={len(self.points)}, cells={len(self.cells)}{groups})"
