"""2-D triangle polish: edge flips, smoothing and a min-angle vertex polish.

Plain functions on ``points (n, 2) float`` and positively oriented
``cells (m, 3) int``, vectorised over independent sets (flips that share no
triangle, vertices that share no edge). Boundary edges never flip and only
the vertices the caller marks ``movable`` move, so the domain's boundary and
its corners stay exactly where they are.
"""

import time

import numpy as np

from ..constraints import FRAME, FREE, SLIDE, classified
from ..distmesh.final import onto
from ..distmesh.flips2d import around, flipped
from ..simplices import boundary_facets, edges
from ..sizing import as_size_function
from .odt import targets, without_inversions

# Candidate positions of the polish: RINGS circles of DIRECTIONS points, radii
# a fraction of the shortest star edge, shrunk by SHRINK on every refinement.
RINGS, DIRECTIONS, SHRINK = (0.25, 0.1, 0.04, 0.015), 12, 1.0


def min_angles(points, cells):
    """Smallest angle of each triangle in degrees, ``(m,)``; 0 for non-positive ones."""
    return _min_angle(*(points[cells[:, k]] for k in range(3)))


def _min_angle(a, b, c):
    """Smallest angle (degrees) of triangles ``a, b, c`` ``(..., 2)``; 0 if not positive."""
    la = ((b - c) ** 2).sum(axis=-1)
    lb = ((c - a) ** 2).sum(axis=-1)
    lc = ((a - b) ** 2).sum(axis=-1)
    # The smallest angle is opposite the shortest edge (law of cosines).
    s = np.minimum(np.minimum(la, lb), lc)
    big = la + lb + lc - s  # the sum of the two other squared edges
    prod = np.sqrt(np.maximum((la * lb * lc) / np.maximum(s, 1e-300), 0.0))
    cos = np.clip((big - s) / np.maximum(2 * prod, 1e-300), -1.0, 1.0)
    area2 = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
        c[..., 0] - a[..., 0]
    )
    return np.where(area2 > 0, np.degrees(np.arccos(cos)), 0.0)


def boundary_vertices(n, cells):
    """Mask ``(n,)`` of the vertices on a boundary edge of ``cells``."""
    on = np.zeros(n, dtype=bool)
    on[boundary_facets(cells)] = True
    return on


def _independent(keys, cand, e):
    """Candidates that have the smallest key among their candidate neighbours."""
    sel = cand.copy()
    both = cand[e[:, 0]] & cand[e[:, 1]]
    u, v = e[both, 0], e[both, 1]
    lose = np.where((keys[u] > keys[v]) | ((keys[u] == keys[v]) & (u > v)), u, v)
    sel[lose] = False
    return sel


def _star_best(p, t, verts, steps, slide=None, project=None, bf=None):
    """Best position of each vertex in ``verts`` for the minimum angle of its star.

    A pattern search: candidates on rings around the current best, radii a
    fraction of the shortest star edge, shrunk after every step. Vertices in
    ``slide`` try points along their boundary tangent instead, mapped onto the
    boundary by ``project``.
    """
    rows_c, rows_k = np.nonzero(np.isin(t, verts))
    order = np.argsort(t[rows_c, rows_k], kind="stable")
    rows_c, rows_k = rows_c[order], rows_k[order]
    v = t[rows_c, rows_k]
    a, b = p[t[rows_c, (rows_k + 1) % 3]], p[t[rows_c, (rows_k + 2) % 3]]
    starts = np.flatnonzero(np.append(True, v[1:] != v[:-1]))
    group = np.cumsum(np.append(True, v[1:] != v[:-1])) - 1
    lmin = np.minimum.reduceat(
        np.minimum(((a - p[v]) ** 2).sum(axis=1), ((b - p[v]) ** 2).sum(axis=1)), starts
    ) ** 0.5
    best = p[v[starts]].copy()
    score = np.minimum.reduceat(_min_angle(p[v], a, b), starts)
    start_score = score.copy()
    phi = 2 * np.pi * np.arange(DIRECTIONS) / DIRECTIONS
    ring = np.concatenate([r * np.stack([np.cos(phi + r), np.sin(phi + r)], axis=1) for r in RINGS])
    vs = v[starts]
    sl = np.zeros(len(vs), dtype=bool) if slide is None else slide[vs]
    if sl.any():
        prv, nxt = np.zeros(len(p), dtype=np.int64), np.zeros(len(p), dtype=np.int64)
        prv[bf[:, 1]], nxt[bf[:, 0]] = bf[:, 0], bf[:, 1]
        tan = p[nxt[vs[sl]]] - p[prv[vs[sl]]]
        tan /= np.linalg.norm(tan, axis=1)[:, None]
        line = np.linspace(-1, 1, len(ring)) * 2 * max(RINGS)
    for _ in range(steps):
        X = best[:, None, :] + lmin[:, None, None] * ring[None]  # (g, K, 2)
        if sl.any():
            Y = best[sl][:, None, :] + (lmin[sl, None] * line[None])[:, :, None] * tan[:, None, :]
            X[sl] = project(Y.reshape(-1, 2)).reshape(Y.shape)
        s = np.minimum.reduceat(_min_angle(X[group], a[:, None], b[:, None]), starts, axis=0)
        k = s.argmax(axis=1)
        gain = s[np.arange(len(k)), k] > score
        best[gain] = X[gain, k[gain]]
        score[gain] = s[gain, k[gain]]
        if sl.any():
            line = line / 2
    return vs, best, score, start_score


