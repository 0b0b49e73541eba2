"""Delaunay triangulation restricted to the domain.

One job: triangulate the current points with Qhull (or the callable
``Settings.delaunay_backend``) and keep only the simplices that belong
to the domain: centroid inside by more than ``geps`` and volume clearly above
zero. Kept cells are positively oriented.
"""

import itertools
import logging
from math import factorial

import numpy as np
from scipy.spatial import ConvexHull, Delaunay, QhullError

from ..constraints import DEEP, NOTCH
from ..errors import GeometryError
from ..geometry.points import normals_inside
from ..simplices import open_ridges, regular_volume, signed_volumes
from .manifold import mended, touching

FLAT = 0.3  # volume-length ratio below which an all-boundary cell counts as flat
# ... and it lies on one smooth part of the surface if its vertices' normals are
# all within this angle of their mean (a cell spanning a sharp edge fills it).
SAME_SIDE_COS = np.cos(np.radians(40.0))
GOLDEN = (5**0.5 - 1) / 2  # spreads the far corners' distances (see _far_corners)
JOGGLED = "Qbb Qc Q12 QJ"  # the fallback of delaunay_cells (with Qz the point at infinity leaks)
TILED = 1e-9  # a backend's cells must fill the convex hull's volume to this relative error

log = logging.getLogger(__name__)


def volume_length(points, cells):
    """``|V| / (V_regular · l_rms^d)`` per cell, ``(m,)``: 1 regular, 0 flat."""
    d = points.shape[1]
    X = points[cells]
    i, j = np.triu_indices(d + 1, 1)
    lrms = np.sqrt(((X[:, i] - X[:, j]) ** 2).sum(axis=2).mean(axis=1))
    return np.abs(signed_volumes(points, cells)) / (regular_volume(d) * lrms**d)


