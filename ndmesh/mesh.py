"""The immutable simplex mesh: points, cells, and what the run that made it did."""

from dataclasses import dataclass, field

import numpy as np

from . import simplices
from .errors import NdmeshError


def _frozen(a, dtype):
    a = np.array(a, dtype=dtype, copy=True)
    a.setflags(write=False)
    return a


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

    Examples
    --------
    >>> m = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    >>> float(m.volumes().sum())
    0.5
    """

    points: np.ndarray
    cells: np.ndarray
    info: dict = field(default_factory=dict)

    def __post_init__(self):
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

    @property
    def dim(self):
        """Space dimension d."""
        return self.points.shape[1]

    def volumes(self):
        """Signed cell volumes ``(m,)``."""
        return simplices.signed_volumes(self.points, self.cells)

    def edges(self):
        """Unique edges ``(k, 2) int``."""
        return simplices.edges(self.cells)

    def boundary_facets(self):
        """Boundary facets ``(b, d) int``, oriented outward."""
        return simplices.boundary_facets(self.cells)

    def with_info(self, **info):
        """A copy whose ``info`` has the given entries added."""
        return Mesh(self.points, self.cells, {**self.info, **info})

    def slice(self, axis=None, value=None, *, normal=None, offset=None, split=False, tol=1e-9):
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

    def to_meshio(self, *, cell_data=None):
        """A ``meshio.Mesh`` (2-D triangles or 3-D tetrahedra).

        Parameters
        ----------
        cell_data : dict of str to (m,) array, optional
        """
        from .io.meshio_io import to_meshio

        return to_meshio(self, cell_data=cell_data)

    def to_pyvista(self):
        """A ``pyvista.UnstructuredGrid`` (needs the ``viz`` extra)."""
        from .io.meshio_io import to_pyvista

        return to_pyvista(self)

    def write(self, path, **options):
        """Write the mesh; the format follows the suffix (see :func:`ndmesh.write`)."""
        from .io import write

        write(path, self, **options)

    def __repr__(self):
        return f"Mesh(dim={self.dim}, points={len(self.points)}, cells={len(self.cells)})"
