"""The geometry protocol: a signed distance function that knows its box.

A :class:`Geometry` maps points ``(n, d)`` to signed distances ``(n,)``,
negative inside. Subclasses implement :meth:`Geometry.distance` (and, when
they can, an exact :meth:`Geometry.gradient`); everything else, including
CSG with ``|``, ``&`` and ``-`` and the rigid transforms, comes from here.
"""

import numpy as np
from scipy.spatial import cKDTree

from ..errors import GeometryError

_FD_STEP = np.finfo(float).eps ** (1 / 3)


def as_points(p, dim, what="points"):
    """Return ``p`` as a C-contiguous ``(n, dim)`` float64 array or raise.

    Parameters
    ----------
    p : (n, dim) array_like
    dim : int
    """
    try:
        arr = np.ascontiguousarray(p, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{what} must be a numeric (n, {dim}) array") from exc
    if arr.ndim == 1 and arr.size == dim:
        arr = arr.reshape(1, dim)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise GeometryError(
            f"{what} must have shape (n, {dim}) for this {dim}-D geometry, "
            f"got {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise GeometryError(f"{what} contain NaN or inf; pass finite coordinates")
    return arr


class Geometry:
    """Base class of every signed distance function.

    Attributes
    ----------
    dim : int
        Space dimension d.
    bbox : (2, d) float
        ``[lower, upper]`` corners of a box that contains the domain.
    """

    dim = None
    bbox = None

    # -- what subclasses provide -------------------------------------------
    def distance(self, p):
        """Signed distance of ``p (n, d) float64`` (no validation), ``(n,)``."""
        raise NotImplementedError

    def gradient(self, p):
        """Gradient of the distance, ``(n, d)``; central differences by default."""
        p = np.asarray(p, dtype=float)
        step = _FD_STEP * max(float(np.ptp(self.bbox, axis=0).max()), 1e-300)
        g = np.empty_like(p)
        for k in range(self.dim):
            e = np.zeros(self.dim)
            e[k] = step
            g[:, k] = (self.distance(p + e) - self.distance(p - e)) / (2 * step)
        return g

    def corners(self):
        """Feature points that must stay fixed in the mesh, ``(k, d)``."""
        return np.empty((0, self.dim))

    def feature_points(self, h):
        """Fixed points for sharp features at spacing ``h`` (corners by default).

        Parameters
        ----------
        h : float or callable
            Target edge length (absolute), or ``h(points) -> (n,)``.
        """
        return self.corners()

    def sharp_curves(self, h):
        """The sharp 1-D features as parametric curves (``features.Curve``), none by default.

        Where a geometry lists them, its :meth:`feature_points` are its
        :meth:`point_features` and samples of these curves; CSG cuts the
        curves where they cross the other operand's surface (new corners).
        """
        return []

    def sharp_faces(self):
        """The sharp flat 2-D features of a shape in 4-D and up, none by default.

        A list of ``(origin (d,), span (2, d))`` parallelograms ``origin + u
        span[0] + v span[1]``, ``u, v`` in ``[0, 1]`` (a 4-D box's 2-faces).
        CSG samples the curves where another operand's surface crosses them.
        """
        return []

    def point_features(self, h):
        """The feature points that are not samples of :meth:`sharp_curves` ``(k, d)``."""
        return self.feature_points(h)

    def crease_samples(self, h):
        """The feature points ``(k, d)`` that sample this shape's own CSG crease
        (where its two operands' surfaces cross), none by default. The DistMesh
        loop keeps them fixed; sliver removal slides them along the crease."""
        return np.empty((0, self.dim))

    # -- checked public evaluation -----------------------------------------
    def __call__(self, p):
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

    def project(self, p, *, steps=5):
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
    def __or__(self, other):
        from .csg import Union

        return Union(self, other)

    def __and__(self, other):
        from .csg import Intersection

        return Intersection(self, other)

    def __sub__(self, other):
        from .csg import Difference

        return Difference(self, other)

    def smooth_union(self, other, radius):
        """Union blended over ``radius`` (polynomial smooth minimum)."""
        from .csg import SmoothUnion

        return SmoothUnion(self, other, radius)

    def smooth_intersection(self, other, radius):
        """Intersection blended over ``radius``."""
        from .csg import SmoothIntersection

        return SmoothIntersection(self, other, radius)

    def smooth_difference(self, other, radius):
        """Difference blended over ``radius``."""
        from .csg import SmoothDifference

        return SmoothDifference(self, other, radius)

    def translated(self, v):
        """This geometry moved by the vector ``v (d,)``."""
        from .transform import Transformed

        return Transformed(self, offset=v)

    def rotated(self, matrix):
        """This geometry rotated about the origin by an orthogonal ``(d, d)`` matrix."""
        from .transform import Transformed

        return Transformed(self, matrix=matrix)

    def scaled(self, s):
        """This geometry scaled about the origin by the positive factor ``s``."""
        from .transform import Transformed

        return Transformed(self, scale=s)

    def __repr__(self):
        return f"{type(self).__name__}(dim={self.dim})"


def check_bbox(bbox, dim=None):
    """Validate ``bbox`` as ``[lower, upper]`` and return a ``(2, d)`` array."""
    b = np.array(bbox, dtype=np.float64)
    if b.ndim != 2 or b.shape[0] != 2 or (dim is not None and b.shape[1] != dim):
        want = f"(2, {dim})" if dim else "(2, d)"
        raise GeometryError(f"bbox must be [lower, upper] with shape {want}, got {b.shape}")
    if not np.isfinite(b).all() or not (b[1] > b[0]).all():
        raise GeometryError(f"bbox needs finite lower < upper in every axis, got {b.tolist()}")
    return b


def on_boundary(geom, pts, tol=1e-9):
    """Rows of ``pts (k, d)`` that lie on the zero level set of ``geom``."""
    pts = np.asarray(pts, dtype=float).reshape(-1, geom.dim)
    if len(pts) == 0:
        return pts
    scale = float(np.ptp(geom.bbox, axis=0).max())
    return pts[np.abs(geom.distance(pts)) <= tol * scale]


def unit_gradient(domain, x):
    """Unit surface normals ``(s, d)`` from the distance gradient at ``x (s, d)`` (zero where it vanishes)."""
    g = domain.gradient(x)
    norm = np.sqrt((g**2).sum(axis=1))
    return g / np.where(norm > 0, norm, 1.0)[:, None]


def normals_inside(gradient, X, which=None, step=0.1):
    """Unit surface normals ``(c, k, d)`` at the vertices ``X (c, k, d)`` of cells.

    The vertices in ``which (c, k)`` (all if ``None``) are first moved
    ``step`` of the way toward their cell's centroid: at a vertex on a sharp
    edge the gradient picks either face, a little inside the cell it is that
    of the face the cell runs along. Zero gradients give zero normals.
    """
    inside = X + step * (X.mean(axis=1, keepdims=True) - X)
    if which is not None:
        inside = np.where(which[..., None], inside, X)
    g = gradient(inside.reshape(-1, X.shape[2])).reshape(X.shape)
    norm = np.sqrt((g**2).sum(axis=2, keepdims=True))
    return g / np.where(norm > 0, norm, 1.0)


def spaced(x, radius):
    """Indices ``(k,)`` of a greedy subset of ``x (n, d)``, taken in order: each point
    kept removes every other one within its ``radius`` (a float or ``(n,)``).

    >>> spaced(np.array([[0.0], [0.1], [0.5], [0.55], [1.0]]), 0.2).tolist()
    [0, 2, 4]
    """
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(x),))
    tree = cKDTree(x)
    alive = np.ones(len(x), dtype=bool)
    for i in range(len(x)):
        if alive[i]:
            alive[tree.query_ball_point(x[i], r[i])] = False
            alive[i] = True
    return np.flatnonzero(alive)