def _far_corners(points):
    """The ``2**d`` corners of a box about three times the points' extent.

    Boundary points projected onto a sphere are co-spherical: lifted to the
    paraboloid they are co-planar, one huge degenerate facet of the upper
    hull, and Qhull slows down five- to sixfold merging it. Far corners put
    every real point strictly inside the lifted hull; cells that use them are
    dropped, and interior Delaunay cells (empty circumspheres) do not change.
    The corners are pushed out by distinct factors up to 1.1 so that they are
    neither co-spherical nor four to a plane: Qhull then merges nothing
    among them (a 4-D box's corners left zero-volume cells) and is faster.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    c, r = (lo + hi) / 2, 3 * float((hi - lo).max())
    s = np.array(list(itertools.product(*[(-1.0, 1.0)] * points.shape[1])))
    spread = (np.arange(s.size).reshape(s.shape) * GOLDEN) % 1
    return c + r * s * (1 + 0.1 * spread)


def _tiling(points, cells):
    """Why ``cells`` do not triangulate the convex hull of ``points``, or None if they do.

    The cells must be ``(m, d + 1)`` indices into ``points`` that use every
    point, and their volumes must add up to the hull's: a missing cell leaves
    a deficit, an overlapping one an excess. (Sorting the facets to find one
    of three cells costs more than shull's whole triangulation of the 3-D
    ball's points; this test is linear in the cells.)
    """
    n, d = points.shape
    if cells.ndim != 2 or cells.shape[1] != d + 1 or len(cells) == 0:
        return f"cells of shape {cells.shape}, not (m, {d + 1})"
    if cells.min() < 0 or cells.max() >= n:
        return "indices out of range"
    if np.bincount(cells.ravel(), minlength=n).min() == 0:
        return "a point in no cell"
    filled, hull = np.abs(signed_volumes(points, cells)).sum(), ConvexHull(points).volume
    if abs(filled - hull) > TILED * hull:
        return f"the cells' volume {filled:.17g} is not the hull's {hull:.17g}"
    return None


def _from_backend(points, backend):
    """``backend(points)`` as ``(m, d + 1)`` int64 cells, or None (logged) if it fails or does not tile the hull."""
    try:
        cells = np.asarray(backend(points)).astype(np.int64, copy=False)
    except Exception as error:  # any failure of a third-party code: Qhull takes over
        log.warning("Delaunay backend %r failed on %d points (%s); Qhull takes over", backend, len(points), error)
        return None
    why = _tiling(points, cells)
    if why is not None:
        log.warning("Delaunay backend %r: %s on %d points; Qhull takes over", backend, why, len(points))
        return None
    return cells


def delaunay_cells(points, *, joggle=False, backend=None):
    """Delaunay simplices ``(m, d + 1)`` of ``points (n, d)`` (Qhull), robust to degenerate input.

    ``backend``, a callable ``points (n, d) -> cells (m, d + 1)`` (see
    ``Settings.delaunay_backend``), is tried first; if it raises or its cells
    do not tile the convex hull (:func:`_tiling`), Qhull triangulates.

    Qhull merges the facets of co-spherical point sets (on the paraboloid
    they are co-planar). Some 4-D inputs with many such points (CSG rims:
    2-spheres in parallel hyperplanes, all on one 3-sphere) make that merge
    fail with a topology error ("wide merge"); Qhull's joggle option ``QJ``
    then triangulates the input perturbed by about 1e-11 of its extent,
    without merging, and deterministically. A degenerate group of points has
    several Delaunay triangulations; the joggle picks one of them.
    ``joggle=True`` asks for that at once.
    """
    if backend is not None and not joggle:
        cells = _from_backend(points, backend)
        if cells is not None:
            return cells
    try:
        return Delaunay(points, qhull_options=JOGGLED if joggle else None).simplices
    except QhullError as first:
        try:
            t = Delaunay(points, qhull_options=JOGGLED).simplices
        except QhullError:
            t = None
        if t is None:
            raise GeometryError(
                f"Delaunay triangulation failed on {len(points)} points: the domain may be "
                f"too small for h (fewer than d + 1 points inside); Qhull: "
                f"{str(first).splitlines()[0]}"
            ) from first
        return t


def _one_sided(points, cells, gradient):
    """``(m,)`` bool: the surface normals at the cells' vertices all lie within
    SAME_SIDE_COS of their mean (the cells lie on one smooth part of the surface).

    Each normal is taken a tenth of the way from the vertex to the centroid
    (:func:`~ndmesh.geometry.points.normals_inside`).
    """
    N = normals_inside(gradient, points[cells])  # (m, k, d)
    mean = N.sum(axis=1)
    mean /= np.maximum(np.sqrt((mean**2).sum(axis=1)), 1e-300)[:, None]
    return (np.einsum("cvd,cd->cv", N, mean) > SAME_SIDE_COS).all(axis=1)


def no_cells(h):
    """The :class:`GeometryError` for a triangulation with no cell inside the domain."""
    return GeometryError(
        f"the mesh has no cells: no simplex of the points lies inside the domain at h={h:g}; "
        "check that the distance is negative inside, or use a smaller h"
    )


def inside_simplices(
    points, distance, geps, *, h, vol_tol=1e-8, on_boundary=None, flat_geps=None, gradient=None, backend=None
):
    """Delaunay cells of ``points`` that lie inside the domain.

    Parameters
    ----------
    points : (n, d) float
    distance : callable
        Signed distance ``(k, d) -> (k,)``.
    geps : float or callable
        Keep a simplex only if ``distance(centroid) < -geps`` (or
        ``-geps(centroids (m, d))``, a local tolerance).
    h : float
        Typical edge length, to scale the zero-volume test.
    vol_tol : float
        Cells with ``|V| < vol_tol * V_regular(h)`` are dropped.
    on_boundary : (n,) bool, optional
        Points known to lie on the boundary. A cell whose vertices all do is
        kept only if it is not flat (volume-length ratio above FLAT) or its
        centroid passes the stricter ``distance(centroid) < -flat_geps``: this
        drops the flat cells that co-planar boundary points make (a cylinder's
        side) and keeps well-shaped cells between boundary points, such as
        those under a sampled feature curve or at corners and edges; those
        are kept too if their centroid is inside by less than ``geps``, and,
        where they span a crease (see ``gradient``), up to NOTCH·h outside:
        dropping them pinched a 4-D union of balls along its concave crease.
    gradient : callable, optional
        The distance gradient ``(k, d) -> (k, d)``: a flat all-boundary cell is
        then dropped only if the surface normals at its vertices agree (it
        lies on one smooth part of the surface); one whose vertices sit on
        faces meeting at a sharp edge fills the edge (without this, a 4-D box
        lost notches along its 2-faces).
    backend : callable, optional
        The Delaunay code (``Settings.delaunay_backend``; None: Qhull), see
        :func:`delaunay_cells`.

    Returns
    -------
    (m, d + 1) int64
    """
    args = (distance, geps, h, vol_tol, on_boundary, flat_geps, gradient, backend)
    t, cracked = _inside(points, False, *args)
    if cracked:
        # Qhull's triangulated output fills a degenerate group (four rim points
        # of a 4-D crease in one plane) with zero-volume cells; dropping one
        # that has a vertex inside the domain, or that lies deep inside it
        # (four co-planar boundary points across a slab 1·h thick), leaves a crack
        # whose facets pass for boundary (a pinched boundary; an interior
        # vertex would be projected onto the surface). The joggled
        # triangulation has no such filler.
        t, _ = _inside(points, True, *args)
    return t


def _inside(points, joggle, distance, geps, h, vol_tol, on_boundary, flat_geps, gradient, backend=None):
    """:func:`inside_simplices` for one Delaunay call; returns ``(cells, cracked)``."""
    d = points.shape[1]
    t = delaunay_cells(np.vstack([points, _far_corners(points)]), joggle=joggle, backend=backend)
    t = t[(t < len(points)).all(axis=1)]
    centroids = points[t].mean(axis=1)
    dc = distance(centroids)
    if callable(geps):  # a local tolerance, at the centroids
        geps = geps(centroids)
    keep = dc < -geps
    if on_boundary is not None:
        # All-boundary cells near the surface: a flat one lying on one smooth
        # part of it goes (deeper than geps; shallower, any flat one), a
        # well-shaped one stays if its centroid is inside at all, or a hair
        # outside where it spans a crease (the notch of a concave one).
        surface = on_boundary[t].all(axis=1)  # every vertex on the boundary
        ends = np.flatnonzero(surface & (dc < NOTCH * h) & (dc >= -flat_geps))
        flat = volume_length(points, t[ends]) <= FLAT
        smooth = _one_sided(points, t[ends], gradient) if gradient is not None else np.ones(len(ends), bool)
        deep, inside = dc[ends] < -geps, dc[ends] < 0
        keep[ends] = np.where(deep, ~(flat & smooth), ~flat & (inside | ~smooth))
        # Where the rule pinched the boundary, drop flat all-boundary cells or
        # fill with cells inside, else with all-boundary cells across the fold;
        # where that is not enough, drop all-boundary cells or fill one or two
        # at a time (see .manifold).
        big = np.abs(signed_volumes(points, t)) > vol_tol * h**d / factorial(d)
        removable = np.zeros(len(t), dtype=bool)
        removable[ends] = True
        keep = mended(t, keep, removable=removable, addable=big & (dc < 0),
                      preferred=volume_length(points, t) > FLAT, outside=big & surface,
                      droppable=surface)
    t, dc = t[keep], dc[keep]
    v = signed_volumes(points, t)
    keep = np.abs(v) > vol_tol * h**d / factorial(d)
    # A zero-volume cell with a vertex inside, or lying deeper than DEEP·h (four
    # co-planar boundary points across a slab 1·h thick), is a crack, not the surface.
    # So is one next to a ridge the kept cells pinch: four co-planar feature points
    # of a scan (Qhull's filler of a degenerate group) leave the gap it filled.
    cracked = on_boundary is not None and bool((~keep & (~on_boundary[t].all(axis=1) | (dc < -DEEP * h))).any())
    if on_boundary is not None and not cracked and not keep.all():
        cracked = bool(touching(t[~keep], open_ridges(t[keep])).any())
    t, neg = t[keep].astype(np.int64), v[keep] < 0
    t[neg, :2] = t[neg, 1::-1]
    return t, cracked
