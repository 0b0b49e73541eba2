"""Local reconnection in any dimension: bistellar flips and face removal.

Two families of moves, each taken only where it helps: by default where it
raises the worst score of the cells it replaces (:func:`worst_judge`), or,
for polishing, where it raises the mean radius ratio without pushing a cell
below the target (:func:`mean_judge`):

* **Bistellar flips.** A k-face ``σ`` (``k + 1`` vertices) whose star is
  ``σ * ∂τ`` for a simplex ``τ`` of ``d - k + 1`` vertices is replaced by
  ``∂σ * τ``. In 3-D these are the 2-3 (k = 2) and 3-2 (k = 1) flips; in 4-D
  the 2-4, 3-3 and 4-2 flips.
* **Face removal.** A (d-2)-face ``σ`` whose link is a cycle of ``m >= 4``
  vertices is replaced by ``∂σ * D`` for the best triangulation ``D`` of the
  link polygon (3-D: Shewchuk's edge removal, e.g. the 4-4 flip).

Both keep the boundary of the replaced region, so the new cells are a valid
triangulation of it exactly when their total absolute volume equals the old
one (a signed-volume identity); that is the validity test used here.
"""

import itertools
from functools import cache

import numpy as np

from ... import quality
from ...simplices import row_groups, signed_volumes
from .stars import GAIN, Stars, simplex_scores

VOLUME_RTOL = 1e-9  # |Σ|V_new| - Σ V_old| <= VOLUME_RTOL · Σ V_old: a valid replacement


def _grouped_faces(cells, region, size):
    """Faces with ``size`` vertices of ``cells[region]`` grouped by vertex set.

    Returns ``(faces (g, size), owner (f,), start (g,), count (g,))`` where the
    cells ``owner[start[i] : start[i] + count[i]]`` all contain ``faces[i]``.
    """
    k = cells.shape[1]
    combos = np.array(list(itertools.combinations(range(k), size)))
    rows = cells[region][:, combos].reshape(-1, size)
    order, new = row_groups(rows)
    owner = np.repeat(region, len(combos))[order]
    start = np.flatnonzero(new)
    count = np.diff(np.r_[start, len(rows)])
    return np.sort(rows[order[start]], axis=1), owner, start, count


def _stars_of(faces, owner, start, count, want, bad):
    """Faces with exactly ``want`` cells that touch a bad cell: ``(σ (N, s), star (N, want))``."""
    pick = np.flatnonzero(count == want)
    star = owner[start[pick][:, None] + np.arange(want)]
    keep = bad[star].any(axis=1)
    return faces[pick[keep]], star[keep]


def _others(cells, star, sigma):
    """Vertices of each star cell not in ``σ``: ``(N, c, d + 1 - |σ|)``."""
    X = cells[star]  # (N, c, d + 1)
    inside = (X[..., None] == sigma[:, None, None, :]).any(axis=3)
    N, c, k = X.shape
    return X[~inside].reshape(N, c, k - sigma.shape[1])


def _oriented(points, new):
    """Cells ``new (..., d + 1)`` reordered to positive volume, and their |volumes|."""
    flat = new.reshape(-1, new.shape[-1]).copy()
    v = signed_volumes(points, flat)
    neg = v < 0
    flat[neg, :2] = flat[neg, 1::-1]
    return flat.reshape(new.shape), np.abs(v).reshape(new.shape[:-1])


def _options(points, cells, star, new):
    """Valid replacements: ``new (N, T, b, d + 1)`` oriented, and a ``(N, T)`` validity mask."""
    old_v = signed_volumes(points, cells[star.ravel()]).reshape(star.shape).sum(axis=1)
    new, vol = _oriented(points, new)
    valid = np.abs(vol.sum(axis=2) - old_v[:, None]) <= VOLUME_RTOL * old_v[:, None]
    return new, valid & (vol > 0).all(axis=2)


def worst_judge(score, ratio):
    """Judge replacements by the rise of the worst score (the sliver objective)."""

    def judge(points, cells, star, new):
        new, valid = _options(points, cells, star, new)
        each = simplex_scores(points[new], ratio)  # (N, T, b)
        value = np.where(valid, each.min(axis=2), -np.inf)
        best = value.argmax(axis=1)
        rows = np.arange(len(star))
        gain = value[rows, best] - score[star].min(axis=1)
        return star, new[rows, best], each[rows, best], gain

    return judge


