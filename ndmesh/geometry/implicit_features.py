"""Sharp features of an implicit surface found from its function alone.

``Implicit(f, bbox, features="auto")`` asks :func:`detected` for them at the
mesh size h. The steps:

1. Samples of the zero set: a grid of spacing h over the box, refined to
   SPACING·h near the zero set and Newton-projected onto it; samples that
   land on a crease itself (where differences mix two sheets' gradients)
   are dropped.
2. Creases: two samples within PAIR·h whose normals turn by more than TURN
   are a first guess; it is moved onto the line where the tangent planes of
   the two sheets cross, each plane taken at a one-sided probe point that
   comes closer (PROBES·h) at every step (:func:`refined`). A point is kept
   where the two one-sided normals still differ by KINK and the second
   difference of the distance at BEND_PROBE·h says the surface bends there,
   and the solid reaches THIN·h in from it (not where a crease runs into a
   cusp, the solid thinner than the mesh can follow).
3. In 2-D the crease points are corners. In 3-D they are chained into
   polylines (:mod:`.implicit_chains`), and where the ends of chains meet
   the sheets of those ends are intersected: three or more make a corner,
   polished to round-off by Newton's method on each sheet's function
   extrapolated from its side (:func:`polished`).
4. Singular points, where ``∇f`` vanishes on the zero set (cusps, a cone's
   apex): samples where ``|∇f|`` is a local minimum well below its
   neighbours' start a Newton iteration on ``∇f = 0``; those that end on the
   zero set with ``|∇f|`` below SINGULAR times its typical value are kept,
   unless another lies within ALONE·h (then they sample a singular curve, a
   cusp edge, which is left to the mesh).

The cost is ``2 d + 1`` function evaluations per grid node of spacing h and
about a hundred per sample near the surface (Newton steps with a differenced
gradient; ``O(area / h²)`` in 3-D), then a few hundred per candidate crease
point (``O(crease length / h)``) and per candidate corner or singular point.
"""

import numpy as np

from ..errors import GeometryError
from .features import _h_values
from .points import kd_tree, spaced

SPACING, BAND = 1 / 3, 1.5  # times h: the samples' grid, and the band of it that is projected
JITTER = np.array([0.1234, 0.2718, 0.3141])  # times h: the grid's offset from the box
NEWTON = 12  # Newton steps onto the zero set
PAIR = 0.7  # times h: samples this close are compared
TURN, KINK, OPPOSITE = np.radians(15.0), np.radians(10.0), np.radians(170.0)
STRAY = np.radians(30.0)  # a probe whose normal turns more from its sheet's is on another sheet
FAR = 20  # times the difference step of ∇f: the nearest probe
PROBES = (0.25, 0.1, 0.04, 0.015, 0.005)  # times h: the one-sided probes, nearer at each step
CORNER_PROBES = (0.2, 0.08, 0.03, 0.01)
BEND_PROBE, BENT = 0.05, 0.1  # as in csg: the second difference at 0.05 h exceeds 0.1 times it
MERGE = 0.2  # times h: crease points closer than this are one
THIN = 0.5  # times h: a crease point's solid reaches this far in along the normals' bisector
ON = 1e-6  # times h: a projected sample is on the zero set
NEAR = 1e-4  # times h: a feature point is on it (the validity gate allows 1e-3)
SINGULAR, HESSIAN_STEP = 1e-3, 1e-5  # |∇f| below 1e-3 of its median; difference step times h
SINGULAR_STEPS = 60
SHARPEN = 3  # rounds of Newton's method at a hundredth of the last difference step
ALONE = 1.5  # times h: a singular point with another this close is on a singular curve


def scale(geometry, h):
    """The detection size: ``h``, or a size function's smallest value on a coarse grid."""
    if not callable(h):
        return float(_h_values(h, geometry.bbox[:1])[0])
    if getattr(h, "h0", None) is not None:
        return float(h.h0)
    lo, hi = geometry.bbox
    grid = np.stack(np.meshgrid(*np.linspace(lo, hi, 5).T, indexing="ij"), -1).reshape(-1, geometry.dim)
    return float(_h_values(h, grid).min())


