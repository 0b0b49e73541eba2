"""The graded starting lattice, built from coarse to fine where the size asks.

The staggered lattice of :mod:`.lattice` is indexed by doubled cell indices
``D (d,) int``: ``2 i`` for the grid point of cell ``i``, ``2 i + 1`` for its
shifted copy, at ``lower + (D // 2) steps + (D % 2) shift``. The block ``j`` of
level ``L`` holds the ``D`` with ``2**(L+1) j <= D < 2**(L+1) (j + 1)``: its
points of level ``>= L`` are its corner ``2**(L+1) j`` and its centre
``2**(L+1) j + 2**L``, and its ``2**d`` children, the blocks ``2 j + e`` of
level ``L - 1``, add its ``2**(d+1) - 2`` points of level ``L - 1`` (their
centres, and the corners with ``e`` neither all 0 nor all 1).

:func:`~.lattice.thinned` keeps a point of level ``L - 1`` with some
probability only where the size is below ``h0 2**L`` (``h0``: the lattice's
spacing), and only inside (distance below ``geps`` times the size over
``h0``). So a block is split only where both may hold, as bounded from its
centre ``c``, within ``r`` (its half diagonal plus the jitter) of each of its
points:

* the size, unless ``h(c) - G r >= h0 2**L``, with ``G`` a bound on
  ``|∇h|``: exact for a :class:`~ndmesh.sizing.GridSize` (its largest node
  difference per axis over its spacing; ``gradient_limited`` and
  ``surface_size`` return one), else ``SIZE_SLOPE`` (1), a margin over the
  sizes meshes use (|∇h| of 0.1 to 0.3 in the tests and docs). A callable
  that changes faster, or dips between the centres of coarse blocks, may
  get too few points there;
* the distance, unless ``d(c) >= DISTANCE_SLACK · r + geps (h(c) + G r) / h0``. An exact
  signed distance is 1-Lipschitz, and so are CSG's min/max and the rigid
  transforms of one; a Grid's or a Surface's B-spline far from the surface
  and an Implicit's ``f / |∇f|`` are estimates, trusted to be off by less
  than the factor ``DISTANCE_SLACK`` (2).

The jitter of a point is a hash of its ``D`` and one draw of the rng; the
kept ones are those the full lattice, thinned, would keep (up to the random
draws), in its order. The distance is evaluated at the centres of the
blocks the size would split and at the kept points.
"""

import logging

import numpy as np

from ..errors import SizeError
from ..sizing import GridSize
from . import lattice

log = logging.getLogger(__name__)

DISTANCE_SLACK = 2.0  # a block is split while d(centre) < DISTANCE_SLACK · radius + geps
SIZE_SLOPE = 1.0  # |∇h| assumed for a size callable that is not a GridSize
MAX_INDEX = 2**52  # doubled indices beyond this would lose exactness in float64
_MIX = tuple(np.uint64(m) for m in (0xBF58476D1CE4E5B9, 0x94D049BB133111EB, 0x9E3779B97F4A7C15))


def slope(size):
    """A bound on ``|∇h|`` for the size callable ``size`` (see the module docstring)."""
    fh = getattr(size, "fh", size)  # a DomainSize's function
    if isinstance(fh, GridSize) and fh.values.size > 1:
        parts = [np.abs(np.diff(fh.values, axis=k)).max(initial=0.0) for k in range(fh.values.ndim)]
        return float(np.linalg.norm(parts)) / fh.spacing
    return SIZE_SLOPE


def _mixed(x):
    """The splitmix64 finaliser of ``x (n,) uint64`` (wrapping arithmetic)."""
    x = (x ^ (x >> np.uint64(30))) * _MIX[0]
    x = (x ^ (x >> np.uint64(27))) * _MIX[1]
    return x ^ (x >> np.uint64(31))


def uniform(D, key):
    """Numbers in ``[0, 1)``, ``(n, d)``, that depend on the rows of ``D (n, d) int`` and ``key`` only."""
    x = np.full(len(D), np.uint64(key))
    for k in range(D.shape[1]):
        x = _mixed(x + D[:, k].astype(np.uint64) * _MIX[2])
    out = np.empty(D.shape)
    for k in range(D.shape[1]):
        out[:, k] = (_mixed(x ^ np.uint64(k + 1)) >> np.uint64(11)) * 2.0**-53
    return out


