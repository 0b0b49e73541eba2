"""Sharp polygon corners: a fixed fan of points along the two edges of each tip, then a strip.

In a wedge of angle ``α < 60°`` the best triangle at the tip is the isosceles
one with apex ``α``; beyond it the wedge is narrower than the mesh size for a
distance of about ``h / α``, where free points would make flat triangles.
The tip is therefore split evenly: pairs of points at equal distances
``r_1 < r_2 < ...`` from the tip on its two edges, growing geometrically by
the ratio that makes the triangles of each layer (an isosceles trapezoid cut
by a diagonal) as good as possible, from the tip triangle (side ``≤ h``) to
where the spacing along the edges reaches ``h``. They become fixed points.

Beyond the fan the wedge is one to two sizes wide: free points there went
onto the edges and left one row of triangles across it (26.8 deg at a 15 deg
tip, h = 0.1). A strip of fixed points continues the fan, pairs on the edges
at the size and a point on the bisector half way in each layer (three rows,
isosceles triangles), until the free mesh has room for rows of its own.
Free points inside the fan and strip go (:func:`tip_groups`).
"""

import numpy as np

from .features import _h_values

SHARP = 60.0  # corners below this angle (degrees) get a fan
LAYERS = 200  # guard on the layers of one fan
# The fan ends where its spacing along the edges, (ρ - 1) r, reaches REACH
# times the size (the wedge there is about one size wide). Tried on wedges of
# 5°, 8° and 15° at h = 0.2-0.01: 0.7, 1.4 and 2.0 left smaller angles in
# the free mesh beyond the fan than 1.0.
REACH = 1.0
# The strip beyond the fan (three rows: the edges and the bisector) runs until
# the wedge is WIDE times the size wide; where the free mesh would then have
# less than ENDS sizes left up to the edges' ends, the strip runs to them if
# the wedge ends at most END_WIDE sizes wide (else there is no strip), its
# last bisector point DEPTH times that width from the end (between half and
# 0.8 of its layer). Tried on wedges of 5-40 deg at h = 0.2-0.0125, seeds 0-3:
# WIDE 2.5 left one row of triangles across the wedge (26.6 deg at 8 deg,
# h = 0.05), bisector points on to 2.6 or 3 sizes wide 11.8 deg (5 deg,
# h = 0.025).
WIDE, ENDS, END_WIDE, DEPTH = 2.0, 3.0, 2.5, 0.45

def corner_angles(vertices):
    """Interior angle of a simple polygon at each vertex, degrees, ``(m,)``."""
    v = np.asarray(vertices, dtype=np.float64)
    a, b = np.roll(v, 1, axis=0) - v, np.roll(v, -1, axis=0) - v  # to the previous, next
    turn = np.degrees(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1)))
    area = 0.5 * (v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]).sum()
    ang = np.mod(-turn if area > 0 else turn, 360.0)  # from next to previous through the inside
    return ang


def _layer_min_angle(alpha, rho):
    """Smallest angle (degrees) of a fan layer between radii 1 and ``rho``, ``(k,)``."""
    half = np.radians(alpha) / 2
    u = np.array([np.cos(half), np.sin(half)])
    w = np.array([np.cos(half), -np.sin(half)])
    a, b = np.broadcast_to(u, (len(rho), 2)), np.broadcast_to(w, (len(rho), 2))
    c, d = rho[:, None] * u, rho[:, None] * w

    def smallest(p, q, r):
        ang = []
        for x, y, z in ((p, q, r), (q, r, p), (r, p, q)):
            e, f = y - x, z - x
            cos = (e * f).sum(axis=1) / np.linalg.norm(e, axis=1) / np.linalg.norm(f, axis=1)
            ang.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
        return np.min(ang, axis=0)

    return np.minimum(smallest(a, b, d), smallest(a, d, c))


def fan_ratio(alpha):
    """The ratio of consecutive fan radii that maximises the layers' smallest angle."""
    rho = 1 + np.linspace(0.005, 3.0, 3000) * max(np.radians(alpha), 1e-3)
    return float(rho[np.argmax(_layer_min_angle(alpha, rho))])


def fan_radii(alpha, h_at, length):
    """Fan radii ``(k,)`` of a tip of angle ``alpha`` along edges of ``length``.

    ``h_at(r (k,)) -> (k,)`` is the size at distance ``r`` on the edges. The
    outermost radius ``R`` has spacing ``(ρ - 1) R`` equal to the size there
    (or ends within the edges); inward ones divide by ``ρ`` until the tip
    triangle's side is at most the size.
    """
    rho = fan_ratio(alpha)
    reach = REACH / (rho - 1)
    r = float(h_at(np.zeros(1))[0]) * reach
    for _ in range(8):  # the outer radius where the spacing meets the local size
        r = float(h_at(np.array([min(r, length)]))[0]) * reach
    if r >= length / rho ** 0.5:  # the fan fills the edges: its last layer ends on their ends
        r = length
    radii = [r]
    while len(radii) < LAYERS and radii[-1] > float(h_at(np.array([radii[-1]]))[0]):
        radii.append(radii[-1] / rho)
    return np.array(radii[::-1])


