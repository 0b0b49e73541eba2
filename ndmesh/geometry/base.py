"""The geometry protocol: a signed distance function that knows its box.

A :class:`Geometry` maps points ``(n, d)`` to signed distances ``(n,)``,
negative inside. Subclasses implement :meth:`Geometry.distance` (and, when
they can, an exact :meth:`Geometry.gradient`); everything else, including
CSG with ``|``, ``&`` and ``-`` and the rigid transforms, comes from here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import GeometryError
from .points import as_points

if TYPE_CHECKING:
    from .csg import (
        Difference,
        Intersection,
        SmoothDifference,
        SmoothIntersection,
        SmoothUnion,
        Union,
    )
    from .features import Curve
    from .grouping import Feature
    from .transform import Transformed

Points = NDArray[np.float64]
# The mesh size: a number, or h(points (n, d)) -> (n,) (as in ndmesh.generate).
Size = float | Callable[[NDArray[np.float64]], ArrayLike]

_FD_STEP = np.finfo(float).eps ** (1 / 3)


class Geometry:
    """Base class of every signed distance function.

    Attributes
    ----------
    dim : int
        Space dimension d.
    bbox : (2, d) float
        ``[lower, upper]`` corners of a box that contains the domain.
    """

    dim: int | None = None  # set by every subclass
    bbox: NDArray[np.float64] | None = None
    #: The shape merges its feature points closer than about h itself (a
    #: :class:`~ndmesh.geometry.surface.Surface`), so :mod:`ndmesh.resolution`
    #: leaves its size alone.
    merges_close_features: bool = False

    # -- what subclasses provide -------------------------------------------
    def distance(self, p: Points) -> NDArray[np.float64]:
        """Signed distance of ``p (n, d) float64`` (no validation), ``(n,)``."""
        raise NotImplementedError

    def gradient(self, p: Points) -> NDArray[np.float64]:
        """Gradient of the distance, ``(n, d)``; central differences by default."""
        p = np.asarray(p, dtype=float)
        step = _FD_STEP * max(float(np.ptp(self.bbox, axis=0).max()), 1e-300)
        g = np.empty_like(p)
        for k in range(self.dim):
            e = np.zeros(self.dim)
            e[k] = step
            g[:, k] = (self.distance(p + e) - self.distance(p - e)) / (2 * step)
        return g

    def features(self, h: Size) -> list[Feature]:
        """The sharp features at spacing ``h``: a list of :class:`~ndmesh.geometry.grouping.Feature`.

        Corners (0-D), the samples of sharp curves (1-D) and the crease where
        a CSG's operand surfaces cross (``d - 2``), each with its id, its
        samples (the mesh's fixed points) and, for the crease, the projection
        its samples slide with. The methods below are the hooks a geometry
        implements; this is the one question the pipeline asks.

        Parameters
        ----------
        h : float or callable
            The mesh size (as in :func:`ndmesh.generate`), or ``h(points) -> (n,)``.
        """
        from .grouping import grouped

        return grouped(self, h)

    def corners(self) -> NDArray[np.float64]:
        """Feature points that must stay fixed in the mesh, ``(k, d)``."""
        return np.empty((0, self.dim))

    def feature_points(self, h: Size) -> NDArray[np.float64]:
        """Fixed points for sharp features at spacing ``h`` (corners by default).

        Parameters
        ----------
        h : float or callable
            The mesh size (as in :func:`ndmesh.generate`), or ``h(points) -> (n,)``.
        """
        return self.corners()

    def sharp_curves(self, h: Size) -> list[Curve]:
        """The sharp 1-D features as parametric curves (``features.Curve``), none by default.

        Where a geometry lists them, its :meth:`feature_points` are its
        :meth:`point_features` and samples of these curves; CSG cuts the
        curves where they cross the other operand's surface (new corners).
        """
        return []

    def sharp_faces(self) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
        """The sharp flat 2-D features of a shape in 4-D and up, none by default.

        A list of ``(origin (d,), span (2, d))`` parallelograms ``origin + u
        span[0] + v span[1]``, ``u, v`` in ``[0, 1]`` (a 4-D box's 2-faces).
        CSG samples the curves where another operand's surface crosses them.
        """
        return []

    def point_features(self, h: Size) -> NDArray[np.float64]:
        """The feature points that are not samples of :meth:`sharp_curves` ``(k, d)``."""
        return self.feature_points(h)

    def merged_features(self, h: Size) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The feature points that :meth:`features` merged away at spacing ``h``, none by default.

        ``(points (k, d), below (k,))``: each point (a cut point beside an
        operand's corner, a crease sample beside a sharp edge) and the size
        below which it would be kept, apart from the fixed point that stands
        for it. :mod:`ndmesh.resolution` makes the size smaller there.
        """
        return np.empty((0, self.dim)), np.empty(0)

    def fixed_groups(self, h: Size) -> list[tuple[NDArray[np.float64], Callable[[NDArray[np.float64]], NDArray[np.bool_]]]]:
        """Groups of fixed points that alone make the mesh of a region, none by default.

        A list of ``(points (k, d), covered)``, ``covered(x (k, d)) -> (k,)
        bool`` marking the region (a :class:`~ndmesh.geometry.polygon.Polygon`'s
        sharp tips, :func:`~ndmesh.geometry.tips.tip_groups`). The points are
        among :meth:`feature_points`; CSG keeps an operand's group where the
        other operand leaves it alone.
        """
        return []

    def fixed_cover(self, h: Size) -> Callable[[NDArray[np.float64]], NDArray[np.bool_]] | None:
        """Where the fixed points alone make the mesh (:meth:`fixed_groups`), or None.

        ``covered(x (k, d)) -> (k,) bool``; the free points there go, at the
        start and in the loop.
        """
        groups = self.fixed_groups(h)
        if not groups:
            return None
        return lambda x: np.any([covered(x) for _, covered in groups], axis=0)

    def crease_samples(self, h: Size) -> NDArray[np.float64]:
        """The feature points ``(k, d)`` that sample this shape's own CSG crease
        (where its two operands' surfaces cross), none by default. The DistMesh
        loop keeps them fixed; sliver removal slides them along the crease."""
        return np.empty((0, self.dim))

    def inner_crease_samples(self, h: Size) -> NDArray[np.float64]:
        """The feature points ``(k, d)`` that sample the creases of CSG operands below this
        shape (on its boundary), none by default; they slide like :meth:`crease_samples`."""
        return np.empty((0, self.dim))

    def crease_nodes(self) -> list[Callable]:
        """The ``crease_parts`` of every CSG crease of this shape: its own first, then
        those of the CSG operands below it (:func:`ndmesh.geometry.creases.nearest_parts`)."""
        parts = getattr(self, "crease_parts", None)
        return [] if parts is None else [parts]

    # -- checked public evaluation -----------------------------------------
    def __call__(self, p: ArrayLike) -> NDArray[np.float64]:
        """Signed distance, negative inside.

        Parameters
        ----------
        p : (n, d) float

        Returns
        -------
        (n,) float
        """
        p = as_points(p, self.dim)
        d = np.asarray(self.distance(p), dtype=np.float64)
        if d.shape != (p.shape[0],):
            raise GeometryError(
                f"the distance function returned shape {d.shape}, expected "
                f"({p.shape[0]},): it must map (n, {self.dim}) points to (n,) values"
            )
        if not np.isfinite(d).all():
            bad = p[~np.isfinite(d)][0]
            raise GeometryError(
                f"the distance function returned NaN or inf, e.g. at {bad.tolist()}; "
                "it must be finite everywhere in the bounding box"
            )
        return d

    def project(self, p: ArrayLike, *, steps: int = 5) -> NDArray[np.float64]:
        """Newton-project points onto the zero level set, ``(n, d)``.

        Uses ``p -= d ∇d / |∇d|²``, which is exact in one step for an exact
        signed distance and converges for an approximate one. Points with a
        vanishing gradient are left where they are.
        """
        p = np.array(p, dtype=np.float64)
        for _ in range(steps):
            d = self.distance(p)
            g = self.gradient(p)
            g2 = np.einsum("ij,ij->i", g, g)
            ok = g2 > 1e-12
            p[ok] -= (d[ok] / g2[ok])[:, None] * g[ok]
        return p

    # -- CSG and transforms --------------------------------------------------
    def __or__(self, other: Geometry) -> Union:
        from .csg import Union

        return Union(self, other)

    def __and__(self, other: Geometry) -> Intersection:
        from .csg import Intersection

        return Intersection(self, other)

    def __sub__(self, other: Geometry) -> Difference:
        from .csg import Difference

        return Difference(self, other)

    def smooth_union(self, other: Geometry, radius: float) -> SmoothUnion:
        """Union blended over ``radius`` (polynomial smooth minimum)."""
        from .csg import SmoothUnion

        return SmoothUnion(self, other, radius)

    def smooth_intersection(self, other: Geometry, radius: float) -> SmoothIntersection:
        """Intersection blended over ``radius``."""
        from .csg import SmoothIntersection

        return SmoothIntersection(self, other, radius)

    def smooth_difference(self, other: Geometry, radius: float) -> SmoothDifference:
        """Difference blended over ``radius``."""
        from .csg import SmoothDifference

        return SmoothDifference(self, other, radius)

    def translated(self, v: ArrayLike) -> Transformed:
        """This geometry moved by the vector ``v (d,)``."""
        from .transform import Transformed

        return Transformed(self, offset=v)

    def rotated(self, matrix: ArrayLike) -> Transformed:
        """This geometry rotated about the origin by an orthogonal ``(d, d)`` matrix."""
        from .transform import Transformed

        return Transformed(self, matrix=matrix)

    def scaled(self, s: float) -> Transformed:
        """This geometry scaled about the origin by the positive factor ``s``."""
        from .transform import Transformed

        return Transformed(self, scale=s)

    # -- boundary names -------------------------------------------------------
    def named(self, names: str | Mapping[str, str]) -> Geometry:
        """This geometry with its boundary patches named (for the mesh's boundary groups).

        The copy has the same class and data, so it meshes bit-identically;
        only the names that :func:`ndmesh.tags.group_names` gives change, and
        with them the keys of ``mesh.boundary_groups``.

        Parameters
        ----------
        names : str or dict
            A string names every patch of this geometry (a box's six faces
            become one group). A dict renames some: its keys are the current
            names (``"x-"``, ``"ball"``, ``"surface patch 3"``) or patch
            positions ``0, 1, ...`` within this geometry, its values the new
            names (a key that names several patches renames them all). A
            name is a non-empty string without ``:``, ``"`` or a line break
            (Gmsh and scikit-fem store names in files).

        Returns
        -------
        Geometry
            A renamed copy; this geometry is unchanged.

        Examples
        --------
        >>> import ndmesh
        >>> box = ndmesh.Box([0, 0], [2, 1]).named({"x-": "inlet"})
        >>> ndmesh.tags.group_names(box - ndmesh.Ball([1, 0.5], 0.2).named("hole"))
        ['inlet', 'x+', 'y-', 'y+', 'hole']
        """
        import copy

        from ..tags import group_names

        current = group_names(self)
        if isinstance(names, str):
            labels = [names] * len(current)
        elif isinstance(names, dict):
            labels = list(current)
            for key, new in names.items():
                if isinstance(key, str):
                    hits = [i for i, n in enumerate(current) if n == key]
                elif isinstance(key, (int, np.integer)) and 0 <= key < len(current):
                    hits = [int(key)]
                else:
                    hits = []
                if not hits:
                    raise GeometryError(
                        f"named(): {key!r} is not a patch of this geometry; its patches "
                        f"are {current} (or their positions 0 to {len(current) - 1})"
                    )
                for i in hits:
                    labels[i] = new
        else:
            raise GeometryError(f"named() takes a string or a dict, got {type(names).__name__}")
        for label in labels:
            check_name(label)
        out = copy.copy(self)
        out._patch_labels = tuple(labels)
        return out

    _patch_labels = None  # set by named(): one name per patch of this geometry

    def __repr__(self):
        return f"{type(self).__name__}(dim={self.dim})"


def check_name(name):
    """Raise :class:`GeometryError` unless ``name`` can name a boundary group in every format."""
    if not isinstance(name, str) or not name.strip() or any(c in name for c in ':"\n\r'):
        raise GeometryError(
            f"a boundary group name is a non-empty string without ':', '\"' or a line "
            f"break, got {name!r}"
        )
    return name


def check_bbox(bbox, dim=None):
    """Validate ``bbox`` as ``[lower, upper]`` and return a ``(2, d)`` array."""
    b = np.array(bbox, dtype=np.float64)
    if b.ndim != 2 or b.shape[0] != 2 or (dim is not None and b.shape[1] != dim):
        want = f"(2, {dim})" if dim else "(2, d)"
        raise GeometryError(f"bbox must be [lower, upper] with shape {want}, got {b.shape}")
    if not np.isfinite(b).all() or not (b[1] > b[0]).all():
        raise GeometryError(f"bbox needs finite lower < upper in every axis, got {b.tolist()}")
    return b
