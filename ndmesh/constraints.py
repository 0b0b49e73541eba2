"""What each vertex may do: the :class:`Constraint`, one per mesh, asked by every stage.

A vertex is one of five kinds (CGAL's "dimension of the feature it is on"):

- ``FREE``: an interior vertex; it moves anywhere (``dim = d``);
- ``SLIDE``: a boundary vertex in a smooth spot of the surface: the normal
  barely turns within ``PROBE · h`` of it (:func:`classify`), or it lies on one
  operand's surface a hair off a CSG crease (:func:`hugging`). It moves within
  its tangent plane and is put back by the one projection,
  :meth:`ndmesh.geometry.base.Geometry.project` (``dim = d - 1``);
- ``FRAME``: a boundary vertex on or beside *flat* features (the faces,
  2-faces and edges of a box): it moves within every flat face through it
  (:func:`flat_frames`), which keeps it exactly on the surface
  (``dim = d - rank``);
- ``CREASE``: a vertex on the crease where a CSG's two operand surfaces cross:
  it moves along the crease and is put back on it by Newton projection onto
  both (:func:`crease_frames`, ``dim = d - 2``);
- ``FIXED``: corners, sharp edges, the fixed points (``dim = 0``).

:func:`classified` computes the record; :func:`moved` applies a step as the
record allows. The "a hair" distances that define these kinds live here too:
``PROBE``, ``HUG`` (this module), ``SNAP`` and ``REACH`` (the final
triangulation's snaps onto the surface and onto flat features) and ``NOTCH``
(how far outside a cell across a concave crease may reach).
"""

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from .geometry.creases import nearest_parts
from .geometry.creases import onto as onto_crease
from .geometry.points import unit_gradient
from .simplices import boundary_facets, facet_normals

FIXED, FREE, SLIDE, FRAME, CREASE = range(5)

# Distances in units of the local h. SNAP: at the end of the loop, points this
# close to the boundary go onto it. REACH: a boundary point this close to another
# flat face goes onto the feature where the two meet (a hair off it, in a 4-D box
# minus ball at h=0.3, flat cells were dropped and pinched the boundary). NOTCH:
# how far outside a well-shaped cell across a concave crease may have its
# centroid. CROWD: a free point this close to a fixed one is removed (the loop's
# points start 0.5·h from them). DEEP: a point or a flat cell deeper inside is
# not on the surface (an exposed vertex; a crack across a thin part).
SNAP, REACH, NOTCH, CROWD, DEEP = 0.05, 0.1, 0.01, 0.25, 0.25

SMOOTH_COS = np.cos(np.radians(20.0))  # the normal turns < 20° within PROBE·h: smooth
FACET_COS = np.cos(np.radians(60.0))  # and no facet around the vertex is tilted more
PROBE = 0.03  # times h: the reach of the smoothness probes (0.1 froze vertices near creases)
KEEP_NORMAL_COS, PROJECTION_STEPS = np.cos(np.radians(15.0)), 4  # a slide turns the normal < 15°


def classify(points, cells, domain, fixed, size):
    """``(boundary, untilted, smooth)``, three ``(n,)`` bool masks of the points.

    ``smooth``: the boundary vertices, not ``fixed (n,) bool``, in smooth spots
    of the surface, whatever the facets around them (a flat cell lying on the
    surface tilts its facets, and the vertices of such a cell may still be
    peeled free of it); ``untilted``: those of them with no boundary facet
    tilted more than 60° from their normal. ``size(x (s, d)) -> (s,)`` is the
    local edge length.
    """
    n, d = points.shape
    bf = boundary_facets(cells)
    boundary = np.zeros(n, dtype=bool)
    boundary[bf] = True
    verts = np.flatnonzero(boundary)
    x = points[verts]
    normal = np.zeros((n, d))
    normal[verts] = unit_gradient(domain, x)
    # The normal must turn smoothly: probe it a little way along the surface, and inward (on a
    # sharp feature the gradient picks one face; only that probe lands on another: a 4-D 2-face).
    frames = np.concatenate([tangent_frames(normal[verts]), normal[verts][:, None]], axis=1)
    step = (PROBE * size(x))[:, None, None]
    probes = np.concatenate([x[:, None] + step * frames[:, :-1], x[:, None] - step * frames], axis=1)
    probes = domain.project(probes.reshape(-1, d), steps=PROJECTION_STEPS).reshape(probes.shape)
    turn = unit_gradient(domain, probes.reshape(-1, d)).reshape(probes.shape)
    smooth = np.zeros(n, dtype=bool)
    smooth[verts] = (np.einsum("skd,sd->sk", turn, normal[verts]) > SMOOTH_COS).all(axis=1)
    fn = facet_normals(points, bf)
    worst = np.ones(n)
    for k in range(bf.shape[1]):
        c = np.abs((fn * normal[bf[:, k]]).sum(axis=1))
        np.minimum.at(worst, bf[:, k], c)
    smooth[fixed] = False
    return boundary, smooth & (worst > FACET_COS), smooth


