"""Crease points of a 3-D implicit surface chained into polylines, and the corners where
chains meet (:func:`chained`; the points come from :mod:`.implicit_features`)."""

import numpy as np

from .points import kd_tree

LINK = 1.0  # times h: consecutive crease points of a chain are at most this far apart
AHEAD = 0.8  # the step to the next point is within acos(0.8) ≈ 37° of the crease's direction
ABSORB = 0.1  # times h: points this close to a chain's step are on it
MEET = 0.8  # times h: chain ends this close are looked at together
SAME_SHEET = np.radians(10.0)  # normals closer than this are one sheet
FOLLOW = np.radians(25.0)  # consecutive points of a chain: their sheets' normals turn less
ATTACH = 0.35  # times h: a chain end this close to its corner is replaced by it
REACH = 1.2  # times h: a chain end this close to a corner, heading to it, is joined to it
TOWARDS = 0.6  # heading to it: within acos(0.6) ≈ 53° of the chain's last h


def _same(a, b):
    """Whether the sheet normals ``a (2, 3)`` and ``b (2, 3)`` are of the same two sheets."""
    c = a @ b.T
    return max(min(c[0, 0], c[1, 1]), min(c[0, 1], c[1, 0])) > np.cos(FOLLOW)


def _walk(p, t, n, near, used, start, direction, h):
    """Indices stepped to from ``start`` along ``direction`` (marked in ``used``): each
    step goes to the nearest point ahead whose crease runs the same way between the same
    two sheets (normals ``n (m, 2, 3)``), so a walk stops where a third sheet comes in."""
    path, cur, ahead = [], start, direction
    while True:
        best, best_r = -1, np.inf
        for j in near[cur]:
            if used[j]:
                continue
            v = p[j] - p[cur]
            r = float(np.linalg.norm(v))
            if (0 < r < best_r and v @ ahead > AHEAD * r and abs(t[j] @ ahead) > AHEAD
                    and _same(n[cur], n[j])):
                best, best_r = j, r
        if best < 0:
            return path
        v = p[best] - p[cur]
        for j in near[cur]:  # points beside this step are on it
            if not used[j]:
                w = p[j] - p[cur]
                s = np.clip(w @ v / (v @ v), 0.0, 1.0)
                if np.linalg.norm(w - s * v) < ABSORB * h:
                    used[j] = True
        used[best] = True
        path.append(best)
        ahead = t[best] * np.sign(t[best] @ v) if t[best] @ v != 0 else v / best_r
        cur = best


def _chains(p, t, n, h):
    """Chains of indices into ``p (m, 3)`` (tangents ``t (m, 3)``, sheet normals
    ``n (m, 2, 3)``): ``[(indices, closed)]``."""
    tree = kd_tree(p)
    near = tree.query_ball_point(p, LINK * h)
    used = np.zeros(len(p), dtype=bool)
    out = []
    for s in range(len(p)):
        if used[s]:
            continue
        used[s] = True
        forward = _walk(p, t, n, near, used, s, t[s], h)
        backward = _walk(p, t, n, near, used, s, -t[s], h)
        chain = backward[::-1] + [s] + forward
        if len(chain) < 2:
            continue
        gap = np.linalg.norm(p[chain[0]] - p[chain[-1]])
        length = np.linalg.norm(np.diff(p[chain], axis=0), axis=1).sum()
        out.append((chain, length > 3 * LINK * h and gap < LINK * h))
    return out


def _back(line, e, h):
    """The point of ``line`` (a list of ``(3,)``) about h back from its end ``e`` (0 or -1)."""
    order = line if e == 0 else line[::-1]
    for x in order[1:]:
        if np.linalg.norm(x - order[0]) >= h:
            return x
    return order[-1]


