"""Quality-guarded vertex smoothing by local search around each vertex.

For every vertex of an independent set (no two share a cell) a search
direction comes from finite differences of an objective of its star, a short
line search along it follows, and the best admissible trial is kept only if
it improves the objective. Two objectives:

* :func:`improve` raises the star's *worst* score (a smooth minimum gives the
  direction): this is what removes slivers;
* :func:`polished` raises the star's *mean* radius ratio while no cell drops
  below ``min(its worst score, floor)``: this lifts the average afterwards.

Boundary vertices search in their tangent plane and every trial is projected
back onto the surface, so each score is that of a cell that could exist.
Moves of boundary vertices change the mesh volume; a volume budget keeps the
volume error from growing (see :func:`improve`).
"""

from math import factorial

import numpy as np

from ... import constraints, linalg, quality
from ...geometry import creases
from .stars import GAIN, Stars, independent, simplex_scores

ALPHAS = (0.3, 0.15, 0.075, 0.0375, 0.019, 0.0095)  # line-search steps, times h
MEAN_ALPHAS = (0.1, 0.05, 0.025)  # shorter ones when raising the mean
PROBE = 0.01  # finite-difference step, times h
SOFT = 1.0  # degrees: softness of the smooth minimum that gives the direction
Q_GAIN = 1e-4  # the smallest gain of the star's mean radius ratio that counts
VOLUME_TOL = 1e-12  # times h^d: volume changes below this do not count
CHUNK = 400_000  # star-cell evaluations per batch (bounds the memory)
STAR_METRICS = ("radius_ratio", "min_dihedral_deg", "max_dihedral_deg", "volume")


def star_values(
    points, cells, stars, verts, trial, ratio, *, mean_q=False, volume=None
):
    """Each vertex's star evaluated with the vertex at ``trial (s, K, d)``.

    Returns four ``(s, K)`` arrays: the worst score, a smooth minimum of the
    scores, the star volume (only where the ``volume (s,)`` mask is set, 0
    elsewhere: an interior vertex's star keeps its volume), and the mean
    radius ratio (``None`` unless ``mean_q``).
    """
    s, K, _ = trial.shape
    hard, soft, vol = np.empty((s, K)), np.empty((s, K)), np.zeros((s, K))
    volume = np.ones(s, dtype=bool) if volume is None else volume
    qmean = np.empty((s, K)) if mean_q else None
    cum = np.cumsum(stars.degree(verts)) * K
    cuts = np.searchsorted(cum, np.arange(CHUNK, cum[-1] + CHUNK, CHUNK), side="right")
    cuts = np.unique(np.clip(cuts, 1, s))
    for sub in np.split(np.arange(s), cuts[cuts < s]):
        owner, c, slot = stars.gather(verts[sub])
        X = np.repeat(points[cells[c]][:, None], K, axis=1)  # (E, K, d + 1, d)
        X[np.arange(len(c)), :, slot] = trial[sub][owner]
        starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
        d = X.shape[-1]
        if mean_q:
            m = quality.simplex_metrics(X.reshape(-1, d + 1, d), STAR_METRICS)
            S = np.minimum(m["min_dihedral_deg"], ratio * (180 - m["max_dihedral_deg"]))
            S = S.reshape(len(c), K)
            count = np.diff(np.r_[starts, len(owner)])[:, None]
            q = m["radius_ratio"].reshape(len(c), K)
            qmean[sub] = np.add.reduceat(q, starts, axis=0) / count
            V = m["volume"].reshape(len(c), K)
        else:
            S = simplex_scores(X, ratio)  # (E, K)
            V = np.zeros(S.shape)
            need = volume[sub][owner]
            V[need] = linalg.det(X[need, :, 1:] - X[need, :, :1]) / factorial(d)
        lo = np.minimum.reduceat(S, starts, axis=0)
        w = np.add.reduceat(np.exp(-(S - lo[owner]) / SOFT), starts, axis=0)
        hard[sub], soft[sub] = lo, lo - SOFT * np.log(w)
        vol[sub] = np.add.reduceat(V, starts, axis=0)
    return hard, soft, vol, qmean


