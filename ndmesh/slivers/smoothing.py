"""Quality-guarded vertex smoothing: raise the worst cell score around each vertex.

For every vertex of an independent set (no two share a cell) the search
direction is the finite-difference gradient of a smooth minimum of the scores
of its star; a short line search along it then keeps the best position, and
the move is accepted only if the star's worst score rises. Boundary vertices
search in their tangent plane and every trial position is projected back onto
the surface, so each score is that of a cell that could really exist.
"""

from math import factorial

import numpy as np

from ..simplices import boundary_facets
from . import surface
from .stars import Stars, independent, scores, simplex_scores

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


def _moves(points, cells, stars, verts, boundary, domain, h, ratio, sign):
    """Trial positions of each vertex: ``(positions (s, K, d), scores, volume costs)``.

    Scores are the star's worst score (``-inf`` if inadmissible); the cost of a
    trial is its change of mesh volume times ``sign`` (positive: the volume
    error grows). Column 0 is the current position.
    """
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
    hard[:, 1:] = np.where(ok, hard[:, 1:], -np.inf)
    grad = (soft[:, 1 : d + 1] - soft[:, d + 1 :]) / (2 * PROBE * h)[:, None]
    g = np.einsum("sj,sjd->sd", grad, U)
    gn = np.sqrt((g**2).sum(axis=1))
    g = g / np.where(gn > 0, gn, 1.0)[:, None]
    alphas = np.asarray(ALPHAS)[None, :, None] * h[:, None, None]
    line = _prepare(domain, x[:, None] + alphas * g[:, None], bnd, normal)
    lhard, _, lvol = _star_eval(points, cells, stars, verts, line, ratio)
    lhard = np.where(_admissible(domain, line, bnd, normal, h), lhard, -np.inf)
    pos = np.concatenate([probes, line], axis=1)
    score = np.concatenate([hard, lhard], axis=1)
    cost = (np.concatenate([vol, lvol], axis=1) - vol[:, :1]) * sign / factorial(d)
    return pos, score, np.where(bnd[:, None], cost, 0.0)


def _choose(score, cost, budget, tol):
    """One trial per vertex: the best free one if it gains, else the best within budget.

    Returns ``(column (s,), accepted (s,) bool)``.
    """
    rows = np.arange(len(score))
    free = np.where(cost <= tol[:, None], score, -np.inf)
    col = free.argmax(axis=1)
    ok = free[rows, col] > score[:, 0] + GAIN
    best = score.argmax(axis=1)
    gain = score[rows, best] - score[:, 0]
    need = np.flatnonzero(~ok & (gain > GAIN))
    if len(need) and budget > 0:
        need = need[np.argsort(-gain[need], kind="stable")]
        take = need[np.cumsum(cost[need, best[need]]) <= budget]
        col[take], ok[take] = best[take], True
    return col, ok


