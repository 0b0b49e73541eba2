"""Quality-guarded vertex smoothing: raise the worst cell score around each vertex.

For every vertex of an independent set (no two share a cell) the search
direction is the finite-difference gradient of a smooth minimum of the scores
of its star; a short line search along it then keeps the best position, and
the move is accepted only if the star's worst score rises. Boundary vertices
search in their tangent plane and every trial position is projected back onto
the surface, so each score is that of a cell that could really exist.
"""

import numpy as np

from ..simplices import cell_neighbors
from . import surface
from .stars import Stars, independent, simplex_scores

ALPHAS = (0.3, 0.15, 0.075, 0.0375, 0.019, 0.0095)  # line-search steps, times h
PROBE = 0.01  # finite-difference step, times h
SOFT = 1.0  # degrees: softness of the smooth minimum that gives the direction
GAIN = 1e-3  # degrees: the smallest improvement that counts
VOLUME_TOL = 1e-12  # times h^d: volume changes below this do not count
CHUNK = 400_000  # star-cell evaluations per batch (bounds the memory)


def _star_eval(points, cells, stars, verts, trial, ratio):
    """Worst score, smooth worst score and volume of each vertex's star at ``trial (s, K, d)``.

    Returns three ``(s, K)`` arrays.
    """
    s, K, _d = trial.shape
    hard, soft, vol = np.empty((s, K)), np.empty((s, K)), np.empty((s, K))
    cum = np.cumsum(stars.degree(verts)) * K
    cuts = np.searchsorted(cum, np.arange(CHUNK, cum[-1] + CHUNK, CHUNK), side="right")
    cuts = np.unique(np.clip(cuts, 1, s))
    for sub in np.split(np.arange(s), cuts[cuts < s]):
        owner, c, slot = stars.gather(verts[sub])
        X = np.repeat(points[cells[c]][:, None], K, axis=1)  # (E, K, d + 1, d)
        X[np.arange(len(c)), :, slot] = trial[sub][owner]
        S = simplex_scores(X, ratio)  # (E, K)
        starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
        lo = np.minimum.reduceat(S, starts, axis=0)
        w = np.add.reduceat(np.exp(-(S - lo[owner]) / SOFT), starts, axis=0)
        hard[sub], soft[sub] = lo, lo - SOFT * np.log(w)
        E = X[..., 1:, :] - X[..., :1, :]
        vol[sub] = np.add.reduceat(np.linalg.det(E), starts, axis=0)
    return hard, soft, vol


def _prepare(domain, x, boundary, normal):
    """Trial positions on the surface for boundary vertices; inside for the others."""
    out = x.copy()
    if boundary.any():
        b = boundary
        flat = out[b].reshape(-1, x.shape[-1])
        out[b] = surface.project(domain, flat).reshape(out[b].shape)
    return out


def _admissible(domain, trial, boundary, normal, h):
    """``(s, K)`` mask: interior trials inside, boundary trials on the surface, normal kept."""
    s, K, d = trial.shape
    flat = trial.reshape(-1, d)
    dist = domain.distance(flat).reshape(s, K)
    ok = np.where(boundary[:, None], np.abs(dist) <= 1e-6 * h[:, None], dist < 0)
    if boundary.any():
        nb = surface.unit_gradient(domain, trial[boundary].reshape(-1, d)).reshape(
            -1, K, d
        )
        turn = (nb * normal[boundary][:, None, :]).sum(axis=2)
        ok[boundary] &= turn > surface.KEEP_NORMAL_COS
    return ok


def _error_sign(points, cells, nbr, stars, verts, domain):
    """Sign ``(s,)`` of the local volume error at boundary vertices.

    Negative where the centroids of the boundary facets around the vertex lie
    inside the domain (the mesh misses volume there: the star may only grow),
    positive where they lie outside (the star may only shrink).
    """
    owner, c, slot = stars.gather(verts)
    d = points.shape[1]
    j = np.arange(d + 1)
    hit = (nbr[c] < 0) & (
        j[None, :] != slot[:, None]
    )  # boundary facets through the vertex
    e, jj = np.nonzero(hit)
    total = points[cells[c[e]]].sum(axis=1)
    centroid = (total - points[cells[c[e], jj]]) / d
    err = np.bincount(owner[e], domain.distance(centroid), minlength=len(verts))
    return np.sign(err)