def volume_cost(change, error):
    """How much a volume ``change`` grows the magnitude of the mesh's volume error.

    ``error`` is the estimated error ``V_mesh - V_exact``: ``0`` means the
    volume is exact (a box's flat faces), so every change counts; ``±inf``
    that only its sign is known. A change that shrinks the error is negative
    cost until it would overshoot zero; past that it counts again
    (``|error + change| - |error|``).
    """
    if not error:
        return np.abs(change)
    grow = change * np.sign(error)
    return np.where(grow >= -abs(error), grow, -grow - 2 * abs(error))


def spent_error(error, spent):
    """The volume error after moves that cost ``spent`` (``0`` if they would cross zero)."""
    return float(np.sign(error)) * max(abs(error) + spent, 0.0)


def on_surface(domain, x, boundary, normal):
    """Trials ``x (s, K, d)`` with the rows of boundary vertices projected onto the surface."""
    out = x.copy()
    if boundary.any():
        flat = out[boundary].reshape(-1, x.shape[-1])
        out[boundary] = domain.project(flat, steps=constraints.PROJECTION_STEPS).reshape(out[boundary].shape)
    return out


def admissible(domain, trial, boundary, normal, h, flat=None):
    """``(s, K)`` mask: interior trials inside, boundary trials on the surface, normal kept.

    Rows in the ``flat (s,)`` mask (vertices moving within flat faces, not
    projected) need only stay on the surface.
    """
    s, K, d = trial.shape
    dist = domain.distance(trial.reshape(-1, d)).reshape(s, K)
    ok = np.where(boundary[:, None], np.abs(dist) <= 1e-6 * h[:, None], dist < 0)
    turns = boundary if flat is None else boundary & ~flat
    if turns.any():
        nb = constraints.unit_gradient(domain, trial[turns].reshape(-1, d))
        turn = (nb.reshape(-1, K, d) * normal[turns][:, None, :]).sum(axis=2)
        ok[turns] &= turn > constraints.KEEP_NORMAL_COS
    return ok