class Frames(NamedTuple):
    """Boundary vertices that move only within given directions, for the smoothing.

    ``mask (n,)`` marks them, ``frames (n, d, d)`` holds their directions
    (:func:`flat_frames`); those also in ``crease (n,)`` are put back on a CSG
    crease with ``parts`` (:func:`crease_frames`), the others need no projection.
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

    Vertices on a crease where two operand surfaces of a CSG domain (or of a CSG
    operand) cross get the ``d - 2`` directions orthogonal to both normals; such a
    vertex moves along it and is put back by Newton projection onto both surfaces
    (:func:`ndmesh.geometry.creases.onto`, the crease :func:`~ndmesh.geometry.creases.nearest_parts`).

    Returns ``(mask (n,), frames (n, d, d))``.
    """
    n, d = points.shape
    mask, frames = np.zeros(n, dtype=bool), np.zeros((n, d, d))
    parts = nearest_parts(domain.crease_nodes())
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


def crease_sliders(points, n_fixed, domain, h, size, *, candidates=None):
    """``(n,)`` bool: those of the first ``n_fixed`` points on the domain's CSG
    crease, so that they may slide along it (:func:`crease_frames`).

    ``candidates (n,) bool`` are the fixed points that sample a feature with a
    projection (:meth:`ndmesh.improve.state.State.sliders`); without them, the
    fixed points equal to samples of such a feature of ``domain.features(h)``.
    """
    n = len(points)
    if candidates is None:
        candidates = np.zeros(n, dtype=bool)
        f = [f.points for f in domain.features(h) if f.project is not None] if n_fixed else []
        if len(f) and sum(map(len, f)):
            x = points[:n_fixed]
            candidates[:n_fixed] = cKDTree(np.vstack(f)).query(x)[0] <= 1e-9 * size(x)
    return crease_frames(points, np.flatnonzero(candidates), domain, size)[0]


def constrained(p, t, stuck, domain, size):
    """Boundary vertices that move within flat faces or along a CSG crease.

    Returns a :class:`Frames` for the smoothing (:func:`flat_frames`,
    :func:`crease_frames`).
    """
    mask, frames = flat_frames(p, t, np.flatnonzero(stuck))
    on, along = crease_frames(p, np.flatnonzero(stuck & ~mask), domain, size)
    frames[on] = along[on]
    return Frames(mask | on, frames, on, nearest_parts(domain.crease_nodes()))


HUG = 0.1  # times h: a boundary vertex on one operand surface this close to a CSG crease slides


def hugging(p, cand, domain, size):
    """``(n,)`` bool: the ``cand`` vertices within ``HUG · h`` of a CSG crease (off it).

    For a loop point a hair off the crease (on one operand's smooth surface) the probe
    of :func:`classify` reaches over the crease, so it does not count as in a smooth
    spot; sliding along its own surface (each trial keeps its normal) frees it.
    """
    out = np.zeros(len(p), dtype=bool)
    parts = nearest_parts(domain.crease_nodes())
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


def tangent_frames(normals):
    """Orthonormal bases ``(s, d - 1, d)`` of the planes orthogonal to ``normals (s, d)``."""
    _, _, vt = np.linalg.svd(normals[:, None, :])
    return vt[:, 1:, :]


class Constraint(NamedTuple):
    """What each of ``n`` vertices may do (see the module notes).

    Attributes
    ----------
    kind : (n,) int8
        ``FIXED``, ``FREE``, ``SLIDE``, ``FRAME`` or ``CREASE``.
    dim : (n,) int
        Dimension of the set the vertex moves in: ``d`` free, ``d - 1`` on
        the surface, ``d - rank`` within flat faces, ``d - 2`` on a crease,
        ``0`` fixed.
    frame : (n, d, d) float
        For ``FRAME`` and ``CREASE`` vertices, and ``SLIDE`` ones where the
        surface is flat and their facets are tilted (``framed``), an
        orthonormal basis of their directions in the first rows, zero rows
        after; zero elsewhere.
    framed : (n,) bool
        The vertices with a ``frame``.
    boundary : (n,) bool
        Vertices of boundary facets.
    smooth : (n,) bool
        Boundary vertices (not fixed) in smooth spots of the surface.
    untilted : (n,) bool
        ``smooth`` ones whose boundary facets all lie within 60° of the
        surface (``FACET_COS``): a stage that moves a whole star at once
        (ODT) slides only these.
    pinned : (n,) bool
        The mesh's fixed points (the domain's features and the user's
        points), also those that slide along a crease.
    parts : callable or None
        ``crease_parts`` of the domain's creases, each point's nearest (for ``CREASE``).
    """

    kind: np.ndarray
    dim: np.ndarray
    frame: np.ndarray
    framed: np.ndarray
    boundary: np.ndarray
    smooth: np.ndarray
    untilted: np.ndarray
    pinned: np.ndarray
    parts: Callable | None

    @property
    def flat(self):
        """The ``FRAME`` and ``CREASE`` vertices as :class:`Frames` (for the smoothing)."""
        crease = self.kind == CREASE
        return Frames(crease | (self.kind == FRAME), self.frame, crease, self.parts)

    def replace(self, **changes):  # a copy with ``changes``
        return self._replace(**changes)

    def of(self, kind):  # (n,) bool: the vertices of ``kind``
        return self.kind == kind


