"""Sharp polygon corners: a fixed fan of points along the two edges of each tip.

In a wedge of angle ``α < 60°`` the best triangle at the tip is the isosceles
one with apex ``α``; beyond it the wedge is narrower than the mesh size for a
distance of about ``h / α``, where free points would make flat triangles.
The tip is therefore split evenly: pairs of points at equal distances
``r_1 < r_2 < ...`` from the tip on its two edges, growing geometrically by
the ratio that makes the triangles of each layer (an isosceles trapezoid cut
by a diagonal) as good as possible, from the tip triangle (side ``≤ h``) to
where the spacing along the edges reaches ``h``. They become fixed points.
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


def tip_points(vertices, h, *, sharp=SHARP):
    """The fan points ``(k, 2)`` of every corner of ``vertices`` below ``sharp`` degrees.

    Parameters
    ----------
    vertices : (m, 2) float
        A simple polygon.
    h : float or callable
        The size, absolute, or ``h(points (n, 2)) -> (n,)``.
    """
    v = np.asarray(vertices, dtype=np.float64)
    ang = corner_angles(v)
    out = []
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

        radii = fan_radii(float(ang[i]), h_at, length)
        out.append(v[i] + radii[:, None, None] * dirs[None])
    return np.vstack(out).reshape(-1, 2) if out else np.zeros((0, 2))
