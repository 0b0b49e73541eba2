"""Point-set helpers of the geometry: checked coordinates, normals, greedy thinning.

Plain functions on ``points (n, d) float64``; they know nothing of CSG, so
every part of ndmesh may use them without importing the geometry classes.
"""

import numpy as np

from ..errors import GeometryError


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


def as_vector(v, name, dim=None):
    """``v`` as a finite float vector ``(dim,)`` (any length if ``dim`` is None), or GeometryError naming ``name``."""
    try:
        a = np.array(v, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{name} must be a vector of numbers, got {v!r}") from exc
    if a.size == 0 or (dim is not None and a.size != dim) or not np.isfinite(a).all():
        want = {None: "a finite vector", 1: "one finite number"}.get(dim, f"{dim} finite numbers")
        raise GeometryError(f"{name} must be {want}, got {v!r}")
    return a


def as_positive(x, name):
    """``x`` as a positive finite float, or GeometryError naming ``name``."""
    try:
        x = float(x)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{name} must be a positive number, got {x!r}") from exc
    if not np.isfinite(x) or x <= 0:
        raise GeometryError(f"{name} must be positive and finite, got {x}")
    return x


def as_unit(v, name, dim=None):
    """``v`` normalised to unit length (see :func:`as_vector`); a zero vector is an error."""
    a = as_vector(v, name, dim)
    n = float(np.linalg.norm(a))
    if n == 0:
        raise GeometryError(f"{name} must be a nonzero vector")
    return a / n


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
    tree = kd_tree(x)
    alive = np.ones(len(x), dtype=bool)
    for i in range(len(x)):
        if alive[i]:
            alive[tree.query_ball_point(x[i], r[i])] = False
            alive[i] = True
    return np.flatnonzero(alive)


def distinct(x, extent):
    """Indices ``(k,)``, increasing, of the first of each group of ``x (n, d)`` that are
    the same point to ``1e-9 · extent`` (rounded to that grid)."""
    keys = np.round(x / (1e-9 * extent)).astype(np.int64)
    return np.sort(np.unique(keys, axis=0, return_index=True)[1])


def kd_tree(x):
    """A ``scipy.spatial.cKDTree`` of ``x``; scipy.spatial loads on first use (it is a
    third of ``import ndmesh``)."""
    from scipy.spatial import cKDTree

    return cKDTree(x)
