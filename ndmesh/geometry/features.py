"""Sampling of sharp 1-D features (edges, rims) at a target spacing ``h``.

A feature curve is a map ``t ∈ [0, 1] -> (d,)``; it is sampled so that
consecutive points are about ``h`` apart, where ``h`` is a number or a size
function ``h(points) -> (n,)`` (absolute edge lengths). With a size function
the points follow the arc length weighted by ``1/h``. :class:`Curve` holds
such a map; CSG cuts curves where they cross another surface (:func:`clipped`).
"""

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..errors import SizeError

_FINE = 256  # sub-intervals used to integrate 1/h along a curve
# Where a curve bends it is sampled closer than h, so that its chords (the mesh's
# edges along it) sag from it by at most about SAG·h: √(8·SAG·h·R) apart on a
# circle of radius R (sag_spacing); curves with R ≥ h / (8·SAG) keep the spacing h.
SAG = 0.04
BEND_PASSES, SAG_PROBES = 4, 8  # sample_curve(bends=True): passes, probes per chord


def _h_values(h, x):
    """``h`` evaluated at ``x (k, d)``, checked positive and finite, ``(k,)``."""
    if callable(h):
        v = np.asarray(h(x), dtype=np.float64)
        if v.shape in ((), (1,), (len(x), 1)):
            v = np.broadcast_to(v.reshape(-1), (len(x),))
        if v.shape != (len(x),):
            raise SizeError(
                f"the size function returned shape {v.shape}, expected ({len(x)},)"
            )
    else:
        try:
            v = np.full(len(x), float(h))
        except (TypeError, ValueError) as exc:
            raise SizeError(f"h must be a positive number or a callable, got {h!r}") from exc
    if not (np.isfinite(v).all() and (v > 0).all()):
        raise SizeError("the edge length h must be positive and finite on the features")
    return v


def size_key(h):
    """What a memo of features at size ``h`` is keyed by: the number, a uniform size's
    ``h0``, or the size function itself (size functions are pure: the same object
    gives the same sizes)."""
    if np.isscalar(h):
        return float(h)
    if hasattr(h, "fh"):  # a DomainSize: the same values on the features
        return size_key(h.fh)
    return getattr(h, "h0", h)


def sag_spacing(h, radius):
    """``h`` capped at ``√(8·SAG·h·radius)``: the spacing at which chords of a circle of
    ``radius`` sag by ``SAG·h`` (arrays broadcast)."""
    return np.minimum(h, np.sqrt(8 * SAG * np.asarray(radius) * h))


def tightened(h, radius):
    """``h`` (a number or a size function) capped for a curve that bends with ``radius``
    (:func:`sag_spacing`)."""
    if callable(h):
        return lambda x: sag_spacing(_h_values(h, x), radius)
    return float(sag_spacing(float(h), radius))


def sample_curve(curve, length, h, *, closed=False, bends=False):
    """Points along a curve at spacing about ``h``.

    Parameters
    ----------
    curve : callable
        ``curve(t)`` maps ``t (k,)`` in ``[0, 1]`` to points ``(k, d)``.
    length : float
        Arc length of the curve (its speed is assumed constant).
    h : float or callable
        Target spacing, or ``h(points) -> (k,)``.
    closed : bool
        A closed curve (``curve(0) == curve(1)``) gets at least 3 points and
        no duplicate end point; an open one keeps both end points.
    bends : bool
        Closer than ``h`` where the curve bends, so that the chords between
        the points sag from it by about ``SAG·h`` at most: each pass shrinks
        the spacing round every chord that sags more by the square root of
        the excess (a circle's sag grows with the chord's square).

    Returns
    -------
    (k, d) float
    """
    t_fine = np.linspace(0.0, 1.0, _FINE + 1)
    hv = _h_values(h, curve(t_fine))
    t = _spread(t_fine, hv, length, closed)
    cap = hv
    for _ in range(BEND_PASSES if bends else 0):
        sag = _sags(curve, t)
        i = np.clip(np.searchsorted(t, t_fine, side="right") - 1, 0, len(t) - 2)
        chord = (t[1:] - t[:-1])[i] * length
        with np.errstate(divide="ignore"):
            cap = np.minimum(cap, chord * np.sqrt(SAG * hv / sag[i]))
        t = _spread(t_fine, cap, length, closed)
    return curve(t[:-1] if closed else t)


def _spread(t_fine, spacing, length, closed):
    """Parameters ``(n + 1,)`` of points about ``spacing (fine,)`` apart, both ends included."""
    inv = 1.0 / spacing
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * length / _FINE)])
    n = max(round(cum[-1]), 3 if closed else 1)
    return np.interp(np.linspace(0.0, cum[-1], n + 1), cum, t_fine)


