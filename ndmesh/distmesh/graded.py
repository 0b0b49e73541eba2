"""The graded starting lattice, built from coarse to fine where the size asks.

The staggered lattice of :mod:`.lattice` is indexed by doubled cell indices
``D (d,) int``: ``2 i`` for the grid point of cell ``i``, ``2 i + 1`` for its
shifted copy, at ``lower + (D // 2) steps + (D % 2) shift``. The block ``j`` of
level ``L`` holds the ``D`` with ``2**(L+1) j <= D < 2**(L+1) (j + 1)``: its
points of level ``>= L`` are its corner ``2**(L+1) j`` and its centre
``2**(L+1) j + 2**L``, and its ``2**d`` children, the blocks ``2 j + e`` of
level ``L - 1``, add its ``2**(d+1) - 2`` points of level ``L - 1`` (their
centres, and the corners with ``e`` neither all 0 nor all 1).

A block is split only when it may hold a lattice point that
:func:`~.lattice.thinned` could keep: a point of level ``L - 1`` is kept
with some probability only where the size is below ``h_ref 2**L``
(``h_ref``: the smallest size at a lattice point inside), and only inside
(distance below ``geps``). Both are bounded from the block's centre ``c``,
within ``r`` (the block's half diagonal plus the jitter) of every point of
the block:

* the distance, if ``d(c) >= DISTANCE_SLACK · r + geps``. An exact signed
  distance is 1-Lipschitz, and so are CSG's min/max and the rigid
  transforms of one; a Grid's or a Surface's B-spline far from the surface
  and an Implicit's ``f / |∇f|`` are estimates, trusted to be off by less
  than the factor ``DISTANCE_SLACK`` (2) over a block.
* the size, if ``h(c) - G r >= h_ref 2**L`` with ``G`` a bound on
  ``|∇h|``: exact for a :class:`~ndmesh.sizing.GridSize` (the largest
  node difference per axis over the spacing; ``gradient_limited`` and
  ``surface_size`` return one), else ``SIZE_SLOPE`` (1), a margin over the
  sizes meshes use (|∇h| of 0.1 to 0.3 in the tests and docs). A callable
  that changes faster, or has a dip narrower than a coarse block between
  block centres, may get too few points there.

``h_ref`` is not known before the finest points exist; the smallest size
at an inside block centre so far bounds it from above, which can only split
more. The kept points are then those :func:`~.lattice.thinned` keeps among
all built ones, with ``h_ref`` exact (the distance is evaluated at every
built point whose size is below the bound), so they are the full lattice's
up to the jitter and the random draws; the distance is evaluated at block
centres and at kept points only.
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


def slope(size):
    """A bound on ``|∇h|`` for the size callable ``size`` (see the module docstring)."""
    fh = getattr(size, "fh", size)  # a DomainSize's function
    if isinstance(fh, GridSize) and fh.values.size > 1:
        parts = [np.abs(np.diff(fh.values, axis=k)).max(initial=0.0) for k in range(fh.values.ndim)]
        return float(np.linalg.norm(parts)) / fh.spacing
    return SIZE_SLOPE


def _positions(D, steps, shift, lower, jitter, rng):
    """Jittered points of the doubled indices ``D (n, d)``, as :func:`~.lattice.lattice` places them."""
    p = (D >> 1) * steps + (D[:, :1] & 1) * shift + lower
    return p + jitter * (rng.random(p.shape) - 0.5)


def built(domain, size, h0, geps, rng, max_points):
    """All the lattice points that may be kept, with their data.

    Returns
    -------
    dict
        ``D (n, d) int`` doubled indices, ``p (n, d)`` points, ``h (n,)``
        sizes, ``dist (n,)`` distances (NaN where not evaluated),
        ``level (n,) int`` (as :func:`~.lattice.levels`), ``bound`` (the
        smallest size at an inside block centre) and ``centres`` (the
        number of block centres, each one distance evaluation).

    Raises
    ------
    SizeError
        Before a level is built that would bring the points above ``max_points``.
    """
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
    reach = np.sqrt(d) * jitter  # two jittered points are at most this much further apart
    radius = 0.5 * float(np.linalg.norm(steps))  # half the diagonal of a level-0 block
    grade = slope(size)
    offsets = np.array(np.meshgrid(*[[0, 1]] * d, indexing="ij")).reshape(d, -1).T  # child e
    blocks = np.zeros((1, d), dtype=np.int64)
    out = {k: [] for k in ("D", "p", "h", "dist", "level")}
    bound, count, centres = np.inf, 0, 0
    for L in range(first, -1, -1):
        centre = (blocks << (L + 1)) + (1 << L)
        c = _positions(centre, steps, shifts[1], bbox[0], jitter, rng)
        dc, hc = domain(c), size(c)
        centres += len(c)
        ok = (centre < top).all(axis=1)
        corner = blocks << (L + 1)
        exact = L < first  # below the first level every new point is of level L exactly
        if exact:  # the corners that are not the parents' corners or centres
            odd = (blocks & 1).sum(axis=1)
            corner = corner[(odd > 0) & (odd < d)]
        corner = corner[(corner < top).all(axis=1)]
        k = _positions(corner, steps, shifts[1], bbox[0], jitter, rng)
        level = (np.full(ok.sum(), L), np.full(len(corner), L)) if exact else (
            lattice.levels(centre[ok]), lattice.levels(corner))
        for key, pair in (("D", (centre[ok], corner)), ("p", (c[ok], k)), ("h", (hc[ok], size(k))),
                          ("dist", (dc[ok], np.full(len(k), np.nan))), ("level", level)):
            out[key] += pair
        count += ok.sum() + len(corner)
        inside = ok & (dc < geps)
        if inside.any():
            bound = min(bound, float(hc[inside].min()))
        if L == 0:
            break
        r = 2**L * radius + reach
        split = (dc < DISTANCE_SLACK * r + geps) & (hc - grade * r < bound * 2**L)
        more = int(split.sum()) * (2 ** (d + 1) - 2)
        if count + more > max_points:
            raise SizeError(
                f"the size function is too small for this bounding box: the graded starting "
                f"lattice would need up to {count + more:.3g} points, above max_points = "
                f"{max_points:.3g}. Use larger sizes, or pass a larger max_points= if the "
                "memory allows (about 1 kB per point)."
            )
        children = ((2 * blocks[split])[:, None, :] + offsets[None]).reshape(-1, d)
        blocks = children[((children << L) < top).all(axis=1)]
    res = {k: np.concatenate(v) for k, v in out.items()}
    res.update(bound=bound, centres=centres)
    return res


def graded_points(domain, size, h0, geps, rng, max_points):
    """The lattice points kept inside for the size ``size``: ``(p (n, d), dist (n,))``.

    The same points as the full lattice at ``h0``, kept inside and thinned
    by :func:`~.lattice.thinned`, would give (up to the jitter and the random
    draws), in the same order; built from coarse to fine (see the module
    docstring), at a cost that follows the points kept.
    """
    b = built(domain, size, h0, geps, rng, max_points)
    h, dist, p = b["h"], b["dist"], b["p"]
    todo = np.isnan(dist) & (h < b["bound"])  # where the smallest size inside may be
    dist[todo] = domain(p[todo])
    inside = ~np.isnan(dist) & (dist < geps)
    if not inside.any():
        return np.empty((0, domain.dim)), np.empty(0)
    keep = lattice.thinned(h, h[inside].min(), b["level"], domain.dim, rng)
    todo = keep & np.isnan(dist)
    dist[todo] = domain(p[todo])
    keep &= ~np.isnan(dist) & (dist < geps)
    D = b["D"][keep]
    order = np.lexsort(tuple(D.T[::-1]) + (D[:, 0] & 1,))  # grid points first, as the full lattice
    log.debug("graded lattice: %d built, %d block centres, %d kept", len(h), b["centres"], keep.sum())
    return p[keep][order], dist[keep][order]
