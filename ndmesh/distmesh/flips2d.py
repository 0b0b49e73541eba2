"""2-D Delaunay by edge flips: Lawson flips and the repair of moved points.

Plain functions on ``points (n, 2) float`` and positively oriented
``cells (m, 3) int``. Each round flips an independent set of edges (no two
flips share a triangle); boundary edges never flip. :func:`retriangulated`
turns the last triangulation of points that have moved into the one a fresh
restricted Delaunay (:mod:`ndmesh.distmesh.delaunay`) would give, much more cheaply.
"""

import numpy as np

from ..simplices import boundary_facets

FLIP_ROUNDS = 30  # cap on rounds of independent flips
REPAIR_ROUNDS = 12  # cap on rounds of the inversion repair in retriangulated
# An interior vertex facing a boundary edge with an angle above GAP_ANGLE
# (degrees) is a point on its way into a gap of the boundary sampling.
GAP_ANGLE = 120.0


def _area2(points, a, b, c):
    pa, pb, pc = points[a], points[b], points[c]
    return (pb[:, 0] - pa[:, 0]) * (pc[:, 1] - pa[:, 1]) - (pb[:, 1] - pa[:, 1]) * (pc[:, 0] - pa[:, 0])


def _incircle(a, b, c, p):
    """Positive where ``p`` lies inside the circumcircle of the positive ``a, b, c``."""
    A, B, C = a - p, b - p, c - p
    la, lb, lc = A[:, 0] ** 2 + A[:, 1] ** 2, B[:, 0] ** 2 + B[:, 1] ** 2, C[:, 0] ** 2 + C[:, 1] ** 2
    return (
        la * (B[:, 0] * C[:, 1] - B[:, 1] * C[:, 0])
        - lb * (A[:, 0] * C[:, 1] - A[:, 1] * C[:, 0])
        + lc * (A[:, 0] * B[:, 1] - A[:, 1] * B[:, 0])
    )


def _neighbors(t, n):
    """Neighbour across the edge opposite each vertex of ``t (m, 3)``; -1 on the boundary.

    :func:`ndmesh.simplices.cell_neighbors` for triangles, where an edge has at
    most two cells: 1-D edge keys and an unstable (still deterministic) sort.
    """
    a, b = t[:, [1, 2, 0]].ravel(), t[:, [2, 0, 1]].ravel()  # edge i is (t[i+1], t[i+2])
    key = np.minimum(a, b).astype(np.int64) * n + np.maximum(a, b)
    order = np.argsort(key)
    k = key[order]
    pair = k[1:] == k[:-1]
    x, y = order[:-1][pair], order[1:][pair]
    nbr = np.full(len(key), -1, dtype=np.int64)
    nbr[x], nbr[y] = y // 3, x // 3
    return nbr.reshape(-1, 3)


def _boundary(t, nbr):
    """Boundary edges ``(b, 2)`` (outward, as :func:`boundary_facets`) and their cells ``(b,)``."""
    c, i = np.nonzero(nbr < 0)
    return np.stack([t[c, (i + 1) % 3], t[c, (i + 2) % 3]], axis=1), c


def flipped(points, cells, *, active=None, tol=1e-10):
    """Lawson flips of the interior edges until every one is locally Delaunay.

    Each round flips an independent set (no two flips share a triangle) of the
    edges whose opposite vertex lies inside the neighbour's circumcircle by
    more than ``tol`` (relative to ``h^4``), largest violation first; a flip
    happens only if both new triangles are positive. Boundary edges stay.
    With ``active (m,) bool`` only edges between active cells are considered
    (the cells around moved vertices), which is much cheaper.

    Returns
    -------
    (m, 3) int
        New cells (the input is not changed) and the number of flips.
    """
    t = np.array(cells, dtype=np.int64, copy=True)
    sub = np.arange(len(t)) if active is None else np.flatnonzero(active)
    total = 0
    if len(sub) == 0:
        return t, 0
    e = t[sub, :2]
    h2 = float(((points[e[:, 0]] - points[e[:, 1]]) ** 2).sum(axis=1).mean())
    for _ in range(FLIP_ROUNDS):
        ts = t[sub]
        m = len(ts)
        nbr = _neighbors(ts, len(points))
        c, i = np.nonzero(nbr > np.arange(m)[:, None])  # each interior edge once
        n = nbr[c, i]
        a, u, v = ts[c, i], ts[c, (i + 1) % 3], ts[c, (i + 2) % 3]
        b = ts[n, 0] + ts[n, 1] + ts[n, 2] - u - v
        viol = _incircle(points[a], points[u], points[v], points[b]) / h2**2
        ok = viol > tol
        ok[ok] = (_area2(points, a[ok], u[ok], b[ok]) > 0) & (_area2(points, a[ok], b[ok], v[ok]) > 0)
        if not ok.any():
            break
        c, n, a, u, v, b, viol = c[ok], n[ok], a[ok], u[ok], v[ok], b[ok], viol[ok]
        rank = np.empty(len(c), dtype=np.int64)
        rank[np.argsort(-viol, kind="stable")] = np.arange(len(c))
        best = np.full(m, len(c), dtype=np.int64)
        np.minimum.at(best, c, rank)
        np.minimum.at(best, n, rank)
        go = (best[c] == rank) & (best[n] == rank)
        t[sub[c[go]]] = np.stack([a[go], u[go], b[go]], axis=1)
        t[sub[n[go]]] = np.stack([a[go], b[go], v[go]], axis=1)
        total += int(go.sum())
        sub = np.flatnonzero(around(t, np.concatenate([a[go], b[go]]), len(points)))
    return t, total