def _sags(curve, t):
    """How far the curve strays from each chord between consecutive ``t``, ``(len(t) - 1,)``."""
    u = np.linspace(0.0, 1.0, SAG_PROBES + 2)[1:-1]
    inner = curve((t[:-1, None] + (t[1:] - t[:-1])[:, None] * u).ravel())
    a, b = curve(t[:-1]), curve(t[1:])
    inner = inner.reshape(len(a), len(u), -1)
    ab = b - a
    w = np.einsum("kpd,kd->kp", inner - a[:, None], ab) / np.maximum((ab * ab).sum(1), 1e-300)[:, None]
    off = inner - a[:, None] - np.clip(w, 0, 1)[..., None] * ab[:, None]
    return np.linalg.norm(off, axis=2).max(axis=1)


class Curve(NamedTuple):
    """A sharp 1-D feature: ``at(t (k,)) -> (k, d)`` for ``t`` in ``[0, 1]``, constant speed."""

    at: Callable
    length: float
    closed: bool = False


def samples(curves, h, dim):
    """Points along ``curves`` at spacing about ``h``, ``(k, dim)``, without open curves' end points.

    The end points are corners, which the geometry lists among its point features.
    """
    out = [np.empty((0, dim))]
    for c in curves:
        x = sample_curve(c.at, c.length, h, closed=c.closed)
        out.append(x if c.closed else x[1:-1])
    return np.vstack(out)


CLIP_SAMPLES = 8  # per h: the resolution at which a curve's crossings are looked for
BISECTIONS = 60


def clipped(curve, value, keep, h):
    """The pieces of ``curve`` where ``keep(value(x))`` holds, and the new end points.

    Parameters
    ----------
    curve : Curve
    value : callable
        ``value(x (k, d)) -> (k,)``, e.g. the other operand's signed distance;
        a piece ends where ``keep`` of it turns false (found by bisection).
    keep : callable
        ``keep(v (k,)) -> (k,) bool`` on those values (with a tolerance, so
        that a curve lying in the other surface is kept).
    h : float or callable

    Returns
    -------
    pieces : list of Curve
        ``[curve]`` itself if it is kept whole, ``[]`` if nowhere.
    ends : (e, d) float
        The points where a piece ends inside the curve (the crossings).
    """
    dim = curve.at(np.zeros(1)).shape[1]
    probe = curve.at(np.linspace(0.0, 1.0, 65))
    n = max(64, int(np.ceil(CLIP_SAMPLES * curve.length / _h_values(h, probe).min())))
    t = np.linspace(0.0, 1.0, n + 1)
    inside = keep(value(curve.at(t)))
    if curve.closed:
        t, inside = t[:-1], inside[:-1]
    if inside.all():
        return [curve], np.empty((0, dim))
    if not inside.any():
        return [], np.empty((0, dim))
    if curve.closed:  # start the scan outside, so that no piece wraps around
        shift = int(np.flatnonzero(~inside)[0])
        t, inside = np.roll(t, -shift), np.roll(inside, -shift)
        t = np.where(np.arange(len(t)) < len(t) - shift, t, t + 1.0)
        t = np.append(t, t[0] + 1.0)
        inside = np.append(inside, inside[0])
    at = (lambda s: curve.at(np.mod(s, 1.0))) if curve.closed else curve.at
    edges = np.flatnonzero(np.diff(inside.astype(np.int8)))
    starts = list(edges[inside[edges + 1]] + 1)
    stops = list(edges[inside[edges]])
    if inside[0]:
        starts.insert(0, 0)
    if inside[-1]:
        stops.append(len(t) - 1)
    pieces, ends = [], []
    for i, j in zip(starts, stops):
        a = t[0] if i == 0 else _crossing(at, value, keep, t[i], t[i - 1])
        b = t[-1] if j == len(t) - 1 else _crossing(at, value, keep, t[j], t[j + 1])
        if b <= a:
            continue
        pieces.append(Curve(lambda s, a=a, b=b: at(a + s * (b - a)), curve.length * (b - a)))
        ends += [at(np.array([x])) for x, new in ((a, i > 0), (b, j < len(t) - 1)) if new]
    return pieces, np.vstack(ends) if ends else np.empty((0, dim))


def _crossing(at, value, keep, t_in, t_out):
    """The parameter between ``t_in`` (kept) and ``t_out`` (not) where ``value`` changes sign,
    or where ``keep(value)`` turns false if the sign does not change there (a curve that
    lies in the other surface up to a point leaves the tolerance band), by bisection.

    A sample exactly on the other surface (``value`` 0 at ``t_in``) that the
    band does not outlast by a thousandth of the sample step is the crossing.
    """
    v_in = value(at(np.array([t_in])))[0]
    band = v_in == 0 or np.sign(value(at(np.array([t_out])))[0]) == np.sign(v_in)
    if band:
        test = lambda s: keep(value(at(np.array([s]))))[0]
    else:
        test = lambda s: np.sign(value(at(np.array([s])))[0]) == np.sign(v_in)
    t0, step = t_in, abs(t_out - t_in)
    for _ in range(BISECTIONS):
        mid = 0.5 * (t_in + t_out)
        if test(mid):
            t_in = mid
        else:
            t_out = mid
    if v_in == 0 and abs(t_in - t0) < 1e-3 * step:
        return t0
    return t_in


