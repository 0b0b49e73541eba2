"""Sampling of the crease where the surfaces of two CSG operands cross.

Where ``a & b``, ``a | b`` or ``a - b`` cut one surface with the other, the
boundary has a sharp crease of dimension d - 2 that neither operand knows
about: the rims of a cylinder made from an infinite cylinder and a slab, or
in 4-D the 2-sphere rims of a space-time cylinder (a 3-D ball times an
interval). :func:`crease_points` finds it by Newton projection of grid points
onto both zero sets, thins the result to a spacing of about ``h`` and evens
it out by repulsion within the crease, so that the mesh can keep it sharp
with these points fixed.
"""

import numpy as np

from .features import _h_values
from .points import kd_tree, spaced

CREASE_COS = np.cos(np.radians(20.0))  # surfaces meeting at less than 20° have no crease
NEWTON_STEPS = 10
THIN = 0.8  # greedy thinning radius, times h
RELAX_STEPS = 30
L0 = 1.2  # repulsion rest length, times h (as DistMesh's stretched bars)
RELAX_STEP = 0.2


def _grid(bbox, h):
    """A Cartesian grid of spacing ``h`` over ``bbox``, ``(k, d)``."""
    axes = [np.arange(lo, hi + h, h) for lo, hi in bbox.T]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, bbox.shape[1])


def _near_both(bbox, h, parts):
    """Grid points of spacing ``h`` within ``h`` of both zero sets, one slab at a time.

    The whole grid has about as many points as the starting lattice; the
    slabs (one first-axis value each) keep the memory at one slab's worth.
    """
    first = np.arange(bbox[0, 0], bbox[1, 0] + h, h)
    rest = _grid(bbox[:, 1:], h)
    out = []
    for x0 in first:
        g = np.hstack([np.full((len(rest), 1), x0), rest])
        da, db, _, _ = parts(g)
        out.append(g[(np.abs(da) < h) & (np.abs(db) < h)])
    return np.vstack(out)


def nearest_parts(nodes):
    """One ``crease_parts`` for the creases ``nodes`` (:meth:`Geometry.crease_nodes`): at each
    point, the parts of the crease it is nearest to (the smallest larger residual; the
    first on a tie); None without creases."""
    if len(nodes) <= 1:
        return nodes[0] if nodes else None

    def parts(x):
        best = None
        for node in nodes:
            got = node(x)
            r = np.maximum(np.abs(got[0]), np.abs(got[1]))
            if best is None:
                best, res = [np.array(v, dtype=np.float64) for v in got], r
                continue
            take = r < res
            res = np.where(take, r, res)
            for k in range(4):
                best[k][take] = got[k][take]
        return tuple(best)

    return parts


def onto(x, parts, tol):
    """Newton-project ``x (k, d)`` onto ``{da = 0, db = 0}``; returns points and a converged mask."""
    x, ok, _, _ = _newton(x, parts, tol)
    return x, ok


def _newton(x, parts, tol):
    """:func:`onto`, and the operand gradients ``ga, gb (k, d)`` of the crease at the points.

    On the crease an operand may itself have an edge (a box's edge lying in a
    face of the other operand of a union: the re-entrant 2-face of a 4-D
    L-block), where its gradient is that of either face and may equal the
    other operand's. A point already on both zero sets is not failed for such
    a singular Jacobian, and where the gradients at the point are singular
    those of its last Newton step stand for the crease's: they are the ones
    returned and the ones that say whether the surfaces cross at more than 20°.
    """
    x = np.array(x, dtype=np.float64)
    ok = np.ones(len(x), dtype=bool)
    last_a = last_b = None
    for _ in range(NEWTON_STEPS + 1):
        da, db, ga, gb = parts(x)
        J = np.stack([ga, gb], axis=1)  # (k, 2, d)
        G = np.einsum("kid,kjd->kij", J, J)
        det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] ** 2
        regular = det > 1e-12
        if last_a is None:
            last_a, last_b = ga.copy(), gb.copy()
        last_a[regular], last_b[regular] = ga[regular], gb[regular]
        ok &= regular | ((np.abs(da) <= tol) & (np.abs(db) <= tol))
        if _ == NEWTON_STEPS:
            break
        step = ok & regular
        safe = np.where(step, det, 1.0)
        # (J J^T)^-1 r by Cramer's rule, then x -= J^T of it
        u = (G[:, 1, 1] * da - G[:, 0, 1] * db) / safe
        v = (G[:, 0, 0] * db - G[:, 0, 1] * da) / safe
        x[step] -= (u[:, None] * ga + v[:, None] * gb)[step]
    ok &= (np.abs(da) <= tol) & (np.abs(db) <= tol)
    na, nb = np.linalg.norm(last_a, axis=1), np.linalg.norm(last_b, axis=1)
    cos = np.abs((last_a * last_b).sum(axis=1)) / np.maximum(na * nb, 1e-300)
    return x, ok & (cos < CREASE_COS), last_a, last_b