def around(t, verts, n):
    """Cells with a vertex in the closed one-ring of ``verts``."""
    near = np.zeros(n, dtype=bool)
    near[verts] = True
    near[t[near[t].any(axis=1)]] = True
    return near[t].any(axis=1)


def _untangled(points, cells, bad):
    """Flip an edge of each inverted cell where both new cells are positive, or None.

    A vertex that moved across an edge into the neighbouring cell inverts its
    own cell; flipping that edge gives two positive cells that tile the same
    quadrilateral. One independent set of such flips; None if there is none.
    """
    t = np.array(cells, copy=True)
    nbr = _neighbors(t, len(points))
    c = np.repeat(np.flatnonzero(bad), 3)
    i = np.tile(np.arange(3), len(c) // 3)
    n = nbr[c, i]
    c, i, n = c[n >= 0], i[n >= 0], n[n >= 0]
    a, u, v = t[c, i], t[c, (i + 1) % 3], t[c, (i + 2) % 3]
    b = t[n, 0] + t[n, 1] + t[n, 2] - u - v
    ok = (_area2(points, a, u, b) > 0) & (_area2(points, a, b, v) > 0)
    if not ok.any():
        return None
    c, n, a, u, v, b = c[ok], n[ok], a[ok], u[ok], v[ok], b[ok]
    rank = np.arange(len(c))
    best = np.full(len(t), len(c), dtype=np.int64)
    np.minimum.at(best, c, rank)
    np.minimum.at(best, n, rank)
    go = (best[c] == rank) & (best[n] == rank)
    t[c[go]] = np.stack([a[go], u[go], b[go]], axis=1)
    t[n[go]] = np.stack([a[go], b[go], v[go]], axis=1)
    return t


def retriangulated(points, cells, distance, geps):
    """Delaunay cells of moved ``points`` from their previous ``cells``, or None.

    The boundary follows the points, as a fresh restricted Delaunay would:
    a cell an interior vertex has popped through (inverted, owning a boundary
    edge) is dropped, the vertex joining the boundary, and so is a cell whose
    centroid is not inside by more than ``geps``; a boundary vertex
    pushed inside the chord of its two boundary neighbours gets the notch
    closed by a cell, if that cell's centroid is inside by more than ``geps``.
    A vertex that moved into a neighbouring cell is repaired by one flip
    (:func:`_untangled`); :func:`flipped` restores the Delaunay property.
    Returns None when an inversion is left that neither repair removes: the
    caller must triangulate from scratch.
    """
    t = np.asarray(cells)
    n = len(points)
    f, own = _boundary(t, _neighbors(t, n))
    on = np.bincount(f.ravel(), minlength=n)
    for _ in range(REPAIR_ROUNDS):
        bad = _area2(points, t[:, 0], t[:, 1], t[:, 2]) <= 0
        if not bad.any():
            break
        apex = t[own].sum(axis=1) - f.sum(axis=1)
        pop = np.zeros(len(t), dtype=bool)
        pop[own[bad[own] & (on[apex] == 0)]] = True
        pop &= np.bincount(own, minlength=len(t)) == 1
        if pop.any():
            t = t[~pop]
        else:
            t = _untangled(points, t, bad)
            if t is None:
                return None
        f, own = _boundary(t, _neighbors(t, n))
        on = np.bincount(f.ravel(), minlength=n)
    else:
        return None
    out = distance((points[t[:, 0]] + points[t[:, 1]] + points[t[:, 2]]) / 3) >= -geps
    if out.any():  # cells left outside by a concave boundary, as Qhull's filter
        t = t[~out]
        f, own = _boundary(t, _neighbors(t, n))
        on = np.bincount(f.ravel(), minlength=n)
    simple = on[f[:, 0]] == 2  # boundary vertices on exactly two boundary edges
    prv = np.full(n, -1)
    nxt = np.full(n, -1)
    prv[f[:, 1]], nxt[f[:, 0]] = f[:, 0], f[:, 1]
    b2 = f[simple, 0]
    b1, b3 = prv[b2], nxt[b2]
    dent = (_area2(points, b1, b2, b3) < 0) & (b1 != b3)
    b1, b2, b3 = b1[dent], b2[dent], b3[dent]
    inside = distance((points[b1] + points[b2] + points[b3]) / 3) < -geps
    b1, b2, b3 = b1[inside], b2[inside], b3[inside]
    cap = np.zeros(n, dtype=bool)
    cap[b2] = True
    keep = ~(cap[b3] & (b3 < b2)) & ~(cap[b1] & (b1 < b2))  # no two caps share an edge
    caps = np.stack([b1[keep], b3[keep], b2[keep]], axis=1)
    return flipped(points, np.vstack([t, caps]))[0]


def gap_apexes(points, cells, *, angle=GAP_ANGLE):
    """Interior vertices that see a boundary edge under more than ``angle`` degrees.

    Such a vertex sits in a gap of the boundary sampling and will end on the
    boundary; projecting it there at once saves the loop the slow approach.

    Returns
    -------
    (n,) bool
    """
    f, own = boundary_facets(cells, with_cells=True)
    apex = cells[own].sum(axis=1) - f.sum(axis=1)
    u, v = points[f[:, 0]] - points[apex], points[f[:, 1]] - points[apex]
    cos = (u * v).sum(axis=1) / np.sqrt((u * u).sum(axis=1) * (v * v).sum(axis=1))
    on = np.zeros(len(points), dtype=bool)
    on[f] = True
    hit = apex[(cos < np.cos(np.radians(angle))) & ~on[apex]]
    mask = np.zeros(len(points), dtype=bool)
    mask[hit] = True
    return mask