def polyline(points, closed=False):
    """A :class:`Curve` through ``points (k, d)`` by arc length (``None`` if of zero length)."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    length = float(s[-1])
    if length == 0:
        return None

    def at(t):
        u = np.asarray(t) * length
        return np.column_stack([np.interp(u, s, points[:, k]) for k in range(points.shape[1])])

    return Curve(at, length, closed)


FACE_SAMPLES = 4  # per h: the grid on which a 2-face's crossing curves are traced
NEWTON_STEPS = 8


def face_curves(origin, span, value, gradient, h):
    """The curves where ``value`` changes sign on a flat 2-face (marching squares).

    Parameters
    ----------
    origin : (d,) float
    span : (2, d) float
        The face is ``origin + u span[0] + v span[1]`` for ``u, v`` in ``[0, 1]``.
    value, gradient : callable
        ``(k, d) -> (k,)`` and ``(k, d) -> (k, d)``: e.g. another surface's
        signed distance, whose zero set crosses the face.
    h : float or callable

    Returns
    -------
    list of Curve
        Each point of a curve is put on the zero set by Newton steps within the
        face. A face lying in the zero set has none.
    """
    sides = np.linalg.norm(span, axis=1)
    probe = origin + np.array([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]]) @ span
    n = np.maximum(2, np.ceil(FACE_SAMPLES * sides / _h_values(h, probe).min())).astype(int)
    u, v = np.meshgrid(np.linspace(0, 1, n[0] + 1), np.linspace(0, 1, n[1] + 1), indexing="ij")
    uv = np.column_stack([u.ravel(), v.ravel()])
    f = value(origin + uv @ span).reshape(u.shape)
    if (np.abs(f) <= 1e-9 * sides.max()).mean() > 0.5:
        return []
    chains = _level_chains(f > 0)

    def onto(x):  # Newton steps in (u, v): the linearised value vanishes, x stays in the face
        for _ in range(NEWTON_STEPS):
            g = gradient(x) @ span.T  # (k, 2): the value's derivatives along u and v
            g2 = np.maximum((g**2).sum(axis=1), 1e-300)
            x = x - (value(x) / g2)[:, None] * (g @ span)
        return x

    out = []
    for nodes, closed in chains:
        a, b = _edge_ends(nodes, n)
        fa, fb = f.ravel()[a], f.ravel()[b]
        w = (fa / np.where(fa != fb, fa - fb, 1.0))[:, None]
        x = onto(origin + ((1 - w) * uv[a] + w * uv[b]) @ span)
        c = polyline(np.vstack([x, x[:1]]) if closed else x, closed)
        if c is not None:
            out.append(Curve(lambda t, c=c: onto(c.at(t)), c.length, closed))
    return out


def _edge_ends(edges, n):
    """Grid vertex indices ``(a, b)`` of marching-squares edge ids on an ``(n + 1)`` grid."""
    edges = np.asarray(edges)
    H = n[0] * (n[1] + 1)
    u = edges < H
    i = np.where(u, edges // (n[1] + 1), (edges - H) // n[1])
    j = np.where(u, edges % (n[1] + 1), (edges - H) % n[1])
    a = i * (n[1] + 1) + j
    return a, np.where(u, a + n[1] + 1, a + 1)


def _level_chains(positive):
    """Chains of grid edges where ``positive (n0 + 1, n1 + 1)`` flips: ``[(edge ids, closed)]``.

    Edge ids as :func:`_edge_ends`; a cell with four crossings (a saddle)
    joins them in two fixed pairs.
    """
    n0, n1 = positive.shape[0] - 1, positive.shape[1] - 1
    H = n0 * (n1 + 1)
    hor = positive[1:, :] != positive[:-1, :]  # (n0, n1 + 1)
    ver = positive[:, 1:] != positive[:, :-1]  # (n0 + 1, n1)
    links = {}
    for i, j in zip(*np.nonzero(hor[:, :-1] | hor[:, 1:] | ver[:-1, :] | ver[1:, :])):
        sides = [
            (i * (n1 + 1) + j, hor[i, j]), (H + i * n1 + j, ver[i, j]),
            (i * (n1 + 1) + j + 1, hor[i, j + 1]), (H + (i + 1) * n1 + j, ver[i + 1, j]),
        ]
        cut = [e for e, c in sides if c]
        for a, b in zip(cut[::2], cut[1::2]):  # bottom-left, top-right for a saddle
            links.setdefault(a, []).append(b)
            links.setdefault(b, []).append(a)
    chains, seen = [], set()
    for start in sorted(links, key=lambda e: (len(links[e]) != 1, e)):  # open chains first
        if start in seen:
            continue
        chain, prev, cur = [start], None, start
        seen.add(start)
        while True:
            nxt = [e for e in links[cur] if e != prev and e not in seen]
            if not nxt:
                break
            prev, cur = cur, nxt[0]
            chain.append(cur)
            seen.add(cur)
        closed = len(links[start]) == 2 and start in links[cur] and len(chain) > 2
        chains.append((np.array(chain), closed))
    return chains