def _moves(points, cells, stars, verts, boundary, domain, h, ratio, nbr):
    """Best admissible position ``(s, d)`` of each vertex, and whether it is a gain."""
    x = points[verts]
    s, d = x.shape
    bnd = boundary[verts]
    normal = np.zeros_like(x)
    U = np.broadcast_to(np.eye(d), (s, d, d)).copy()
    if bnd.any():
        normal[bnd] = surface.unit_gradient(domain, x[bnd])
        U[bnd, : d - 1] = surface.tangent_frames(normal[bnd])
        U[bnd, d - 1] = 0.0
    step = (PROBE * h)[:, None, None]
    probes = np.concatenate(
        [x[:, None], x[:, None] + step * U, x[:, None] - step * U], axis=1
    )
    probes = _prepare(domain, probes, bnd, normal)
    hard, soft, vol = _star_eval(points, cells, stars, verts, probes, ratio)
    ok = _admissible(domain, probes[:, 1:], bnd, normal, h)
    sign = np.zeros(s)
    if bnd.any():
        sign[bnd] = _error_sign(points, cells, nbr, stars, verts[bnd], domain)
    tol = (VOLUME_TOL * h**d)[:, None]

    def volume_ok(v):  # the local volume error must not grow
        return (v - vol[:, :1]) * sign[:, None] <= tol

    hard[:, 1:] = np.where(ok & volume_ok(vol[:, 1:]), hard[:, 1:], -np.inf)
    grad = (soft[:, 1 : d + 1] - soft[:, d + 1 :]) / (2 * PROBE * h)[:, None]
    g = np.einsum("sj,sjd->sd", grad, U)
    gn = np.sqrt((g**2).sum(axis=1))
    g = g / np.where(gn > 0, gn, 1.0)[:, None]
    alphas = np.asarray(ALPHAS)[None, :, None] * h[:, None, None]
    line = _prepare(domain, x[:, None] + alphas * g[:, None], bnd, normal)
    lhard, _, lvol = _star_eval(points, cells, stars, verts, line, ratio)
    lhard = np.where(
        _admissible(domain, line, bnd, normal, h) & volume_ok(lvol), lhard, -np.inf
    )
    allpos = np.concatenate([probes, line], axis=1)
    allsc = np.concatenate([hard, lhard], axis=1)
    best = allsc.argmax(axis=1)
    gain = allsc[np.arange(s), best] > hard[:, 0] + GAIN
    return allpos[np.arange(s), best], gain


def improve(points, cells, verts, *, boundary, domain, size, ratio, rng, sweeps=1):
    """Smooth ``verts`` so that the worst score around each one rises.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    verts : (s,) int
        Vertices allowed to move (fixed and feature vertices excluded by the caller).
    boundary : (n,) bool
        Vertices that must stay on the surface.
    domain : Geometry
    size : callable
        ``size(x (s, d)) -> (s,)`` local edge length.
    ratio : float
        Score weight of large angles (see :func:`.stars.scores`).
    rng : numpy.random.Generator
    sweeps : int
        Passes over ``verts``.

    Returns
    -------
    points : (n, d) float
        A new array.
    moved : int
        Number of accepted moves.
    """
    p = np.array(points, dtype=np.float64, copy=True)
    stars = Stars(cells, len(p))
    nbr = cell_neighbors(cells)
    moved = 0
    for _ in range(sweeps):
        todo = np.unique(np.asarray(verts, dtype=np.int64))
        while len(todo):
            sel = independent(todo, stars, cells, rng)
            if len(sel) == 0:
                break
            pos, gain = _moves(
                p, cells, stars, sel, boundary, domain, size(p[sel]), ratio, nbr
            )
            p[sel[gain]] = pos[gain]
            moved += int(gain.sum())
            todo = np.setdiff1d(todo, sel, assume_unique=True)
    return p, moved


def relaxed(points, cells, movable, *, ratio, floor, domain, omega=0.5):
    """One Jacobi sweep of volume-weighted centroid smoothing of interior vertices.

    Every movable vertex steps ``omega`` of the way to the volume-weighted mean
    of the centroids of its cells. Moves are then undone, vertex by vertex,
    wherever a cell's score fell below ``min(old score, floor)`` or a vertex
    left the domain, until no such cell remains.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    movable : (n,) bool
        Interior vertices that may move.
    ratio, floor : float
        Score weight of large angles, and the score no cell may newly drop below.
    domain : Geometry
    omega : float
        Relaxation factor.

    Returns
    -------
    (n, d) float
        A new array.
    """
    n, d = points.shape
    vol = np.abs(np.linalg.det(points[cells[:, 1:]] - points[cells[:, :1]]))
    w = np.repeat(vol, d + 1)
    centre = np.repeat(points[cells].mean(axis=1), d + 1, axis=0)
    flat = cells.ravel()
    den = np.bincount(flat, w, n)
    goal = np.stack([np.bincount(flat, w * centre[:, k], n) for k in range(d)], axis=1)
    goal /= np.where(den > 0, den, 1.0)[:, None]
    new = points.copy()
    new[movable] += omega * (goal[movable] - points[movable])
    out = movable & (domain.distance(new) >= 0)
    new[out] = points[out]
    from .stars import scores

    before = scores(points, cells, ratio)
    limit = np.minimum(before, floor)
    for _ in range(50):
        damaged = scores(new, cells, ratio) < limit
        if not damaged.any():
            break
        back = np.unique(cells[damaged])
        new[back] = points[back]
    return new