def _search(
    points, cells, stars, verts, boundary, domain, h, ratio, error, *, mean_q, line_q=False,
    flat=None,
):
    """Probe and line-search trials of each vertex.

    Returns ``(positions (s, K, d), objective, worst, cost, qmean)``, each
    ``(s, K)`` but the first; column 0 is the current position. The objective
    is the worst score (or the mean radius ratio with ``mean_q``), ``-inf``
    where the trial is inadmissible; ``cost`` is the change of mesh volume
    by :func:`volume_cost` with ``error``; ``qmean`` is the star's mean radius ratio (with ``mean_q``
    or ``line_q``; ``line_q`` computes it for the current position and the
    line-search trials only, ``-inf`` at the probes), else ``None``. ``flat``
    (a :class:`.surface.Frames`): those boundary vertices search within their
    frames, and only crease vertices are projected (back onto the crease).
    """
    x = points[verts]
    s, d = x.shape
    bnd = boundary[verts]
    fl = np.zeros(s, dtype=bool) if flat is None else flat.mask[verts]
    normal = np.zeros_like(x)
    U = np.broadcast_to(np.eye(d), (s, d, d)).copy()
    if bnd.any():
        normal[bnd] = constraints.unit_gradient(domain, x[bnd])
        U[bnd, : d - 1] = constraints.tangent_frames(normal[bnd])
        U[bnd, d - 1] = 0.0
    if fl.any():
        U[fl] = flat.frames[verts[fl]]
    bnd_proj = bnd & ~fl
    step = (PROBE * h)[:, None, None]
    # Forward differences: central ones cost d more trials for no gain (measured).
    sides = [x[:, None], x[:, None] + step * U]
    probes = np.concatenate(sides, axis=1)
    probes = on_surface(domain, probes, bnd_proj, normal)
    _on_crease(probes, x, verts, flat, h)
    hard, soft, vol, qm = star_values(
        points, cells, stars, verts, probes, ratio, mean_q=mean_q, volume=bnd
    )
    smooth = qm if mean_q else soft
    grad = (smooth[:, 1:] - smooth[:, :1]) / (PROBE * h)[:, None]
    g = np.einsum("sj,sjd->sd", grad, U)
    gn = np.sqrt((g**2).sum(axis=1))
    g = g / np.where(gn > 0, gn, 1.0)[:, None]
    alphas = (
        np.asarray(MEAN_ALPHAS if mean_q else ALPHAS)[None, :, None] * h[:, None, None]
    )
    line = on_surface(domain, x[:, None] + alphas * g[:, None], bnd_proj, normal)
    _on_crease(line, x, verts, flat, h)
    if line_q and not mean_q:  # the current position joins the line: its mean is needed
        line = np.concatenate([x[:, None], line], axis=1)
    lhard, _, lvol, lqm = star_values(
        points, cells, stars, verts, line, ratio, mean_q=mean_q or line_q, volume=bnd
    )
    if line_q and not mean_q:
        qm = np.full(hard.shape, -np.inf)
        qm[:, 0] = lqm[:, 0]
        lhard, lvol, lqm = lhard[:, 1:], lvol[:, 1:], lqm[:, 1:]
    pos = np.concatenate([probes, line[:, -len(alphas[0]):]], axis=1)
    worst = np.concatenate([hard, lhard], axis=1)
    ok = np.concatenate(
        [np.ones((s, 1), bool), admissible(domain, pos[:, 1:], bnd, normal, h, fl)], 1
    )
    qmean = np.concatenate([qm, lqm], axis=1) if (mean_q or line_q) else None
    value = qmean if mean_q else worst
    cost = volume_cost(np.concatenate([vol, lvol], axis=1) - vol[:, :1], error)
    return pos, np.where(ok, value, -np.inf), worst, np.where(bnd[:, None], cost, 0.0), qmean


def _on_crease(trials, x, verts, flat, h):
    """Put the trials ``(s, K, d)`` of crease vertices back on the crease, in place.

    A trial the Newton projection onto both operand surfaces cannot bring
    back stays at the current position ``x (s, d)``.
    """
    if flat is None or flat.crease is None:
        return
    cr = flat.crease[verts]
    if cr.any():
        t = trials[cr]
        y, ok = creases.onto(t.reshape(-1, t.shape[-1]), flat.parts, 1e-9 * float(h[cr].min()))
        ok = ok.reshape(t.shape[:2])
        trials[cr] = np.where(ok[..., None], y.reshape(t.shape), x[cr][:, None])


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


def _sweep(points, cells, verts, rng, step):
    """Run ``step(p, stars, sel) -> (positions, accepted, cost)`` over independent sets."""
    p = np.array(points, dtype=np.float64, copy=True)
    stars = Stars(cells, len(p))
    moved, spent = [], 0.0
    todo = np.unique(np.asarray(verts, dtype=np.int64))
    while len(todo):
        sel = independent(todo, stars, cells, rng)
        if len(sel) == 0:
            break
        pos, ok, cost = step(p, stars, sel, spent)
        p[sel[ok]] = pos[ok]
        moved.append(sel[ok])
        spent += float(cost[ok].sum())
        todo = np.setdiff1d(todo, sel, assume_unique=True)
    return p, np.concatenate(moved) if moved else np.zeros(0, np.int64), spent