def improve(
    points, cells, verts, *, boundary, domain, size, ratio, rng, sign=0.0, budget=0.0
):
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
    sign : float
        Sign of the mesh volume error (``+1``: the mesh holds too much volume,
        ``-1``: too little, ``0``: ignore the volume).
    budget : float
        How much the volume error may grow; moves that shrink it are free.

    Returns
    -------
    points : (n, d) float
        A new array.
    moved : int
        Number of accepted moves.
    spent : float
        Growth of the volume error (negative if it shrank).
    """
    p = np.array(points, dtype=np.float64, copy=True)
    stars = Stars(cells, len(p))
    moved, spent = 0, 0.0
    todo = np.unique(np.asarray(verts, dtype=np.int64))
    while len(todo):
        sel = independent(todo, stars, cells, rng)
        if len(sel) == 0:
            break
        h = size(p[sel])
        pos, score, cost = _moves(
            p, cells, stars, sel, boundary, domain, h, ratio, sign
        )
        col, ok = _choose(score, cost, budget - spent, VOLUME_TOL * h ** p.shape[1])
        rows = np.flatnonzero(ok)
        p[sel[rows]] = pos[rows, col[rows]]
        moved += len(rows)
        spent += float(cost[rows, col[rows]].sum())
        todo = np.setdiff1d(todo, sel, assume_unique=True)
    return p, moved, spent


def volume_error_sign(points, cells, domain):
    """``+1`` if the mesh holds more volume than the domain, ``-1`` if less (estimated).

    A boundary facet ``F`` misses ``∫_F d ≈ (k+1)/(k+2)·|F|·d(centroid)`` of
    volume (``k = d - 1``; exact for a quadratic surface through its vertices).
    """
    bf = boundary_facets(cells)
    X = points[bf]
    E = X[:, 1:] - X[:, :1]
    area = np.sqrt(np.abs(np.linalg.det(np.einsum("fik,fjk->fij", E, E))))
    return float(np.sign((area * domain.distance(X.mean(axis=1))).sum()))


def uniformized(points, cells, verts, *, domain, size, ratio, floor, rng, sign):
    """Slide boundary vertices toward the mean of their boundary neighbours.

    Each vertex takes the longest of the steps 1, 1/2, 1/4 toward that mean
    (projected onto the surface) that does not grow the volume error (``sign``
    as in :func:`improve`) and keeps the cells around it at or above
    ``min(their worst score, floor)``. Returns ``(points, moved, spent)`` like
    :func:`improve`, with ``spent <= 0`` up to round-off.
    """
    n, d = points.shape
    p = np.array(points, dtype=np.float64, copy=True)
    bf = boundary_facets(cells)
    a, b = np.nonzero(~np.eye(d, dtype=bool))
    src, dst = bf[:, a].ravel(), bf[:, b].ravel()
    count = np.maximum(np.bincount(src, minlength=n), 1)
    stars = Stars(cells, n)
    moved, spent = 0, 0.0
    todo = np.unique(np.asarray(verts, dtype=np.int64))
    steps = np.array([0.0, 1.0, 0.5, 0.25])
    while len(todo):
        sel = independent(todo, stars, cells, rng)
        if len(sel) == 0:
            break
        x = p[sel]
        mean = np.stack([np.bincount(src, p[dst, k], n)[sel] for k in range(d)], 1)
        mean /= count[sel][:, None]
        h = size(x)
        everywhere = np.ones(len(sel), dtype=bool)
        normal = surface.unit_gradient(domain, x)
        trial = _prepare(
            domain,
            x[:, None] + steps[None, :, None] * (mean - x)[:, None],
            everywhere,
            normal,
        )
        hard, _, vol = _star_eval(p, cells, stars, sel, trial, ratio)
        ok = _admissible(domain, trial, everywhere, normal, h)
        ok &= hard >= np.minimum(hard[:, :1], floor)
        cost = (vol - vol[:, :1]) * sign / factorial(d)
        ok[:, 1:] &= cost[:, 1:] <= VOLUME_TOL * h[:, None] ** d
        ok[:, 0] = False
        col = ok.argmax(axis=1)  # the longest admissible step
        rows = np.flatnonzero(ok.any(axis=1))
        p[sel[rows]] = trial[rows, col[rows]]
        moved += len(rows)
        spent += float(cost[rows, col[rows]].sum())
        todo = np.setdiff1d(todo, sel, assume_unique=True)
    return p, moved, spent


def relaxed(points, cells, movable, *, ratio, floor, domain, score=None, omega=0.5):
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
    score : (m,) float, optional
        The cells' current scores, if known.
    omega : float
        Relaxation factor.

    Returns
    -------
    points : (n, d) float
        A new array.
    score : (m,) float
        The cells' scores at the new points.
    """
    n, d = points.shape
    if score is None:
        score = scores(points, cells, ratio)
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
    limit = np.minimum(score, floor)
    now = scores(new, cells, ratio)
    stars = Stars(cells, n)
    damaged = np.flatnonzero(now < limit)
    while len(damaged):
        back = np.unique(cells[damaged])
        new[back] = points[back]
        near = stars.cells_of(back)
        now[near] = scores(new, cells[near], ratio)
        damaged = near[now[near] < limit[near]]
    return new, now
