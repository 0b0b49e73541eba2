"""Boundary vertices: which may slide along the surface, and how they get back on it.

A boundary vertex may move only within a smooth part of the surface: the
surface normal barely turns within ``PROBE · h`` of it along the surface, and
no boundary facet around it is tilted far from that normal. Vertices on or
next to sharp edges and corners (and the mesh's fixed points) stay put.
Moved boundary vertices are put back on the surface by Newton projection.
Vertices on or beside *flat* features (the faces, 2-faces and edges of a
box) may still slide within every flat face through them (:func:`flat_frames`):
that keeps them exactly on the surface with no projection; loop points on a
CSG crease slide along it (:func:`constrained` gathers both), and those a hair
off it, on one operand's surface, slide on that surface (:func:`hugging`).
"""

from collections.abc import Callable
from itertools import combinations
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from ... import linalg
from ...geometry.points import normals_inside, unit_gradient
from ...simplices import boundary_facets, cell_neighbors

SMOOTH_COS = np.cos(np.radians(20.0))  # the normal turns < 20° within PROBE·h: smooth
FACET_COS = np.cos(np.radians(60.0))  # and no facet around the vertex is tilted more
# times h; 0.1 kept vertices on a smooth face within 0.1·h of a CSG crease from
# moving (a nut minus a ball: min dihedral 6.8°; with 0.03, 17.3°)
PROBE = 0.03
FLAT_COS = np.cos(np.radians(40.0))  # a peeled cell's vertex normals lie within 40°
KEEP_NORMAL_COS = np.cos(np.radians(15.0))  # a slide may turn the normal by at most 15°
PROJECTION_STEPS = 4


def facet_normals(points, facets):
    """Unit normals ``(b, d)`` of facets ``(b, d) int`` (generalised cross product)."""
    X = points[facets]
    E = X[:, 1:] - X[:, :1]  # (b, d - 1, d)
    d = points.shape[1]
    n = np.empty((len(facets), d))
    for k in range(d):
        minor = np.delete(E, k, axis=2)
        n[:, k] = (-1) ** k * linalg.det(minor)
    norm = np.sqrt((n**2).sum(axis=1))
    return n / np.where(norm > 0, norm, 1.0)[:, None]


def classify(points, cells, domain, n_fixed, size, *, with_smooth=False):
    """Boundary mask and movable-boundary mask of the points, two ``(n,)`` bool.

    With ``with_smooth`` a third mask follows: the boundary vertices (not
    fixed) in smooth spots of the surface, whatever the facets around them
    (a flat cell lying on the surface tilts its facets, and the vertices of
    such a cell may still be peeled free of it).

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    domain : Geometry
    n_fixed : int or (n,) bool
        The first ``n_fixed`` points, or those marked, never move.
    size : callable
        ``size(x (s, d)) -> (s,)`` local edge length.
    """
    n, d = points.shape
    bf = boundary_facets(cells)
    boundary = np.zeros(n, dtype=bool)
    boundary[bf] = True
    verts = np.flatnonzero(boundary)
    x = points[verts]
    normal = np.zeros((n, d))
    normal[verts] = unit_gradient(domain, x)
    # The normal must turn smoothly: probe it a little way along the surface.
    frames = tangent_frames(normal[verts])
    step = (PROBE * size(x))[:, None, None]
    probes = np.concatenate(
        [x[:, None] + step * frames, x[:, None] - step * frames], axis=1
    )
    probes = project(domain, probes.reshape(-1, d)).reshape(probes.shape)
    turn = unit_gradient(domain, probes.reshape(-1, d)).reshape(probes.shape)
    smooth = np.zeros(n, dtype=bool)
    smooth[verts] = (np.einsum("skd,sd->sk", turn, normal[verts]) > SMOOTH_COS).all(
        axis=1
    )
    fn = facet_normals(points, bf)
    worst = np.ones(n)
    for k in range(bf.shape[1]):
        c = np.abs((fn * normal[bf[:, k]]).sum(axis=1))
        np.minimum.at(worst, bf[:, k], c)
    smooth[np.arange(n) < n_fixed if np.ndim(n_fixed) == 0 else n_fixed] = False
    movable = smooth & (worst > FACET_COS)
    return (boundary, movable, smooth) if with_smooth else (boundary, movable)


