"""Geometric fidelity: the Hausdorff distance of a mesh boundary to the exact surface.

The distance is symmetric, the larger of two one-sided maxima:

* mesh → exact: dense barycentric samples of every boundary facet, measured
  with the exact signed distance ``|sdf|`` (or, for a file, the exact
  point-to-facet distance to the input surface);
* exact → mesh: points on the exact surface (corners and feature edges
  included, :func:`validation.cases.exact_surface_samples`), measured with the
  exact point-to-simplex distance to the mesh boundary. The candidate facets
  of each point are the :data:`CANDIDATES` facets with the nearest centroids.

Point-to-simplex distances work in any dimension: the closest point lies in
the relative interior of one face of the simplex, so we project onto the
affine hull of every face and keep the projections with non-negative
barycentric coordinates.
"""

import itertools
import math

import numpy as np
from scipy.spatial import cKDTree

CANDIDATES = 16
_BATCH = 20_000


def _lattice(k, order):
    """Barycentric weights ``(s, k)`` of the order-``order`` lattice on a (k-1)-simplex."""
    rows = [c for c in itertools.product(range(order + 1), repeat=k) if sum(c) == order]
    return np.array(rows, dtype=np.float64) / order


def facet_samples(points, facets, *, spacing):
    """Points on every facet, at most about ``spacing`` apart, vertices included.

    Parameters
    ----------
    points : (n, d) float
    facets : (f, k) int
        Simplices of dimension ``k - 1`` (segments, triangles, tetrahedra).
    spacing : float

    Returns
    -------
    (s, d) float
    """
    points, facets = np.asarray(points, float), np.asarray(facets)
    X = points[facets]
    longest = np.sqrt(((X[:, :, None] - X[:, None, :]) ** 2).sum(-1)).max(axis=(1, 2))
    order = int(np.clip(math.ceil(np.percentile(longest, 95) / spacing), 1, 12))
    W = _lattice(facets.shape[1], order)
    return np.einsum("sk,fkd->fsd", W, X).reshape(-1, points.shape[1])


def point_simplex_distance(x, V):
    """Exact Euclidean distance from each point to its simplex.

    Parameters
    ----------
    x : (n, d) float
    V : (n, k, d) float
        Vertices of one simplex per point (``k <= d + 1``).

    Returns
    -------
    (n,) float
    """
    n, k, _ = V.shape
    best = np.full(n, np.inf)
    for size in range(1, k + 1):
        for face in itertools.combinations(range(k), size):
            A = V[:, list(face)]
            base = A[:, 0]
            if size == 1:
                best = np.minimum(best, np.linalg.norm(x - base, axis=1))
                continue
            E = A[:, 1:] - base[:, None]
            G = np.einsum("nid,njd->nij", E, E)
            ridge = 1e-14 * np.trace(G, axis1=1, axis2=2)[:, None, None] + 1e-300
            lam = np.linalg.solve(G + ridge * np.eye(size - 1), np.einsum("nid,nd->ni", E, x - base)[..., None])[..., 0]
            inside = (lam >= 0).all(axis=1) & (lam.sum(axis=1) <= 1)
            closest = base + np.einsum("ni,nid->nd", lam, E)
            dist = np.where(inside, np.linalg.norm(x - closest, axis=1), np.inf)
            best = np.minimum(best, dist)
    return best


def distance_to_surface(x, points, facets):
    """Distance ``(n,)`` from points ``x (n, d)`` to the simplicial surface ``(points, facets)``."""
    points, facets = np.asarray(points, float), np.asarray(facets)
    X = points[facets]
    tree = cKDTree(X.mean(axis=1))
    k = min(CANDIDATES, len(facets))
    out = np.empty(len(x))
    for start in range(0, len(x), _BATCH):
        xb = x[start : start + _BATCH]
        _, idx = tree.query(xb, k=k)
        idx = idx.reshape(len(xb), k)
        V = X[idx.ravel()]
        d = point_simplex_distance(np.repeat(xb, k, axis=0), V).reshape(len(xb), k)
        out[start : start + _BATCH] = d.min(axis=1)
    return out


def hausdorff(points, boundary, *, exact_samples, spacing, sdf=None, reference=None):
    """Symmetric Hausdorff distance of the boundary ``(points, boundary)`` to the exact surface.

    Parameters
    ----------
    points : (n, d) float
    boundary : (f, d) int
        Boundary facets of the mesh.
    exact_samples : (s, d) float
        Points on the exact surface.
    spacing : float
        Sample spacing on the mesh facets.
    sdf : callable, optional
        Exact signed distance ``(m, d) -> (m,)``.
    reference : (points, facets), optional
        The exact surface as a triangulation (used when ``sdf`` is None).

    Returns
    -------
    dict
        ``hausdorff`` and its halves ``mesh_to_exact`` and ``exact_to_mesh``.
    """
    samples = facet_samples(points, boundary, spacing=spacing)
    if sdf is not None:
        to_exact = float(np.abs(sdf(samples)).max())
    else:
        to_exact = float(distance_to_surface(samples, *reference).max())
    to_mesh = float(distance_to_surface(exact_samples, points, boundary).max())
    return {"hausdorff": max(to_exact, to_mesh), "mesh_to_exact": to_exact, "exact_to_mesh": to_mesh}