def _kindest(score, cost, qm, col, target):
    """Per vertex, of the trials that score at least ``min(chosen, target)`` at no more
    cost than the chosen one, the one with the best star mean radius ratio ``(s,)``.

    Raising the worst cell far above the target for its own sake costs the mean
    quality around it (0.006 in 4-D, measured); the chosen column stays when
    no line trial qualifies.
    """
    rows = np.arange(len(score))
    enough = np.minimum(score[rows, col], target)[:, None]
    good = (score >= enough) & (cost <= cost[rows, col][:, None]) & np.isfinite(qm)
    pick = np.where(good, qm, -np.inf)
    alt = pick.argmax(axis=1)
    return np.where(pick[rows, alt] > pick[rows, col], alt, col)


def improve(
    points, cells, verts, *, boundary, domain, size, ratio, rng, error=0.0, budget=0.0,
    target=None, flat=None,
):
    """Move ``verts`` so that the worst score around each one rises.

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
    error : float
        Estimated volume error of the mesh, ``V_mesh - V_exact`` (``0``:
        exact, so that every change counts; ``±inf``: only its sign known).
    budget : float
        How much the volume error may grow; moves that shrink it are free
        (until they would overshoot, see :func:`volume_cost`).
    target : float, optional
        Score that is enough: of the trials reaching ``min(best, target)``
        the one with the best mean radius ratio of the star is taken.
    flat : Frames, optional
        Boundary vertices that move only within given directions, flat faces
        or a CSG crease (:class:`.surface.Frames`; they may be in ``verts``).

    Returns
    -------
    points : (n, d) float
        A new array.
    moved : (k,) int
        The vertices that moved.
    spent : float
        Growth of the volume error (negative if it shrank).
    """
    d = points.shape[1]

    def step(p, stars, sel, spent):
        h = size(p[sel])
        pos, score, _, cost, qm = _search(
            p, cells, stars, sel, boundary, domain, h, ratio, spent_error(error, spent), mean_q=False,
            line_q=target is not None, flat=flat,
        )
        col, ok = _choose(score, cost, budget - spent, VOLUME_TOL * h**d)
        rows = np.arange(len(sel))
        if target is not None:
            col = _kindest(score, cost, qm, col, target)
        return pos[rows, col], ok, cost[rows, col]

    return _sweep(points, cells, verts, rng, step)


def polished(
    points, cells, verts, *, boundary, domain, size, ratio, floor, rng, error=0.0, flat=None
):
    """Move ``verts`` to raise the mean radius ratio of their stars.

    A move is taken only if no cell around the vertex drops below
    ``min(the star's worst score, floor)``, the volume error does not grow
    and no cell's centroid leaves the domain.
    Parameters and returns as :func:`improve` (``spent <= 0``).
    """
    d = points.shape[1]

    def step(p, stars, sel, spent):
        h = size(p[sel])
        pos, qm, worst, cost, _ = _search(
            p, cells, stars, sel, boundary, domain, h, ratio, spent_error(error, spent), mean_q=True,
            flat=flat,
        )
        ok = (worst >= np.minimum(worst[:, :1], floor)) & (
            cost <= VOLUME_TOL * h[:, None] ** d
        )
        qm = np.where(ok, qm, -np.inf)
        col = qm.argmax(axis=1)
        rows = np.arange(len(sel))
        new = pos[rows, col]
        better = (qm[rows, col] > qm[:, 0] + Q_GAIN) & _inside(p, cells, stars, sel, new, domain)
        return new, better, cost[rows, col]

    return _sweep(points, cells, verts, rng, step)


def _inside(p, cells, stars, sel, new, domain):
    """``(s,) bool``: moving ``sel`` to ``new (s, d)`` puts no centroid of their stars'
    cells outside the domain that was inside (a boundary vertex slid along a concave
    surface can tip a cell across it)."""
    owner, cell, slot = stars.gather(sel)
    x = p[cells[cell]]
    was = domain.distance(x.mean(axis=1)) < 0
    x[np.arange(len(cell)), slot] = new[owner]
    out = np.ones(len(sel), dtype=bool)
    out[owner[was & (domain.distance(x.mean(axis=1)) >= 0)]] = False
    return out