class Frames(NamedTuple):
    """Boundary vertices that move only within given directions, for the smoothing.

    ``mask (n,)`` marks them, ``frames (n, d, d)`` holds their directions
    (:func:`flat_frames`); those also in ``crease (n,)`` are put back on a CSG
    crease with ``parts`` (the domain's ``crease_parts``, :func:`crease_frames`),
    the others need no projection.
    """

    mask: np.ndarray
    frames: np.ndarray
    crease: np.ndarray | None = None
    parts: Callable | None = None


FLAT_RTOL = 1e-9  # facet normals closer than this (1 - cos) lie in the same flat face
CHUNK = 20_000  # vertices per batch in flat_frames (bounds the memory)


def flat_frames(points, cells, verts):
    """Directions in which ``verts`` can move while staying in every flat face through them.

    A boundary vertex whose boundary facets lie in a few hyperplanes (their
    normals take only a few distinct values, pairwise more than the
    smoothness angle apart, so the surface is exactly flat around the vertex)
    can move in the ``d - k`` dimensions orthogonal to all of them (``k``
    their rank) and stay on the same faces: a vertex on a 2-face of a 4-D
    box slides within that square. Vertices on curved surfaces or at corners
    (``k = d``) get none.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    verts : (s,) int
        Boundary vertices to examine.

    Returns
    -------
    mask : (n,) bool
        Vertices that have such directions.
    frames : (n, d, d) float
        For those, an orthonormal basis of the directions in the first
        ``d - k`` rows, zero rows after; zero elsewhere.
    """
    n, d = points.shape
    mask, frames = np.zeros(n, dtype=bool), np.zeros((n, d, d))
    verts = np.unique(np.asarray(verts, dtype=np.int64))
    if len(verts) == 0:
        return mask, frames
    bf = boundary_facets(cells)
    fn = facet_normals(points, bf)
    owner, normal = bf.ravel(), np.repeat(fn, d, axis=0)
    keep = np.isin(owner, verts)
    owner, normal = owner[keep], normal[keep]
    order = np.argsort(owner, kind="stable")
    owner, normal = owner[order], normal[order]
    rows, start, count = np.unique(owner, return_index=True, return_counts=True)
    for part in np.array_split(np.arange(len(rows)), -(-len(rows) // CHUNK)):
        lo, hi = start[part[0]], start[part[-1]] + count[part[-1]]
        rank, vt = _flat_faces(normal[lo:hi], start[part] - lo, count[part], d)
        for j in np.unique(rank[rank < d]):
            pick = np.flatnonzero(rank == j)
            frames[rows[part[pick]], : d - j] = vt[pick, j:]
            mask[rows[part[pick]]] = True
    return mask, frames


def crease_frames(points, verts, domain, size):
    """Directions along the CSG crease through each of ``verts``, as :func:`flat_frames`.

    Only for a domain with ``crease_parts`` (``a & b``, ``a | b``, ``a - b``):
    vertices on the crease where the two operand surfaces cross get the
    ``d - 2`` directions orthogonal to both normals; such a vertex moves
    along the crease and is put back on it by Newton projection onto both
    surfaces (:func:`ndmesh.geometry.creases.onto`).

    Returns ``(mask (n,), frames (n, d, d))``.
    """
    n, d = points.shape
    mask, frames = np.zeros(n, dtype=bool), np.zeros((n, d, d))
    parts = getattr(domain, "crease_parts", None)
    verts = np.asarray(verts, dtype=np.int64)
    if parts is None or len(verts) == 0:
        return mask, frames
    x = points[verts]
    da, db, ga, gb = parts(x)
    tol = 1e-9 * size(x)
    na, nb = np.linalg.norm(ga, axis=1), np.linalg.norm(gb, axis=1)
    cos = np.abs((ga * gb).sum(axis=1)) / np.maximum(na * nb, 1e-300)
    on = (np.abs(da) <= tol) & (np.abs(db) <= tol) & (cos < SMOOTH_COS)
    _, _, vt = np.linalg.svd(np.stack([ga[on], gb[on]], axis=1))
    frames[verts[on], : d - 2] = vt[:, 2:]
    mask[verts[on]] = True
    return mask, frames


def crease_sliders(points, n_fixed, domain, h, size):
    """``(n,)`` bool: those of the first ``n_fixed`` points that sample the
    domain's CSG crease (:meth:`~ndmesh.geometry.base.Geometry.crease_samples`)
    and lie on it, so that they may slide along it (:func:`crease_frames`)."""
    n = len(points)
    samples = domain.crease_samples(h) if n_fixed else np.zeros((0, points.shape[1]))
    if len(samples) == 0:
        return np.zeros(n, dtype=bool)
    x = points[:n_fixed]
    near = cKDTree(samples).query(x)[0] <= 1e-9 * size(x)
    return crease_frames(points, np.flatnonzero(near), domain, size)[0]


def constrained(p, t, stuck, domain, size):
    """Boundary vertices that move within flat faces or along a CSG crease.

    Returns a :class:`Frames` for the smoothing (:func:`flat_frames`,
    :func:`crease_frames`).
    """
    mask, frames = flat_frames(p, t, np.flatnonzero(stuck))
    on, along = crease_frames(p, np.flatnonzero(stuck & ~mask), domain, size)
    frames[on] = along[on]
    return Frames(mask | on, frames, on, getattr(domain, "crease_parts", None))


HUG = 0.1  # times h: a boundary vertex on one operand surface this close to a CSG crease slides


def hugging(p, cand, domain, size):
    """``(n,)`` bool: the ``cand`` vertices within ``HUG · h`` of a CSG crease (off it).

    For a loop point a hair off the crease (on one operand's smooth surface)
    the probe of :func:`classify` reaches over the crease, so it does
    not count as in a smooth spot; sliding along its own surface (each trial
    keeps its normal) frees it.
    """
    out = np.zeros(len(p), dtype=bool)
    parts = getattr(domain, "crease_parts", None)
    verts = np.flatnonzero(cand)
    if parts is None or len(verts) == 0:
        return out
    da, db, _, _ = parts(p[verts])
    h = size(p[verts])
    lo, hi = np.minimum(np.abs(da), np.abs(db)), np.maximum(np.abs(da), np.abs(db))
    out[verts] = (lo <= 1e-9 * h) & (hi > 1e-9 * h) & (hi < HUG * h)  # on one surface, off the crease
    return out


def _flat_faces(normal, start, count, d):
    """Rank of the distinct flat-face normals per vertex (``d`` if not flat) and their SVD ``vt``.

    ``normal[start[i] : start[i] + count[i]]`` are vertex i's facet normals.
    """
    K, s = int(count.max()), len(count)
    N = np.zeros((s, K, d))  # each vertex's facet normals, zero-padded
    N[np.repeat(np.arange(s), count), np.arange(len(normal)) - np.repeat(start, count)] = normal
    dots = np.einsum("skd,sjd->skj", N, N)
    first = (dots > 1 - FLAT_RTOL).argmax(axis=2)  # the first normal equal to each one
    real = np.arange(K)[None, :] < count[:, None]
    lead = real & (first == np.arange(K)[None, :])  # one normal per flat face
    apart = np.where(lead[:, :, None] & lead[:, None, :] & ~np.eye(K, dtype=bool), dots, -1)
    flat = apart.max(axis=(1, 2)) < SMOOTH_COS  # else the surface curves
    flat &= (~real | lead[np.arange(s)[:, None], first]).all(axis=1)
    _, sv, vt = np.linalg.svd(np.where(lead[:, :, None], N, 0.0))
    return np.where(flat, (sv > 1e-6).sum(axis=1), d), vt


def project(domain, x):
    """``x (s, d)`` onto the zero level set by ``domain.project`` with PROJECTION_STEPS; a copy."""
    return domain.project(x, steps=PROJECTION_STEPS)


def tangent_frames(normals):
    """Orthonormal bases ``(s, d - 1, d)`` of the planes orthogonal to ``normals (s, d)``."""
    _, _, vt = np.linalg.svd(normals[:, None, :])
    return vt[:, 1:, :]


def _keys(rows, n):
    """One int64 key per sorted vertex row of at most 3 vertices (n below 2·10^6)."""
    key = np.zeros(len(rows), dtype=np.int64)
    for j in range(rows.shape[1]):
        key = key * n + rows[:, j]
    return key


def _boundary_face_keys(cells, nbr, size):
    """Keys of all ``size``-vertex faces of the boundary facets."""
    c, i = np.nonzero(nbr < 0)
    k = cells.shape[1]
    facets = cells[c][np.arange(k)[None, :] != i[:, None]].reshape(len(c), k - 1)
    combos = np.array(list(combinations(range(k - 1), size)))
    rows = np.sort(facets[:, combos].reshape(-1, size), axis=1)
    return np.unique(_keys(rows, int(cells.max()) + 1))


def peeled(points, cells, bad, *, smooth, domain, pinned=None):
    """Remove flat cells that lie on the surface, keeping the boundary a manifold.

    A cell is peeled when it is ``bad``, its vertices are ``pinned`` or
    boundary vertices in smooth spots (``smooth``, as from :func:`classify`:
    never fixed or feature vertices) whose surface normals agree (one pinned
    vertex may sit on a sharp feature: a flat cell on a cylinder's side that
    touches the rim; with several, their normals are taken a little inside
    the cell and must agree too, and the facet opposite a free vertex must be
    exposed, or an edge between fixed points could leave the boundary), at
    least two of its facets
    are boundary facets, and the face spanned by the vertices opposite those
    facets is not on the boundary yet (otherwise the boundary would pinch).

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    bad : (m,) bool
    smooth : (n,) bool
    domain : Geometry
    pinned : (n,) bool, optional
        The fixed points (none by default).

    Returns
    -------
    (m,) bool
        The cells to keep.
    """
    d = points.shape[1]
    nbr = cell_neighbors(cells)
    open_ = nbr < 0
    k = open_.sum(axis=1)
    pinned = np.zeros(len(points), dtype=bool) if pinned is None else pinned
    ok = bad & (k >= 2) & (smooth | pinned)[cells].all(axis=1)
    # With two or more pinned vertices, the facet opposite a free vertex must
    # be exposed: it holds every face among the pinned ones (a feature edge, a
    # rim triangle), which so stays on the boundary.
    many = pinned[cells].sum(axis=1) >= 2
    ok &= ~many | (~open_ & ~pinned[cells]).any(axis=1)
    cand = np.flatnonzero(ok)
    out = np.ones(len(cells), dtype=bool)
    if len(cand) == 0:
        return out
    # A pinned vertex may sit on a feature, where the gradient picks either
    # face: alone its normal is moot; with others it is taken a tenth of the
    # way toward the centroid, on the face the cell runs along.
    use = ~pinned[cells[cand]] | many[cand][:, None]
    inward = pinned[cells[cand]] & many[cand][:, None]
    normals = normals_inside(domain.gradient, points[cells[cand]], inward)
    mean = (normals * use[..., None]).sum(axis=1)
    mean /= np.maximum(np.sqrt((mean**2).sum(axis=1)), 1e-300)[:, None]
    agree = np.einsum("cvd,cd->cv", normals, mean) > FLAT_COS
    cand = cand[(agree | ~use).all(axis=1)]
    keep = np.ones(len(cand), dtype=bool)
    n = int(cells.max()) + 1
    for size in range(2, d):  # the opposite face must not be on the boundary yet
        sel = k[cand] == size
        if sel.any():
            rows = np.sort(cells[cand[sel]][open_[cand[sel]]].reshape(-1, size), axis=1)
            taken = np.isin(_keys(rows, n), _boundary_face_keys(cells, nbr, size))
            keep[np.flatnonzero(sel)[taken]] = False
    cand = cand[keep]
    # One cell per vertex per round: the conditions were checked on the old boundary.
    claim = np.full(len(points), len(cand))
    np.minimum.at(claim, cells[cand].ravel(), np.repeat(np.arange(len(cand)), d + 1))
    won = cand[(claim[cells[cand]] == np.arange(len(cand))[:, None]).all(axis=1)]
    out[won] = False
    return out