def _relaxed(x, ga, gb, parts, size, tol):
    """Repulsion steps within the crease: neighbours closer than ``L0 · h`` push apart.
    ``ga, gb`` are the operand gradients at ``x`` (see :func:`_newton`); returns them too."""
    for _ in range(RELAX_STEPS):
        hx = size(x)
        pairs = kd_tree(x).query_pairs(L0 * float(hx.max()), output_type="ndarray")
        if len(pairs) == 0:
            break
        i, j = pairs.T
        vec = x[i] - x[j]
        L = np.sqrt((vec**2).sum(axis=1))
        F = np.maximum(L0 * 0.5 * (hx[i] + hx[j]) - L, 0.0) / np.maximum(L, 1e-300)
        force = np.zeros_like(x)
        np.add.at(force, i, F[:, None] * vec)
        np.add.at(force, j, -F[:, None] * vec)
        q, _ = np.linalg.qr(np.stack([ga, gb], axis=2))  # (k, d, 2): the normal plane
        force -= np.einsum("kdi,ki->kd", q, np.einsum("kdi,kd->ki", q, force))
        new, ok, na, nb = _newton(x + RELAX_STEP * force, parts, tol)
        x = np.where(ok[:, None], new, x)
        ga, gb = np.where(ok[:, None], na, ga), np.where(ok[:, None], nb, gb)
    return x, ga, gb


def crease_points(bbox, parts, h, keep_away=None, gradients=False):
    """Points along the crease ``{da = 0, db = 0}`` at spacing about ``h``.

    Parameters
    ----------
    bbox : (2, d) float
        Box to search.
    parts : callable
        ``parts(x (k, d)) -> (da, db, ga, gb)``: the two operand distances
        ``(k,)`` whose zero sets cross, and their gradients ``(k, d)``.
    h : float or callable
        Target spacing, or ``h(points) -> (k,)``.
    keep_away : (m, d) float, optional
        Points already fixed (corners, sampled edges): crease points closer
        than ``THIN · h`` to them are dropped.
    gradients : bool or "dropped"
        Return the operand gradients ``ga, gb (k, d)`` of the points too:
        those of the Newton steps that put them on the crease (see
        :func:`_newton`), which span its normal plane where ``parts`` at the
        point itself would not. ``"dropped"``: the points ``keep_away`` drops
        stay, and a mask of the kept ones and the index of every point's
        nearest ``keep_away`` row follow.

    Returns
    -------
    (k, d) float, ``(points, ga, gb)`` with ``gradients``, or ``(points, ga, gb,
    kept (k,) bool, nearest (k,) int)`` with ``"dropped"``
        Empty if the surfaces do not cross (or only touch).
    """
    bbox = np.asarray(bbox, dtype=np.float64)
    size = (lambda x: _h_values(h, x)) if callable(h) else (lambda x: np.full(len(x), float(h)))
    h_ref = float(size(_grid(bbox, float(np.ptp(bbox, axis=0).max()) / 8)).min())
    tol = 1e-10 * float(np.ptp(bbox, axis=0).max())
    x, ok, ga, gb = _newton(_near_both(bbox, h_ref, parts), parts, tol)
    keep = ok & (x >= bbox[0] - h_ref).all(axis=1) & (x <= bbox[1] + h_ref).all(axis=1)
    x, ga, gb = x[keep], ga[keep], gb[keep]
    if len(x) == 0:
        if gradients == "dropped":
            return x, ga, gb, np.zeros(0, dtype=bool), np.zeros(0, dtype=np.int64)
        return (x, ga, gb) if gradients else x
    order = np.lexsort(x.T[::-1])  # a fixed order for the greedy thinning
    x, ga, gb = x[order], ga[order], gb[order]
    kept = spaced(x, THIN * size(x))
    x, ga, gb = _relaxed(x[kept], ga[kept], gb[kept], parts, size, tol)
    if keep_away is not None and len(keep_away):
        gap, nearest = kd_tree(keep_away).query(x)
        far = gap >= THIN * size(x)
        if gradients == "dropped":
            return x, ga, gb, far, nearest
        x, ga, gb = x[far], ga[far], gb[far]
    elif gradients == "dropped":
        return x, ga, gb, np.ones(len(x), dtype=bool), np.zeros(len(x), dtype=np.int64)
    return (x, ga, gb) if gradients else x
