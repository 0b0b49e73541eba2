"""Starting points of the DistMesh loop: the lattice, its rejection, fixed points.

Steps 1 and 2 of the paper: a staggered lattice fills the bounding box, the
points outside the domain go, and a size function thins the rest; the
domain's feature points and the user's fixed points join them.
"""

import numpy as np
from scipy.spatial import cKDTree

from .errors import GeometryError, SizeError
from .geometry.base import as_points

JITTER = 0.02  # lattice jitter, times h: breaks the lattice's co-sphericity


def lattice(bbox, h0, *, rng, max_points):
    """Staggered starting points filling ``bbox`` at density ``1/h0^d``.

    2-D uses the hexagonal lattice of the paper; higher dimensions use the
    body-centred lattice (a Cartesian grid plus its copy shifted by half a
    cell). A small seeded jitter breaks co-spherical point sets.

    Returns
    -------
    (n, d) float
    """
    d = bbox.shape[1]
    if d == 2:
        steps = np.array([h0, h0 * np.sqrt(3) / 2])
        shifts = [np.zeros(2), np.array([h0 / 2, steps[1]])]
        steps = steps * [1, 2]
    else:
        a = h0 * 2 ** (1 / d)
        steps = np.full(d, a)
        shifts = [np.zeros(d), np.full(d, a / 2)]
    counts = np.floor(np.ptp(bbox, axis=0) / steps).astype(np.int64) + 2
    estimate = float(np.prod(counts.astype(float))) * len(shifts)
    if estimate > max_points:
        raise SizeError(
            f"h = {h0:.4g} is too small for this bounding box: the starting lattice "
            f"would have about {estimate:.3g} points, above max_points = {max_points:.3g}. "
            "Use a larger h, or pass a larger max_points= if the memory allows "
            "(about 1 kB per point)."
        )
    axes = [np.arange(c) * s for c, s in zip(counts, steps)]
    base = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    p = np.vstack([base + s for s in shifts]) + bbox[0]
    return p + JITTER * h0 * (rng.random(p.shape) - 0.5)


def fixed_points(domain, h, fixed_points, geps):
    """Feature points of the domain plus the user's, checked to lie inside."""
    d = domain.dim
    pf = [domain.feature_points(h)]
    if fixed_points is not None:
        user = as_points(fixed_points, d, "fixed_points")
        dist = domain(user)
        if (dist > geps).any():
            bad = user[dist > geps][0]
            raise GeometryError(
                f"fixed point {bad.tolist()} lies outside the domain (d = {dist.max():.3g}); "
                "fixed points must be inside or on the boundary"
            )
        pf.append(user)
    pf = np.vstack(pf).reshape(-1, d)
    if len(pf) == 0:
        return pf
    # Merge duplicates (e.g. a user point equal to a corner).
    scale = float(np.ptp(domain.bbox, axis=0).max())
    keys = np.round(pf / (1e-9 * scale)).astype(np.int64)
    return pf[np.sort(np.unique(keys, axis=0, return_index=True)[1])]


def initial_points(domain, size, h0, uniform, pfix, geps, rng, max_points):
    """Steps 1 and 2: the staggered lattice, kept inside, rejected by size."""
    p = lattice(domain.bbox, h0, rng=rng, max_points=max_points)
    p = p[domain.distance(p) < geps]
    if not uniform:
        hp = size(p)
        p = p[rng.random(len(p)) < (hp.min() / hp) ** domain.dim]
    if len(pfix):
        near = cKDTree(pfix).query(p, distance_upper_bound=0.5 * h0)[0]
        p = p[~np.isfinite(near)]
    if len(p) + len(pfix) < domain.dim + 1:
        raise GeometryError(
            f"the domain is empty at h = {h0:.4g}: fewer than {domain.dim + 1} lattice "
            "points fall inside the bounding box region where d < 0. Check the sign "
            "(negative inside) and the bbox, or use a smaller h."
        )
    return np.vstack([pfix, p])