def newton(geometry, x, steps=NEWTON):
    """``x (n, d)`` moved by Newton steps on ``f`` along ``∇f`` (a zero gradient stays);
    a point whose step falls to round-off of the box (1e-13 of its diagonal) stops."""
    x = np.array(x, dtype=np.float64)
    active = np.arange(len(x))
    for _ in range(steps):
        if len(active) == 0:
            break
        f, g = geometry._f_and_grad(x[active])
        g2 = np.einsum("ij,ij->i", g, g)
        ok = g2 > 1e-300
        step = np.zeros_like(g)
        step[ok] = (f[ok] / g2[ok])[:, None] * g[ok]
        x[active] -= step
        active = active[ok & (np.abs(f) > 1e-13 * geometry._cap * np.sqrt(g2))]
    return x


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def samples(geometry, h):
    """Points on the zero set ``(n, d)`` about SPACING·h apart, and ``|∇f|`` there ``(n,)``."""
    d = geometry.dim
    lo, hi = geometry.bbox
    lo = lo - JITTER[:d] * h  # no grid plane or diagonal along a face or edge of a box
    n = np.maximum(np.ceil((hi - lo) / h).astype(int), 1)
    axes = [np.linspace(lo[k], lo[k] + n[k] * h, n[k] + 1) for k in range(d)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    near = grid[np.abs(geometry.distance(grid)) < BAND * h]
    sub = round(1 / SPACING)
    steps = np.array(np.meshgrid(*[np.arange(-(sub // 2), sub // 2 + 1)] * d, indexing="ij")).reshape(d, -1).T
    idx = (np.round((near - lo) / h).astype(np.int64)[:, None, :] * sub + steps[None]).reshape(-1, d)
    x = lo + idx * (h / sub)  # the nodes' sub-grids (odd ``sub``) do not overlap
    x = x[np.abs(geometry.distance(x)) < np.sqrt(d) * h / sub]
    x = newton(geometry, x)
    f, g = geometry._f_and_grad(x)
    gn = np.linalg.norm(g, axis=1)
    inside = ((x >= geometry.bbox[0]) & (x <= hi)).all(axis=1)
    ok = inside & (gn > 0) & (np.abs(f) <= ON * h * np.maximum(gn, 1e-300))
    x, f, gn = x[ok], f[ok], gn[ok]
    # Not on a crease itself (Newton from outside a convex crease ends there): there the
    # differences mix the two sheets' gradients. f's second difference along an axis
    # across the crease is about r |∇f|, on a smooth sheet r² |f''|.
    r = FAR * geometry._step
    e = r * np.eye(d)
    v = geometry._f(np.concatenate([x + s * e[k] for k in range(d) for s in (1, -1)])).reshape(d, 2, len(x))
    kink = (np.abs(v[:, 0] + v[:, 1] - 2 * f) > 0.1 * r * gn).any(axis=0)
    x, gn = x[~kink], gn[~kink]
    cell = np.floor((x - lo) / (0.5 * SPACING * h)).astype(np.int64)  # one sample per cell
    keep = np.sort(np.unique(cell, axis=0, return_index=True)[1]) if len(x) else np.zeros(0, dtype=np.int64)
    return x[keep], gn[keep]


def _directions(d):
    import itertools

    u = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=d)))
    u = u[np.abs(u).sum(axis=1) > 0]
    return u / np.linalg.norm(u, axis=1)[:, None]


def bent(geometry, x, h):
    """``(k,) bool``: the distance's second difference at BEND_PROBE·h exceeds BENT times it."""
    if len(x) == 0:
        return np.zeros(0, dtype=bool)
    u = _directions(geometry.dim)  # u[i] == -u[-1 - i]
    r = BEND_PROBE * h
    d0 = geometry.distance(x)
    dy = geometry.distance((x[:, None, :] + r * u[None]).reshape(-1, geometry.dim)).reshape(len(x), len(u))
    return np.abs(dy + dy[:, ::-1] - 2 * d0[:, None]).max(axis=1) > BENT * r


def refined(geometry, c, y, h, probes=PROBES):
    """Points ``c (m, d)`` moved to where the sheets through ``y (m, k, d)`` meet.

    Each sheet ``j`` is known by a point ``y[:, j]`` on it. At every step a
    probe ``c + δ w_j`` (``w_j`` the unit direction from ``c`` towards
    ``y[:, j]`` within the sheet's tangent plane, ``δ`` from ``probes`` times
    ``h``) is projected onto the zero set, its normal taken, and ``c`` moved
    to the nearest point of the tangent planes' intersection (least squares
    when ``k > d``).

    Returns
    -------
    c : (m, d) float
    y, normals : (m, k, d) float
        The last probe points and their unit normals.
    ok : (m,) bool
        Every probe stayed near where it was aimed and on its sheet, and the
        planes were not parallel. Where a probe did not, its sheet keeps the
        last point and normal that did.
    """
    m, k, d = y.shape
    ok = np.ones(m, dtype=bool)
    normals = _unit(geometry._f_and_grad(y.reshape(-1, d))[1]).reshape(m, k, d)
    c = meet(normals, y, c)
    for step_number, delta in enumerate(probes):
        q = np.linalg.qr(normals.transpose(0, 2, 1))[0]  # (m, d, min(k, d)): the normals' span
        v = y - c[:, None, :]
        v = np.einsum("mdj,mkj->mkd", q, np.einsum("mdj,mkd->mkj", q, v))  # out of the crease
        v -= np.einsum("mkd,mkd->mk", v, normals)[:, :, None] * normals
        delta = max(delta * h, FAR * geometry._step)  # a probe's differences stay on its side
        aim = c[:, None, :] + delta * _unit(v)
        probe = newton(geometry, aim.reshape(-1, d), 6).reshape(m, k, d)
        side = probe + 0.25 * delta * _unit(v)  # the normal a little further into the sheet
        normal = _unit(geometry._f_and_grad(side.reshape(-1, d))[1]).reshape(m, k, d)
        # a probe that landed on another sheet (its normal turned) is dropped for the last one
        good = np.ones((m, k), dtype=bool)
        if step_number:  # the first guess may be off the zero set: its probes move more
            good = np.einsum("mkd,mkd->mk", normal, normals) > np.cos(STRAY)
            good &= np.linalg.norm(probe - aim, axis=2) < 0.5 * delta + 1e-12 * h
        ok &= good.all(axis=1)
        y = np.where(good[:, :, None], probe, y)
        normals = np.where(good[:, :, None], normal, normals)
        s = np.linalg.svd(normals, compute_uv=False)
        ok &= s[:, -1] > np.sin(KINK / 2) * s[:, 0]
        c = meet(normals, y, c)
    return c, y, normals, ok


def polished(geometry, x, y, h, steps=3):
    """Corners ``x (m, d)`` of the sheets probed at ``y (m, k, d)`` (:func:`refined`), to
    round-off: Newton's method on the sheets' own functions, each extrapolated to ``x``
    (quadratically, from ``f`` and ``∇f`` at 1, 2 and 3 probe steps along the line to its
    probe). A point that moves more than a probe step keeps its place."""
    m, k, d = y.shape
    delta = max(CORNER_PROBES[-1] * h, FAR * geometry._step)
    s = delta * np.arange(1.0, 4.0)
    start = x
    for _ in range(steps):
        w = _unit(y - x[:, None, :])
        z = x[:, None, None, :] + s[None, None, :, None] * w[:, :, None, :]  # (m, k, 3, d)
        f, g = geometry._f_and_grad(z.reshape(-1, d))
        f, g = f.reshape(m, k, 3), g.reshape(m, k, 3, d)
        F = 3 * f[:, :, 0] - 3 * f[:, :, 1] + f[:, :, 2]
        G = 3 * g[:, :, 0] - 3 * g[:, :, 1] + g[:, :, 2]
        x = x - np.einsum("mdk,mk->md", np.linalg.pinv(G, rcond=1e-3), F)
    moved = np.linalg.norm(x - start, axis=1) > delta
    return np.where(moved[:, None], start, x)


def meet(normals, y, c):
    """The point nearest ``c (m, d)`` where the planes through ``y (m, k, d)`` with
    ``normals (m, k, d)`` meet (least squares if they do not)."""
    r = np.einsum("mkd,mkd->mk", normals, y - c[:, None, :])
    return c + np.einsum("mdk,mk->md", np.linalg.pinv(normals, rcond=1e-3), r)


def creases(geometry, x, pairs, h):
    """Points on the zero set's creases ``(m, d)``, their probe points and normals ``(m, 2, d)``.

    ``x (n, d)`` are samples of the zero set (:func:`samples`), ``pairs (p, 2)``
    those closer than PAIR·h.
    """
    d = geometry.dim
    empty = np.empty((0, d)), np.empty((0, 2, d)), np.empty((0, 2, d))
    if len(pairs) == 0:
        return empty
    n = _unit(geometry._f_and_grad(x)[1])
    cos = np.einsum("kd,kd->k", n[pairs[:, 0]], n[pairs[:, 1]])
    pairs = pairs[(cos < np.cos(TURN)) & (cos > np.cos(OPPOSITE))]
    if len(pairs) == 0:
        return empty
    y = x[pairs]  # (m, 2, d)
    c = y.mean(axis=1)
    first = spaced(c, MERGE * h)
    c0, y = c[first], y[first]
    c, y, normals, ok = refined(geometry, c0, y, h)
    cos = np.einsum("md,md->m", normals[:, 0], normals[:, 1])
    ok &= (cos < np.cos(KINK)) & (cos > np.cos(OPPOSITE)) & (np.linalg.norm(c - c0, axis=1) < PAIR * h)
    c, y, normals = c[ok], y[ok], normals[ok]
    c = newton(geometry, c)
    f, g = geometry._f_and_grad(c)
    ok = (np.abs(f) <= NEAR * h * np.linalg.norm(g, axis=1)) & bent(geometry, c, h)
    inward = -_unit(normals.sum(axis=1))  # not where the solid is thinner than THIN·h (a cusp)
    ok &= geometry.distance(c + THIN * h * inward) < 0
    c, y, normals = c[ok], y[ok], normals[ok]
    keep = spaced(c, MERGE * h) if len(c) else np.zeros(0, dtype=np.int64)
    return c[keep], y[keep], normals[keep]


def _derivatives(geometry, x, step):
    """``f (n,)``, ``∇f (n, d)`` and the Hessian ``(n, d, d)`` by central differences."""
    n, d = x.shape
    e = step * np.eye(d)
    shifts = [np.zeros(d)] + [s * e[i] for i in range(d) for s in (1, -1)]
    pairs = [(i, j) for i in range(d) for j in range(i + 1, d)]
    shifts += [a * e[i] + b * e[j] for i, j in pairs for a in (1, -1) for b in (1, -1)]
    v = geometry._f(np.concatenate([x + s for s in shifts])).reshape(len(shifts), n)
    f, plus, minus = v[0], v[1 : 2 * d + 1 : 2], v[2 : 2 * d + 1 : 2]
    g = ((plus - minus) / (2 * step)).T
    H = np.zeros((n, d, d))
    H[:, range(d), range(d)] = ((plus - 2 * f + minus) / step**2).T
    for k, (i, j) in enumerate(pairs):
        pp, pm, mp, mm = v[2 * d + 1 + 4 * k : 2 * d + 5 + 4 * k]
        H[:, i, j] = H[:, j, i] = (pp - pm - mp + mm) / (4 * step**2)
    return f, g, H


def _newton_best(geometry, p, step, steps, rcond, reach):
    """Newton steps on ``∇f = 0`` from ``p (n, d)`` with differences at ``step``, each
    move at most ``reach``: the iterate with the smallest ``|∇f|`` of each row."""
    best, best_g = p.copy(), np.full(len(p), np.inf)
    for _ in range(steps):
        f, g, H = _derivatives(geometry, p, step)
        size = np.linalg.norm(g, axis=1)
        better = size < best_g
        best[better], best_g[better] = p[better], size[better]
        move = np.einsum("nij,nj->ni", np.linalg.pinv(H, rcond=rcond), g)
        length = np.linalg.norm(move, axis=1, keepdims=True)
        p = p - move * np.minimum(1.0, reach / np.maximum(length, 1e-300))
    return best, best_g


def _sharpened(geometry, p, step):
    """Singular points ``p (n, d)`` found with differences at ``step``, moved closer.

    A difference stencil that straddles a crease (a cone's apex on its base
    plane) or a nearly singular Hessian (a cusp, where ``∇f`` vanishes to
    second order) stops Newton's method about a step away. Each round takes a
    hundredth of the step and keeps a point only where it lowers ``|∇f|`` as
    measured at that step, so no round moves a point by more than the last
    step's reach (the start is the first iterate :func:`_newton_best` weighs, so it
    stays unless a later one is strictly better)."""
    for k in range(1, SHARPEN + 1):
        small = step * 0.01**k
        p = _newton_best(geometry, p, small, 12, 1e-12, 100 * small)[0]
    return p


def singular(geometry, x, gn, pairs, h):
    """Points ``(s, d)`` of the zero set where ``∇f`` vanishes, from samples ``x (n, d)``
    with ``|∇f| = gn (n,)`` and the ``pairs (p, 2)`` of them closer than PAIR·h."""
    d = geometry.dim
    lowest, highest = gn.copy(), gn.copy()
    for a, b in (pairs.T, pairs.T[::-1]):
        np.minimum.at(lowest, a, gn[b])
        np.maximum.at(highest, a, gn[b])
    start = x[(gn <= lowest) & (gn < 0.5 * highest)]
    if len(start) == 0:
        return np.empty((0, d))
    typical = float(np.median(gn))
    step = HESSIAN_STEP * h
    best, best_g = _newton_best(geometry, start, step, SINGULAR_STEPS, 1e-6, 0.25 * h)
    best = _sharpened(geometry, best, step)
    f, g, _ = _derivatives(geometry, best, step)
    ok = (best_g < SINGULAR * typical) & (np.abs(f) < SINGULAR * typical * h)
    ok &= np.linalg.norm(best - start, axis=1) < h
    found = best[ok]
    if len(found) == 0:
        return found
    found = found[spaced(found, 0.5 * h)]
    # a row of them is a singular curve (a cusp edge), not a point: none is kept
    alone = kd_tree(found).query(found, k=2)[0][:, 1] > ALONE * h if len(found) > 1 else [True]
    return found[alone]


def detected(geometry, h):
    """The sharp features of ``geometry`` (an :class:`~.implicit.Implicit`) at size ``h``.

    Returns
    -------
    corners : (k, d) float
        Corners where three or more sheets meet (2-D: where two do), and
        singular points.
    curves : list of (m_i, d) float
        The creases as polylines (3-D; closed when the last point is the first).
    """
    from .implicit_chains import chained

    d = geometry.dim
    if d not in (2, 3):
        raise GeometryError(f'features="auto" finds the features of 2-D and 3-D shapes, not {d}-D')
    h = scale(geometry, h)
    x, gn = samples(geometry, h)
    pairs = kd_tree(x).query_pairs(PAIR * h, output_type="ndarray").reshape(-1, 2)
    points = singular(geometry, x, gn, pairs, h)
    c, y, normals = creases(geometry, x, pairs, h)
    if len(points) and len(c):  # near a singular point every direction bends
        c_far = kd_tree(points).query(c)[0] > 0.5 * h
        c, y, normals = c[c_far], y[c_far], normals[c_far]
    if d == 2:
        keep = spaced(c, 0.5 * h) if len(c) else np.zeros(0, dtype=np.int64)
        return np.vstack([points, c[keep]]), []
    corners, curves = chained(geometry, c, y, normals, h)
    return np.vstack([points, corners]), curves
