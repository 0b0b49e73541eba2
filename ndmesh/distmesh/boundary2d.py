"""Starting points on a planar domain's boundary, spaced at the size from fixed point to fixed point.

The hexagonal lattice meets the boundary at every offset: a row lying on a
wall keeps about half its points (the jitter puts the others outside), a row
just inside keeps all, and the walls across the rows get what the rows'
ends happen to give. The loop does not even that out: on the L-shape at
h = 0.025 the triangles on the boundary kept mean q 0.975 and the boundary
edges varied by 6.5 %. Instead, the lattice gives way within ``BAND`` sizes
of the boundary (:func:`~ndmesh.distmesh.lattice.initial_points`), and the
boundary gets its own points: between consecutive fixed points on it
(corners, the fans' points), as many as the size asks for, spaced evenly in
``∫ (1 - CURVED κ h) ds / h`` (κ the boundary's curvature where it is
convex, 0 elsewhere). The boundary is traced by marching squares
(:func:`~ndmesh.geometry.features.face_curves` over the bounding box).
"""

import itertools

import numpy as np

from ..geometry.features import face_curves
from ..geometry.points import kd_tree

# Lattice points closer than BAND times the size to the boundary go: half way
# to the first row of a hexagonal layer on the boundary (√3/2 h inside), so
# that on a straight wall the boundary's points and the lattice's beyond
# count what that layer holds. Tried on the L-shape (seeds 0-3), mean q at
# h = 0.2 and 0.025: 0.9653 and 0.9974 with 0.5, 0.9814 and 0.9975 with √3/4;
# at h = 0.025 (seeds 0-1) 0.3 gave 0.9970, 0.7 0.9967.
BAND = np.sqrt(3) / 4
# On a convex boundary of curvature κ the next row, √3/2 h inside, is shorter
# by the factor 1 - κ √3/2 h; the boundary spacing s with s (1 - κ √3/4 h) = h
# makes the triangles between the two rows h wide on average (a disk's
# boundary points 1 % further apart at h = 0.025, 2 % at 0.05; disk mean q,
# seeds 0-3, h = 0.2: 0.9760 without, 0.9785 with; within 0.0004 either way
# at 0.1 and 0.05). Where the boundary is concave (κ < 0) the spacing stays
# h: the same rule there lowered mean q (lattice cut at 0.5 h: quarter
# annulus, h = 0.1, 0.9575 against 0.9641). Where κ h > CLIP the finite
# differences straddle a corner: no correction.
CURVED, CLIP = np.sqrt(3) / 4, 1.0
# The tracing grid starts PAD sizes outside the box, off the round offsets
# on which a polygon's edges and corners lie (a grid node on the boundary
# breaks a chain), and its spacing is half the smallest size.
PAD, TRACE = np.array([0.5137, 0.5291]), 2.0
FINE = 8  # per size: the samples along a traced curve
# A fixed point within NEAR smallest sizes of a curve's samples splits it and
# replaces the nearest (the traced curve cuts a corner by up to about half the
# grid's spacing).
NEAR = 0.5


def _pieces(breaks, total):
    """Positions in ``[0, total)`` of the points between consecutive ``breaks`` on a closed
    curve, ``(k,)``: in its spacing measure, a piece of length ``l`` gets ``round(l) - 1``
    points evenly spaced; a curve without breaks gets ``max(3, round(total))``."""
    if len(breaks) == 0:
        n = max(3, round(total))
        return total * np.arange(n) / n
    ends = np.append(breaks, breaks[0] + total)
    out = [np.zeros(0)]
    for lo, hi in itertools.pairwise(ends):
        n = max(1, round(hi - lo))
        out.append(lo + (hi - lo) * np.arange(1, n) / n)
    return np.mod(np.concatenate(out), total)


def curvature(domain, x, step):
    """The boundary's curvature at ``x (k, 2)``: the distance's Laplacian, by central
    differences of its gradient over ``step (k,)``; positive where the domain is convex."""
    kappa = np.zeros(len(x))
    for k in range(2):
        e = np.zeros(2)
        e[k] = 1.0
        up, down = domain.gradient(x + step[:, None] * e), domain.gradient(x - step[:, None] * e)
        kappa += (up[:, k] - down[:, k]) / (2 * step)
    return kappa


def boundary_points(domain, size, h0, pfix, geps):
    """Free starting points ``(k, 2)`` on the boundary of the planar ``domain``, or None.

    ``size(x (k, 2)) -> (k,)`` is the mesh size, ``h0`` its smallest value,
    ``pfix (f, 2)`` the fixed points: those on the boundary (within ``geps``)
    split its curves into pieces. None where the tracing does not give
    closed curves; the lattice alone starts there.
    """
    lo, hi = domain.bbox
    pad = PAD * h0  # the grid's border lies outside, also where the domain fills its box
    curves = face_curves(lo - pad, np.diag(hi - lo + 2 * pad), domain.distance, domain.gradient,
                         TRACE * h0)
    if not curves or not all(c.closed for c in curves):
        return None
    on = pfix[np.abs(domain(pfix)) < geps] if len(pfix) else pfix
    out = [np.zeros((0, 2))]
    for c in curves:
        m = max(16, int(np.ceil(FINE * c.length / h0)))
        t = np.linspace(0.0, 1.0, m + 1)
        x = c.at(t)
        near = np.zeros(0, dtype=np.int64)
        if len(on):  # the fixed points near the curve replace their nearest samples
            dist, i = kd_tree(x[:-1]).query(on)
            near = i[dist < NEAR * h0]
            x[near] = on[dist < NEAR * h0]
            x[-1] = x[0]
        hx = size(x)
        kh = curvature(domain, x, hx / FINE) * hx
        w = (1.0 - np.where(kh <= CLIP, CURVED * np.maximum(kh, 0.0), 0.0)) / hx
        ds = np.linalg.norm(np.diff(x, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * ds)])
        breaks = np.unique(cum[near])
        at = _pieces(breaks, float(cum[-1]))
        if len(at):
            out.append(c.at(np.interp(at, cum, t)))
    return np.vstack(out)