def mean_judge(score, q, ratio, floor):
    """Judge replacements by the rise of the mesh's mean radius ratio.

    A replacement of ``c`` cells by ``b`` changes ``Σ (q - q̄)`` by its gain;
    it must keep every new cell at or above ``min(the old worst score, floor)``.
    """
    qbar = float(q.mean())

    def judge(points, cells, star, new):
        new, valid = _options(points, cells, star, new)
        d = points.shape[1]
        m = quality.simplex_metrics(
            points[new].reshape(-1, d + 1, d), ("radius_ratio", "min_dihedral_deg", "max_dihedral_deg")
        )
        each = np.minimum(m["min_dihedral_deg"], ratio * (180 - m["max_dihedral_deg"]))
        each, qn = (
            each.reshape(new.shape[:-1]),
            m["radius_ratio"].reshape(new.shape[:-1]),
        )
        valid &= each.min(axis=2) >= np.minimum(score[star].min(axis=1), floor)[:, None]
        value = np.where(valid, (qn - qbar).sum(axis=2), -np.inf)
        best = value.argmax(axis=1)
        rows = np.arange(len(star))
        gain = (value[rows, best] - (q[star] - qbar).sum(axis=1)) * 100  # in % of q
        return star, new[rows, best], each[rows, best], gain

    return judge


def _bistellar(points, cells, region, bad, judge, k):
    """Candidate flips of the k-faces of bad cells."""
    d = points.shape[1]
    faces, owner, start, count = _grouped_faces(cells, region, k + 1)
    sigma, star = _stars_of(faces, owner, start, count, d - k + 1, bad)
    if len(sigma) == 0:
        return None
    rest = np.sort(_others(cells, star, sigma).reshape(len(sigma), -1), axis=1)
    distinct = np.c_[np.ones(len(rest), bool), rest[:, 1:] != rest[:, :-1]]
    ok = distinct.sum(axis=1) == d - k + 1
    sigma, star, rest, distinct = sigma[ok], star[ok], rest[ok], distinct[ok]
    if len(sigma) == 0:
        return None
    tau = rest[distinct].reshape(len(sigma), d - k + 1)
    drop = ~np.eye(k + 1, dtype=bool)
    sub = np.broadcast_to(sigma[:, None, :], (len(sigma), k + 1, k + 1))[:, drop]
    sub = sub.reshape(len(sigma), k + 1, k)
    new = np.concatenate(
        [sub, np.broadcast_to(tau[:, None], (len(sigma), k + 1, d - k + 1))], 2
    )
    return judge(points, cells, star, new[:, None])


@cache
def polygon_triangulations(m):
    """Every triangulation of the convex m-gon ``0..m-1``: ``(T, m - 2, 3) int``."""

    def split(i, j):
        if j - i < 2:
            return [[]]
        return [
            left + [(i, k, j)] + right
            for k in range(i + 1, j)
            for left in split(i, k)
            for right in split(k, j)
        ]

    return np.array(split(0, m - 1), dtype=np.int64).reshape(-1, m - 2, 3)


def _cycles(links):
    """Order link edges ``(N, m, 2)`` into vertex cycles ``(N, m)``; also a validity mask."""
    N, m, _ = links.shape
    cyc = np.empty((N, m), dtype=links.dtype)
    cyc[:, 0], cyc[:, 1] = links[:, 0, 0], links[:, 0, 1]
    ok = np.ones(N, dtype=bool)
    prev = np.zeros(N, dtype=np.int64)
    rows = np.arange(N)
    for step in range(2, m + 1):
        cur = cyc[:, step - 1]
        touch = (links == cur[:, None, None]).any(axis=2)
        touch[rows, prev] = False
        ok &= touch.sum(axis=1) == 1
        e = touch.argmax(axis=1)
        a, b = links[rows, e, 0], links[rows, e, 1]
        nxt = np.where(a == cur, b, a)
        if step < m:
            cyc[:, step] = nxt
        else:
            ok &= nxt == cyc[:, 0]
        prev = e
    s = np.sort(cyc, axis=1)
    ok &= (s[:, 1:] != s[:, :-1]).all(axis=1)
    return cyc, ok