def _sheets(normals, points):
    """Distinct sheets among ``normals (k, 3)`` with points on them: ``(normals, points)``."""
    out_n, out_y = [], []
    for n, y in zip(normals, points):
        for i, m in enumerate(out_n):
            if n @ m > np.cos(SAME_SHEET):
                out_y[i].append(y)
                break
        else:
            out_n.append(n)
            out_y.append([y])
    return np.array(out_n), [np.mean(y, axis=0) for y in out_y]


def _components(x, radius):
    """Labels ``(n,)`` of the groups of ``x (n, d)`` linked by distances below ``radius``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pairs = kd_tree(x).query_pairs(radius, output_type="ndarray").reshape(-1, 2)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(x), len(x)))
    return connected_components(graph, directed=False)[1]


def chained(geometry, c, y, normals, h):
    """Crease points ``c (m, 3)`` with probe points ``y`` and normals ``(m, 2, 3)`` as
    polylines, and the corners where three or more sheets meet at chain ends.

    Returns
    -------
    corners : (k, 3) float
    curves : list of (m_i, 3) float
        Polylines; a closed one ends with its first point.
    """
    from .implicit_features import CORNER_PROBES, meet, newton, polished, refined

    if len(c) < 2:
        return np.empty((0, 3)), []
    t = np.cross(normals[:, 0], normals[:, 1])
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    chains = [[list(ch), closed] for ch, closed in _chains(c, t, normals, h)]
    pts = [[c[i] for i in ch] for ch, _ in chains]
    ends = [(k, e) for k, (ch, closed) in enumerate(chains) if not closed for e in (0, -1)]
    corners = []
    if ends:
        where = np.array([c[chains[k][0][e]] for k, e in ends])
        labels = _components(where, MEET * h)
        for label in np.unique(labels):
            group = [ends[i] for i in np.flatnonzero(labels == label)]
            idx = [chains[k][0][e] for k, e in group]
            n, ys = _sheets(normals[idx].reshape(-1, 3), y[idx].reshape(-1, 3))
            if len(n) >= 3:
                x0 = c[idx].mean(axis=0)
                ys = np.array(ys)[None]
                first = meet(n[None], ys, x0[None])  # the planes at the chain ends
                x, probes, _, ok = refined(geometry, first, ys, h, CORNER_PROBES)
                x = newton(geometry, polished(geometry, x, probes, h) if ok[0] else x)[0]
                # Where a probe left its sheet (a sheet too narrow to probe, or one that turns
                # within the probes, as where a crease runs into a cusp) a chain must reach it.
                seen = np.linalg.norm(c[idx] - x, axis=1).min() < ATTACH * h
                if not (ok[0] or seen) or np.linalg.norm(x - x0) > MEET * h:
                    continue
                corners.append(x)
            elif len(n) == 2 and len(group) == 2:  # one crease, two pieces: join them
                (k1, e1), (k2, e2) = group
                if k1 == k2:
                    chains[k1][1] = len(pts[k1]) > 3
                    continue
                a = pts[k1] if e1 == -1 else pts[k1][::-1]
                b = pts[k2] if e2 == 0 else pts[k2][::-1]
                pts[k1], pts[k2] = a + b, []
    for x in corners:  # each open chain end near a corner, ahead of it, ends there
        for k, (_, closed) in enumerate(chains):
            line = pts[k]
            if closed or len(line) < 2:
                continue
            for e in (0, -1):
                v, ahead = x - line[e], line[e] - _back(line, e, h)
                r = np.linalg.norm(v)
                if r < ATTACH * h and len(line) > 2:
                    line[e] = x
                elif r < REACH * h and v @ ahead > TOWARDS * r * np.linalg.norm(ahead):
                    line.insert(len(line) if e else 0, x)
    curves = []
    for (_, closed), line in zip(chains, pts):
        if len(line) < 2:
            continue
        line = np.array(line)
        if closed:
            line = np.vstack([line, line[:1]])
        if np.linalg.norm(np.diff(line, axis=0), axis=1).sum() >= 0.3 * h:
            curves.append(line)
    return np.array(corners).reshape(-1, 3), curves