def polished(points, cells, movable, *, target=45.0, rounds=8, steps=4, slide=None, project=None):
    """Raise the smallest angles: move vertices of the worst triangles, then flip.

    Each round takes the ``movable`` vertices of triangles below ``target``
    degrees, keeps an independent set of them (worst star first), moves each
    to the position found best for the minimum angle of its star (accepted
    only if that minimum rises), then restores the Delaunay property with
    :func:`flipped`, which never lowers the smallest angle.

    Parameters
    ----------
    points : (n, 2) float
    cells : (m, 3) int
        Positively oriented.
    movable : (n,) bool
        Vertices that may move (interior, not fixed).
    slide : (n,) bool, optional
        Boundary vertices that may slide along the boundary, mapped back onto
        it by ``project((k, 2)) -> (k, 2)``.

    Returns
    -------
    points : (n, 2) float
    cells : (m, 3) int
    moves : int
    flips : int
    """
    p, t = np.array(points, dtype=np.float64, copy=True), np.asarray(cells)
    e = edges(t)
    moves = flips = 0
    bf = boundary_facets(t) if slide is not None else None  # flips keep it
    stuck = np.zeros(len(p), dtype=bool)  # tried without gain: let neighbours try
    for _ in range(rounds):
        ang = min_angles(p, t)
        bad = ang < target
        if not bad.any():
            break
        vmin = np.full(len(p), np.inf)
        np.minimum.at(vmin, t.ravel(), np.repeat(ang, 3))
        cand = np.zeros(len(p), dtype=bool)
        cand[t[bad]] = True
        cand &= (movable if slide is None else movable | slide) & ~stuck
        sel = np.flatnonzero(_independent(vmin, cand, e))
        if len(sel) == 0:
            break
        v, best, score, before = _star_best(p, t, sel, steps, slide, project, bf)
        gain = score > before + 1e-9
        stuck[v[~gain]] = True
        if not gain.any():
            continue
        p[v[gain]] = best[gain]
        moves += int(gain.sum())
        t, nf = flipped(p, t, active=around(t, v[gain], len(p)))
        flips += nf
        if nf:
            e = edges(t)
    return p, t, moves, flips


def odt_smoothed(points, cells, movable):
    """One Jacobi sweep of optimal-Delaunay smoothing (Chen & Xu).

    Each movable vertex goes to the area-weighted mean of the circumcentres of
    its triangles (:func:`ndmesh.odt.targets`); moves that would invert a
    triangle are undone.

    Returns
    -------
    (n, 2) float
    """
    p = np.asarray(points, dtype=np.float64)
    goal = targets(p, cells)
    free = movable & np.isfinite(goal).all(axis=1)
    new = p.copy()
    new[free] = goal[free]
    return without_inversions(p, new, cells)


def angle_polish(points, cells, movable, *, slide=None, project=None, sweeps=1, target=45.0):
    """The 2-D mesh polish: ODT smoothing sweeps, flips, then :func:`polished`.

    Parameters
    ----------
    points : (n, 2) float
    cells : (m, 3) int
        A valid, positively oriented triangulation.
    movable : (n,) bool
        Vertices that may move (not on the boundary, not fixed).
    slide, project
        Boundary vertices that may slide along the boundary, and the map
        ``(k, 2) -> (k, 2)`` onto it (see :func:`polished`).

    Returns
    -------
    points : (n, 2) float
    cells : (m, 3) int
    info : dict
        ``min_before``, ``min_after`` (degrees), ``moves``, ``flips``.
    """
    before = float(min_angles(points, cells).min(initial=180.0))
    p, t, flips = np.asarray(points, dtype=np.float64), np.asarray(cells), 0
    for _ in range(sweeps):
        p = odt_smoothed(p, t, movable)
        t, nf = flipped(p, t)
        flips += nf
    p, t, moves, nf = polished(p, t, movable, target=target, slide=slide, project=project)
    after = float(min_angles(p, t).min(initial=180.0))
    if after < before:  # never make the mesh worse
        return np.array(points, dtype=np.float64), np.asarray(cells), dict(
            min_before=before, min_after=before, moves=0, flips=0)
    return p, t, dict(min_before=before, min_after=after, moves=moves, flips=flips + nf)


def stage(state, domain, h, settings):
    """The improvement stage: :func:`angle_polish`, each vertex as its constraint allows.

    Interior vertices move; boundary vertices that slide or lie on straight
    edges (``SLIDE``, ``FRAME``) slide along the boundary and are projected
    back; fixed vertices and those at sharp spots stay.
    """
    tic = time.perf_counter()
    size = state.size if state.size is not None else as_size_function(h, domain, geps=settings.geps)[0]
    c = classified(state.points, state.cells, domain, state.fixed, size)
    points, cells, report = angle_polish(
        state.points, state.cells, c.of(FREE), slide=c.of(SLIDE) | c.of(FRAME),
        project=onto(domain),
    )
    report["seconds"] = time.perf_counter() - tic
    state.info["timings"]["angles"] = report["seconds"]
    return state.replace(points=points, cells=cells, info={**state.info, "angles": report})