def _face_removal(points, cells, region, bad, judge, m):
    """Candidate removals of (d-2)-faces of bad cells whose link is an m-cycle."""
    d = points.shape[1]
    faces, owner, start, count = _grouped_faces(cells, region, d - 1)
    sigma, star = _stars_of(faces, owner, start, count, m, bad)
    if len(sigma) == 0:
        return None
    cyc, ok = _cycles(_others(cells, star, sigma))
    sigma, star, cyc = sigma[ok], star[ok], cyc[ok]
    if len(sigma) == 0:
        return None
    tri = cyc[:, polygon_triangulations(m)]  # (N, T, m - 2, 3)
    drop = ~np.eye(d - 1, dtype=bool)
    sub = np.broadcast_to(sigma[:, None, :], (len(sigma), d - 1, d - 1))[:, drop]
    sub = sub.reshape(len(sigma), d - 1, d - 2)  # facets of σ
    N, T = tri.shape[:2]
    a = np.broadcast_to(sub[:, None, :, None], (N, T, d - 1, m - 2, d - 2))
    b = np.broadcast_to(tri[:, :, None], (N, T, d - 1, m - 2, 3))
    new = np.concatenate([a, b], axis=4).reshape(N, T, (d - 1) * (m - 2), d + 1)
    return judge(points, cells, star, new)


def _apply(cells, score, candidates):
    """Apply a conflict-free subset of candidate replacements, best gain first.

    Returns ``(cells, score, count)``: kept cells first, then the new ones.
    """
    cand = [c for c in candidates if c is not None]
    flat_old, flat_id, gains, news, new_scores = [], [], [], [], []
    base = 0
    for star, new, each, gain in cand:
        good = np.flatnonzero(gain > GAIN)
        flat_old.append(star[good].ravel())
        flat_id.append(np.repeat(np.arange(len(good)) + base, star.shape[1]))
        gains.append(gain[good])
        news.extend(new[good])
        new_scores.extend(each[good])
        base += len(good)
    if base == 0:
        return cells, score, 0
    flat_old, flat_id, gains = map(np.concatenate, (flat_old, flat_id, gains))
    rank = np.empty(base, dtype=np.int64)
    rank[np.argsort(-gains, kind="stable")] = np.arange(base)
    claim = np.full(len(cells), base, dtype=np.int64)
    np.minimum.at(claim, flat_old, rank[flat_id])
    lost = np.bincount(
        flat_id, weights=claim[flat_old] != rank[flat_id], minlength=base
    )
    won = np.flatnonzero(lost == 0)
    keep = np.ones(len(cells), dtype=bool)
    keep[flat_old[np.isin(flat_id, won)]] = False
    added = np.concatenate([news[i] for i in won])
    added_score = np.concatenate([new_scores[i] for i in won])
    return (
        np.concatenate([cells[keep], added]),
        np.concatenate([score[keep], added_score]),
        len(won),
    )


def flipped(points, cells, score, bad, *, ratio, max_ring, judge=None):
    """One round of quality-improving flips and face removals around ``bad`` cells.

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
        Positively oriented cells.
    score : (m,) float
        Current cell scores (see :func:`.stars.scores`).
    bad : (m,) bool
        Cells to improve; only faces of these are tried.
    ratio : float
    max_ring : int
        The largest link cycle that face removal tries (``Settings.max_ring``).
    judge : callable, optional
        How replacements are valued: :func:`worst_judge` (the default) or
        :func:`mean_judge`.

    Returns
    -------
    cells : (m', d + 1) int
        A new array: the untouched cells in their order, then the new ones.
    score : (m',) float
        Their scores.
    count : int
        Number of moves applied.
    """
    d = points.shape[1]
    if not bad.any():
        return cells, score, 0
    judge = worst_judge(score, ratio) if judge is None else judge
    stars = Stars(cells, len(points))
    region = stars.cells_of(np.unique(cells[bad]))
    cand = [_bistellar(points, cells, region, bad, judge, k) for k in range(1, d)]
    cand += [
        _face_removal(points, cells, region, bad, judge, m)
        for m in range(4, max_ring + 1)
    ]
    return _apply(cells, score, cand)