def strip_radii(alpha, h_at, start, length):
    """The strip beyond a fan: radii of its pairs on the edges ``(k,)`` and of its bisector points.

    From the fan's last radius ``start``, pairs follow at the local size ``s``
    along the edges, each layer with a point on the bisector half way (its
    radius: where that layer's pairs are on average), until the wedge is
    ``WIDE · s`` wide, then one bisector point beyond. A strip that would
    leave less than ``ENDS · s`` to the edges' ends (``length``) is spread
    evenly up to them if the wedge ends at most ``END_WIDE · s`` wide, and
    is not laid otherwise.
    """
    half = np.sin(np.radians(alpha) / 2)
    pairs, r = [], start
    while r < length and len(pairs) < LAYERS:
        s = float(h_at(np.array([r]))[0])
        if r + s >= length or 2 * (r + s) * half > WIDE * s:
            if r + ENDS * s >= length:  # a short rest beyond: the ends, or no strip
                k = max(1, round((length - start) / s))
                wide = 2 * length * half > END_WIDE * s
                pairs = [] if wide else list(start + (length - start) * np.arange(1, k) / k) + [length]
            break
        r += s
        pairs.append(r)
    pairs = np.array(pairs)
    if len(pairs) == 0:
        return pairs, pairs
    mids = 0.5 * (np.concatenate([[start], pairs[:-1]]) + pairs)
    last = pairs[-1] - (pairs[-2] if len(pairs) > 1 else start)
    if pairs[-1] >= length:  # on the ends: the last one as deep as the cross edge there wants
        mids[-1] = length - np.clip(DEPTH * 2 * length * half, last / 2, 0.8 * last)
    else:  # one more beyond the last pair: the free mesh meets a point, not a flat front
        mids = np.append(mids, pairs[-1] + last / 2)
    return pairs, mids


def _clear(polygon, x, need):
    """``(k,) bool``: the points ``x (k, 2)`` at least ``0.9 · need`` from every edge of ``polygon``."""
    return np.abs(polygon.distance(x)) >= 0.9 * need


def _layouts(polygon, h, sharp):
    """Per corner of ``polygon`` below ``sharp`` degrees: its fixed points ``(k, 2)``
    and the triangle ``(3, 2)`` they cover (the tip and the outermost pair)."""
    v = polygon.vertices
    ang = corner_angles(v)
    for i in np.flatnonzero(ang < sharp - 1e-6):
        prev, nxt = v[i - 1] - v[i], v[(i + 1) % len(v)] - v[i]
        lp, ln = np.linalg.norm(prev), np.linalg.norm(nxt)
        dirs = np.array([prev / lp, nxt / ln])
        # The far ends meet a fan of their own half way along the edge.
        far = [0.5 if ang[i - 1] < sharp else 1.0, 0.5 if ang[(i + 1) % len(v)] < sharp else 1.0]
        length = min(far[0] * lp, far[1] * ln)

        def h_at(r, dirs=dirs, x=v[i]):
            pts = x + np.concatenate([r[:, None] * dirs[0], r[:, None] * dirs[1]])
            both = _h_values(h, pts)
            return np.minimum(both[: len(r)], both[len(r):])

        alpha = np.radians(ang[i])
        radii = fan_radii(float(ang[i]), h_at, length)
        pairs, mids = strip_radii(float(ang[i]), h_at, radii[-1], length)
        radii = np.concatenate([radii, pairs])
        axis = (dirs[0] + dirs[1]) / np.linalg.norm(dirs[0] + dirs[1])
        mid = v[i] + (mids * np.cos(alpha / 2))[:, None] * axis
        need = mids * np.sin(alpha / 2)
        if len(pairs) and pairs[-1] >= length:  # the last one: from the cross edge at the ends
            need[-1] = min(need[-1], (length - mids[-1]) * np.cos(alpha / 2))
        mid = mid[_clear(polygon, mid, need)]
        edge = (v[i] + radii[:, None, None] * dirs[None]).reshape(-1, 2)
        yield np.vstack([edge, mid]), np.array([v[i], edge[-2], edge[-1]])


def tip_points(polygon, h, *, sharp=SHARP):
    """The fixed points ``(k, 2)`` of every corner of ``polygon`` below ``sharp`` degrees.

    The fan, then the strip beyond it (:func:`strip_radii`).

    Parameters
    ----------
    polygon : Polygon
    h : float or callable
        The size, absolute, or ``h(points (n, 2)) -> (n,)``.
    """
    out = [pts for pts, _ in tip_groups(polygon, h, sharp=sharp)]
    return np.vstack(out) if out else np.zeros((0, 2))


def _in_triangle(tri, x):
    """``(k,) bool``: the points ``x (k, 2)`` in the closed triangle ``tri (3, 2)``, either orientation."""
    x = np.asarray(x, dtype=np.float64)
    s = [(q[0] - p[0]) * (x[:, 1] - p[1]) - (q[1] - p[1]) * (x[:, 0] - p[0])
         for p, q in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))]
    tol = 1e-12
    return ((s[0] >= -tol) & (s[1] >= -tol) & (s[2] >= -tol)) | ((s[0] <= tol) & (s[1] <= tol) & (s[2] <= tol))


def tip_groups(polygon, h, *, sharp=SHARP):
    """Per corner of ``polygon`` below ``sharp`` degrees: ``(points (k, 2), covered)``, its fan and strip.

    ``covered(x (k, 2)) -> (k,) bool`` marks the triangle of the tip and the
    outermost pair: the fixed points make the whole mesh there, and a free
    point inside it only splits their triangles.
    """
    return [(pts, lambda x, tri=tri: _in_triangle(tri, x)) for pts, tri in _layouts(polygon, h, sharp)]