def _walk(domain, size, h0, geps, key, max_points):
    """Walk the blocks from coarse to fine, splitting where a point of the next level may
    be kept; the points that may be kept, ``(D (n, d) int, p (n, d), h (n,), level (n,) int)``."""
    bbox = domain.bbox
    d = bbox.shape[1]
    steps, shifts = lattice._steps(d, h0)
    top = 2 * lattice.cell_counts(bbox, h0)  # D < top on every axis
    if not top.max() < MAX_INDEX:
        raise SizeError(f"the size varies too much: a lattice at h = {h0:.4g} has {top.max() / 2:.3g} "
                        "cells along an axis of the bounding box")
    top = top.astype(np.int64)
    first = max(0, int(np.ceil(np.log2(top.max() / 2))))  # one block per axis at this level
    jitter = lattice.JITTER * h0

    def placed(D):
        p = (D >> 1) * steps + (D[:, :1] & 1) * shifts[1] + bbox[0]  # as lattice() places them
        return p + jitter * (uniform(D, key) - 0.5)

    reach = np.sqrt(d) * jitter  # two jittered points are at most this much further apart
    radius = 0.5 * float(np.linalg.norm(steps))  # half the diagonal of a level-0 block
    grade = slope(size)
    offsets = np.array(np.meshgrid(*[[0, 1]] * d, indexing="ij")).reshape(d, -1).T  # the children e
    blocks = np.zeros((1, d), dtype=np.int64)
    found = []
    for L in range(first, -1, -1):
        centre = (blocks << (L + 1)) + (1 << L)
        c = placed(centre)
        hc = size(c)
        corner = blocks << (L + 1)
        if L < first:  # the corners that are not the parents' corners or centres
            odd = (blocks & 1).sum(axis=1)
            corner = corner[(odd > 0) & (odd < d)]
        corner = corner[(corner < top).all(axis=1)]
        k = placed(corner)
        ok = (centre < top).all(axis=1)  # the centres that are lattice points
        D, p, h = np.vstack([centre[ok], corner]), np.vstack([c[ok], k]), np.concatenate([hc[ok], size(k)])
        # Below the first level each new point is of level L exactly; not capped at the
        # 12 of levels(), so that a size more than 2**12 times h0 still gets points.
        level = np.full(len(D), L) if L < first else lattice.levels(D, max_level=max(12, first + 1))
        may = h < h0 * 2.0 ** (level + 1)  # thinned keeps these with some probability
        found.append((D[may], p[may], h[may], level[may]))
        if L == 0:
            break
        r = 2**L * radius + reach
        split = np.flatnonzero(hc - grade * r < h0 * 2.0**L)
        reach_in = DISTANCE_SLACK * r + geps * (hc[split] + grade * r) / h0  # the local geps, bounded
        split = split[domain(c[split]) < reach_in]
        if len(split) * len(offsets) > max_points:
            raise SizeError(
                f"the size function is too small for this bounding box: the graded starting "
                f"lattice would need {len(split) * len(offsets):.3g} blocks of level {L - 1}, "
                f"above max_points = {max_points:.3g}. Use larger sizes, or pass a larger "
                "max_points= if the memory allows (about 1 kB per point)."
            )
        children = ((2 * blocks[split])[:, None, :] + offsets[None]).reshape(-1, d)
        blocks = children[((children << L) < top).all(axis=1)]
    return tuple(np.concatenate(a) for a in zip(*found))


def graded_points(domain, size, h0, geps, rng, max_points):
    """The lattice points kept inside for the size ``size``: ``(p (n, d), dist (n,))``.

    The points the full lattice at ``h0``, thinned by :func:`~.lattice.thinned`
    and kept inside (within ``geps`` times the local size over ``h0``), would
    give (up to the random draws), in the same order; built from coarse to
    fine (see the module docstring), at a cost that follows the points kept.
    """
    key = int(rng.integers(2**63))
    D, p, h, level = _walk(domain, size, h0, geps, key, max_points)
    keep = np.flatnonzero(lattice.thinned(h, h0, level, domain.dim, rng))
    dist = domain(p[keep])
    inside = dist < geps * h[keep] / h0  # the inside tolerance at the local size
    keep, dist = keep[inside], dist[inside]
    D = D[keep]
    order = np.lexsort(tuple(D.T[::-1]) + (D[:, 0] & 1,))  # grid points first, as the full lattice
    log.debug("graded lattice: %d may be kept, %d kept", len(h), len(keep))
    return p[keep][order], dist[order]