def classified(points, cells, domain, pinned, size, *, sliders=None, along=None):
    """The :class:`Constraint` of the mesh's vertices.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    domain : Geometry
    pinned : (n,) bool
        The fixed points.
    size : callable
        ``size(x (s, d)) -> (s,)`` local edge length.
    sliders : (n,) bool, optional
        Those pinned points that may slide along their CSG crease
        (:func:`crease_sliders`); none by default.
    along : (n,) bool, optional
        Pinned points on a sharp edge: they move along it where it is
        straight (``FRAME``, ``dim == 1``), else stay; none by default.
    """
    n, d = points.shape
    sliders, along = (np.zeros(n, dtype=bool) if m is None else m for m in (sliders, along))
    fixed = pinned & ~sliders & ~along
    boundary, untilted, smooth = classify(points, cells, domain, pinned, size)  # crease samples: not smooth
    slide = smooth | hugging(points, boundary & ~smooth & ~pinned, domain, size)
    # Frames also for sliding vertices with tilted facets (where the surface is
    # flat), which a stage that moves whole stars moves only within them.
    flat = constrained(points, cells, boundary & ~untilted & ~fixed, domain, size)
    kind = np.full(n, FIXED, dtype=np.int8)
    kind[~boundary & ~fixed] = FREE
    kind[slide] = SLIDE
    kind[flat.mask & ~slide] = FRAME
    kind[flat.crease & ~slide] = CREASE
    dim = np.zeros(n, dtype=np.int64)
    dim[kind == FREE], dim[kind == SLIDE] = d, d - 1
    framed = (kind == FRAME) | (kind == CREASE)
    dim[framed] = (np.abs(flat.frames[framed]).sum(axis=2) > 0).sum(axis=1)
    stay = along & ~((kind == FRAME) & (dim == 1))  # a curved edge, a corner's facets: fixed
    kind[stay], dim[stay] = FIXED, 0
    return Constraint(kind, dim, flat.frames, flat.mask & ~stay, boundary, smooth, untilted, pinned, flat.parts)


def moved(points, verts, step, constraint, domain):
    """``points`` with ``verts`` moved by ``step (s, d)`` as their constraint allows (a copy).

    ``FREE`` vertices take the step; ``SLIDE`` vertices its tangential part,
    then go back onto the surface (``domain.project``) unless that ends off it by
    over 1e-3 of the step (as on an operand's face inside a union); ``FRAME`` and ``CREASE``
    vertices its part within their frame (``x + U Uᵀ step``), the latter then
    back onto the crease; a ``FRAME`` move that leaves the surface (out of the
    face's extent) and a ``CREASE`` move whose projection fails are not made;
    ``FIXED`` vertices stay.
    """
    p = np.array(points, dtype=np.float64, copy=True)
    verts = np.asarray(verts, dtype=np.int64)
    kind = constraint.kind[verts]
    free = verts[kind == FREE]
    p[free] += step[kind == FREE]
    sel = kind == SLIDE
    if sel.any():
        v, s = verts[sel], step[sel]
        g = domain.gradient(p[v])
        g /= np.maximum(np.sqrt((g**2).sum(axis=1)), 1e-300)[:, None]
        x = domain.project(p[v] + (s - (s * g).sum(axis=1)[:, None] * g), steps=6)
        ok = np.abs(domain.distance(x)) <= np.maximum(1e-3 * np.linalg.norm(s, axis=1), np.abs(domain.distance(p[v])))
        p[v[ok]] = x[ok]
    for k in (FRAME, CREASE):
        sel = kind == k
        if not sel.any():
            continue
        v, s = verts[sel], step[sel]
        U = constraint.frame[v]
        x = p[v] + np.einsum("sjd,sj->sd", U, np.einsum("sjd,sd->sj", U, s))
        length = np.sqrt((s**2).sum(axis=1))
        if k == CREASE:  # converged to 1e-9 of the step
            x, ok = onto_crease(x, constraint.parts, tol=1e-9 * length.max())
        else:
            ok = np.abs(domain.distance(x)) <= 1e-6 * length
        p[v[ok]] = x[ok]
    return p
