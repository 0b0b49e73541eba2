"""Probes of a CSG's distance around candidate features: is the result's boundary bent
there, flat out of the feature, and is the result on both sides of it.

:class:`~ndmesh.geometry.csg._Binary` keeps an operand's feature only where these
say it is one of the result. The bend and flatness tests use no gradient; the
two-sided test follows it only from probes that show neither side.
"""

from __future__ import annotations

import itertools

import numpy as np

from .features import _h_values
from .points import unit_gradient

# An operand's feature is one of the result only where the result's surface is
# not smooth: probed PROBE·h around the point, the distance's second difference
# along some direction exceeds BENT times the probe radius (about a 6° turn of
# the normal). Faces that coincide, an operand's edge lying on a face of the
# result (boxes that overlap), make no feature.
PROBE, BENT = 0.05, 0.1
# A feature of dimension k is one of the result only where the result's
# boundary is not flat along any direction out of the feature's k tangent
# directions: the distance around it changes by more than FLAT times the
# probe radius when shifted by a probe step out of the feature (an operand's
# corner on the result's edge, a box edge inside a face of another box in
# 4-D, a crease inside coplanar faces are not features).
# OFF: a probe direction leaves the feature when its part outside the
# feature's tangent space is at least sin 20°.
FLAT, OFF = 0.01, np.sin(np.radians(20.0))
# A point is on the result's boundary only where the result is on both sides of
# it: some probe point is inside and some outside. Where operand faces coincide
# with opposite sides (a box cut by one sharing its face plane) the distance is
# zero on a sheet with the result on neither side. A probe that does not show
# a side steps SIDE_STEPS times to the surface along the gradient and SIDE·r
# past it, which finds the inside of a wedge narrower than the probes' spacing.
SIDE, SIDE_STEPS = 0.01, 4


def directions(d):
    """Unit probe directions ``(3^d - 1, d)``: the steps to the neighbours of a lattice cell."""
    u = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=d)))
    u = u[np.abs(u).sum(axis=1) > 0]
    return u / np.linalg.norm(u, axis=1)[:, None]


def probed(geom, x, h):
    """``(r (k,), d(x) (k,), d(x + r u) (k, U))`` for the probe directions ``u`` (PROBE)."""
    u = directions(geom.dim)  # u[i] == -u[-1 - i]
    r = PROBE * _h_values(h, x)
    y = x[:, None, :] + r[:, None, None] * u[None]
    return r, geom.distance(x), geom.distance(y.reshape(-1, geom.dim)).reshape(len(x), len(u))


def bent(geom, x, h, probes=None):
    """``(k,) bool``: where the boundary is not smooth at ``x (k, d)`` (see PROBE, BENT).

    The test is the second difference ``d(x + r u) + d(x - r u) - 2 d(x)``
    over the probe directions, which needs no gradient: at an operand's
    edge lying in a face of the result the gradient is that of either
    face the edge bounds, and a tangent plane built from it would call
    the flat face bent. ``probes`` is :func:`probed` at ``x``, if known.
    """
    if len(x) == 0:
        return np.zeros(0, dtype=bool)
    probes = probes or probed(geom, x, h)
    r, d0, dy = probes
    bends = np.abs(dy + dy[:, ::-1] - 2 * d0[:, None]).max(axis=1) > BENT * r
    return bends & two_sided(geom, x, probes)


def two_sided(geom, x, probes):
    """``(k,) bool``: where the result is on both sides of ``x (k, d)`` (see SIDE).

    ``probes`` is :func:`probed` at ``x``. For each side a row none of
    whose probes lies on it moves its probes onto the surface along the
    unit gradient and ``SIDE`` times the probe radius beyond, up to
    ``SIDE_STEPS`` times: from a sheet where two operand faces coincide
    the step lands on the sheet's other side, still outside.
    """
    r, _, dy = probes
    u = directions(geom.dim)
    tiny = 1e-6 * r[:, None]
    both = np.ones(len(x), dtype=bool)
    for s in (1.0, -1.0):  # +1: some probe inside (d < 0); -1: some outside
        found = (s * dy < -tiny).any(axis=1)
        rows = np.flatnonzero(~found)
        if len(rows):
            z = (x[rows][:, None, :] + r[rows][:, None, None] * u[None]).reshape(-1, geom.dim)
            dz, rz = dy[rows].ravel(), np.repeat(r[rows], len(u))
            for _ in range(SIDE_STEPS):
                move = s * dz >= -1e-6 * rz
                if not move.any():
                    break
                g = unit_gradient(geom, z[move])
                z[move] -= s * (s * dz[move] + SIDE * rz[move])[:, None] * g
                dz[move] = geom.distance(z[move])
            found[rows] = (s * dz.reshape(len(rows), len(u)) < -1e-6 * rz.reshape(len(rows), -1)).any(axis=1)
        both &= found
    return both


def flat(geom, x, tangents, h, probes=None):
    """``(k,) bool``: where the boundary at ``x (k, d)`` is flat along a probe direction
    out of the tangent space spanned by the orthonormal ``tangents (k, d, m)`` (see FLAT).

    A flat direction out of a feature's tangent space means the result's
    boundary there is smoother than the feature says: its dimension is
    higher, and the feature is not one of the result. ``probes`` is
    :func:`probed` at ``x``, if known.
    """
    if len(x) == 0:
        return np.zeros(0, dtype=bool)
    u = directions(geom.dim)
    along = np.einsum("kdm,ud->kum", tangents, u)
    off = np.sqrt(np.maximum(1.0 - (along**2).sum(axis=2), 0.0)) >= OFF  # (k, U)
    r, d0, dy = probes or probed(geom, x, h)
    same = np.abs(dy - d0[:, None]) <= FLAT * r[:, None]
    k, j = np.nonzero(off & same & same[:, ::-1])  # candidates: both probes stay on it
    out = np.zeros(len(x), dtype=bool)
    if len(k) == 0:
        return out
    # flat along u: the distance around x does not change when shifted by ±r u
    rk = r[k][:, None, None]
    ok = np.ones(len(k), dtype=bool)
    for sign in (1.0, -1.0):
        z = x[k][:, None, :] + rk * (u[None] + sign * u[j][:, None, :])
        dz = geom.distance(z.reshape(-1, geom.dim)).reshape(len(k), len(u))
        ok &= (np.abs(dz - dy[k]) <= FLAT * r[k][:, None]).all(axis=1)
    out[k[ok]] = True
    return out


def sharp(geom, x, tangents, h):
    """``(k,) bool``: where ``x (k, d)`` is a feature of the result with the tangent space
    ``tangents (k, d, m)``: the boundary bends there and is flat only within it."""
    if len(x) == 0:
        return np.zeros(0, dtype=bool)
    probes = probed(geom, x, h)
    return bent(geom, x, h, probes) & ~flat(geom, x, tangents, h, probes)


def corner(geom, x, h):
    """``(k,) bool``: where ``x (k, d)`` are corners of the result (bent, flat nowhere)."""
    return sharp(geom, x, np.zeros((len(x), geom.dim, 0)), h)


def on_bent(geom, curve, h):
    """Whether ``curve`` (an operand's, clipped) has a point where it is a sharp curve of
    the result: the boundary is bent there and flat only along the curve."""
    t = np.array([0.25, 0.5, 0.75])
    x = curve.at(t)
    tangent = curve.at(t + 1e-3) - curve.at(t - 1e-3)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-300)[:, None]
    return bool(sharp(geom, x, tangent[:, :, None], h).any())
