"""Starting points of the DistMesh loop: the lattice, its rejection, fixed points.

Steps 1 and 2 of the paper: a staggered lattice fills the bounding box, the
points outside the domain go, and a size function thins the rest; the
domain's feature points and the user's fixed points join them.
"""

import numpy as np
from scipy.spatial import cKDTree

from ..errors import GeometryError, SizeError
from ..geometry.grouping import Feature
from ..geometry.points import as_points, distinct
from . import boundary2d

JITTER = 0.02  # lattice jitter, times h: breaks the lattice's co-sphericity
EMPTY_SPAN = 1e6  # an h this many times the bbox's extent is refused (no lattice to build)
SIZE_SAMPLES = 4096  # grid points of the bbox at which checked_size samples a size callable


def _steps(d, h0):
    """The lattice's cell steps ``(d,)`` and the shifts of its copies (see :func:`lattice`)."""
    if d == 2:
        steps = np.array([h0, h0 * np.sqrt(3) / 2])
        return steps * [1, 2], [np.zeros(2), np.array([h0 / 2, steps[1]])]
    a = h0 * 2 ** (1 / d)
    return np.full(d, a), [np.zeros(d), np.full(d, a / 2)]


def cell_counts(bbox, h0):
    """The lattice's cell counts per axis ``(d,)`` as floats (inf where they overflow)."""
    steps, _ = _steps(bbox.shape[1], h0)
    with np.errstate(over="ignore"):  # a tiny h: inf, refused by the callers
        return np.floor(np.ptp(bbox, axis=0) / steps) + 2


def kept_fraction(bbox, h0, size, samples=SIZE_SAMPLES):
    """The mean of ``(h0 / max(size, h0))**d`` over a grid of ``bbox``: the share
    of the lattice at ``h0`` that :func:`thinned` keeps for ``size``, on average."""
    d = bbox.shape[1]
    n = max(2, int(round(samples ** (1 / d))))
    axes = [lo + (np.arange(n) + 0.5) * (hi - lo) / n for lo, hi in bbox.T]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    return float(np.mean((h0 / np.maximum(size(x), h0)) ** d))


def checked_size(bbox, h0, max_points, size=None):
    """The lattice's cell counts per axis ``(d,)``, or SizeError when the lattice at
    ``h0`` would have more than ``max_points`` points.

    With a size callable, the points counted are those :func:`thinned` keeps
    (``∫ (h0 / size)^d`` over the box, from :func:`kept_fraction`), about
    what the graded lattice (:mod:`.graded`) keeps; it refuses on its own
    before a level of its blocks would be more than ``max_points``.

    The pipeline asks first, before the domain's features are sampled: they
    grow as ``1/h^(d-1)``, the lattice as ``1/h^d``, so a size that passes
    here cannot make the features blow up the memory either.
    """
    span = float(np.ptp(bbox, axis=0).max())
    if h0 > EMPTY_SPAN * span:  # the lattice's steps and points would overflow near 1e308
        raise GeometryError(
            f"the domain is empty at h = {h0:.4g}: h is more than {EMPTY_SPAN:.0e} times the "
            f"bounding box's extent ({span:.3g}); use an h smaller than the domain"
        )
    counts = cell_counts(bbox, h0)
    with np.errstate(over="ignore", invalid="ignore"):  # inf counts: refused below
        estimate = float(np.prod(counts)) * 2
        if size is not None:
            estimate *= kept_fraction(bbox, h0, size)
    if not estimate <= max_points:
        what = "the starting lattice" if size is None else "the starting lattice, thinned by the size,"
        raise SizeError(
            f"h = {h0:.4g} is too small for this bounding box: {what} "
            f"would have about {estimate:.3g} points, above max_points = {max_points:.3g}. "
            "Use a larger h, or pass a larger max_points= if the memory allows "
            "(about 1 kB per point)."
        )
    return counts.astype(np.int64)


def lattice(bbox, h0, *, rng, max_points, with_levels=False):
    """Staggered starting points filling ``bbox`` at density ``1/h0^d``.

    2-D uses the hexagonal lattice of the paper; higher dimensions use the
    body-centred lattice (a Cartesian grid plus its copy shifted by half a
    cell). A small seeded jitter breaks co-spherical point sets.

    Returns
    -------
    (n, d) float
        The points.
    (n,) int
        With ``with_levels``: the coarsest level L at which each point still
        belongs to the same lattice scaled by ``2**L`` (see :func:`levels`).
    """
    d = bbox.shape[1]
    steps, shifts = _steps(d, h0)
    counts = checked_size(bbox, h0, max_points)
    axes = [np.arange(c) for c in counts]
    index = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    base = index * steps
    p = np.vstack([base + s for s in shifts]) + bbox[0]
    p += JITTER * h0 * (rng.random(p.shape) - 0.5)
    if not with_levels:
        return p
    return p, levels(np.vstack([2 * index, 2 * index + 1]))


def levels(doubled, max_level=12):
    """Coarsest sub-lattice level of each staggered-lattice point.

    ``doubled (n, d) int`` holds twice the cell index of a grid point and twice
    plus one for a shifted point. The lattice scaled by ``2**L`` consists of
    the points whose doubled indices are all 0, or all ``2**L``, modulo
    ``2**(L+1)``; these sub-lattices nest, so a size function can thin the
    lattice level by level and keep it locally regular.
    """
    lev = np.zeros(len(doubled), dtype=np.int64)
    for L in range(1, max_level + 1):
        r = doubled % 2 ** (L + 1)
        lev[(r == 0).all(axis=1) | (r == 2**L).all(axis=1)] = L
    return lev


def thinned(hp, h0, lev, d, rng):
    """Mask of lattice points kept for the size ``hp (n,)``, level by level.

    A point of level L is kept when the size asks for spacing ``<= h0 2**L``;
    at the finest level a point still needs, it is kept with the probability
    that makes the density ``(h0 / hp)**d`` exact on average.
    """
    r = np.log2(np.maximum(hp / h0, 1.0))
    f = np.floor(r)
    prob = (2 ** (-d * r) - 2 ** (-d * (f + 1))) / (2 ** (-d * f) - 2 ** (-d * (f + 1)))
    return (lev > f) | ((lev == f) & (rng.random(len(hp)) < prob))


def fixed_points(domain, h, fixed_points, geps):
    """The domain's features plus the user's points, checked to lie inside.

    Returns ``(points (k, d), labels (k,) int, features)``: the fixed points,
    the id of the :class:`~ndmesh.geometry.grouping.Feature` each samples, and
    the list of features (``domain.features(h)``, the user's points appended
    as one more of dimension 0).
    """
    d = domain.dim
    features = list(domain.features(h))
    if fixed_points is not None:
        user = as_points(fixed_points, d, "fixed_points")
        dist = domain(user)
        if (dist > geps).any():
            bad = user[dist > geps][0]
            raise GeometryError(
                f"fixed point {bad.tolist()} lies outside the domain (d = {dist.max():.3g}); "
                "fixed points must be inside or on the boundary"
            )
        features.append(Feature(len(features), 0, user))
    pf = np.vstack([np.empty((0, d))] + [f.points for f in features])
    labels = np.concatenate([np.zeros(0, dtype=np.int64)] + [np.full(len(f.points), f.id) for f in features])
    if len(pf) == 0:
        return pf, labels, features
    # Merge duplicates (e.g. a user point equal to a corner).
    keep = distinct(pf, float(np.ptp(domain.bbox, axis=0).max()))
    return pf[keep], labels[keep], features


def initial_points(domain, size, h0, uniform, pfix, geps, rng, max_points, covered=None):
    """Steps 1 and 2: the staggered lattice, kept inside, thinned by size.

    Thinning keeps whole coarser sub-lattices where h is large (see
    :func:`thinned`) instead of the paper's independent random rejection, so
    graded meshes start locally regular and settle in fewer iterations; for
    a size callable only the points it may keep are built
    (:func:`~.graded.graded_points`), the full lattice for a number. The
    points within half the local size of a fixed point go, and those
    ``covered(p)`` marks (:meth:`~ndmesh.geometry.base.Geometry.fixed_cover`).
    The inside tolerance ``geps`` is given at ``h0`` and scales with the
    local size.
    """
    if uniform:
        p = lattice(domain.bbox, h0, rng=rng, max_points=max_points)
        dist = domain(p)  # the checked call: finite values of the right shape
        p, dist = p[dist < geps], dist[dist < geps]
    else:
        from .graded import graded_points  # built on this module's lattice

        p, dist = graded_points(domain, size, h0, geps, rng, max_points)
    on = boundary2d.boundary_points(domain, size, h0, pfix, geps) if domain.dim == 2 else None
    if on is not None:  # the boundary gets its own points (:mod:`.boundary2d`)
        p = np.vstack([on, p[dist < -boundary2d.BAND * size(p)]])
    if len(pfix):  # the points within half the local size of a fixed point go
        half = np.full(len(p), 0.5 * h0) if uniform else 0.5 * size(p)
        near = cKDTree(pfix).query(p, distance_upper_bound=float(half.max(initial=0)))[0]
        p = p[~(near < half)]
    if covered is not None:
        p = p[~covered(p)]
    if len(p) + len(pfix) < domain.dim + 1:
        raise GeometryError(
            f"the domain is empty at h = {h0:.4g}: fewer than {domain.dim + 1} lattice "
            "points fall inside the bounding box region where d < 0. Check the sign "
            "(negative inside) and the bbox, or use a smaller h."
        )
    return np.vstack([pfix, p])


FACE_SAMPLES = 16  # points per axis on each face of the bounding box


def contained(domain, geps):
    """GeometryError when the domain reaches out of its bounding box.

    The box's faces, sampled on a grid, must lie outside the domain or on
    its surface (distance >= -geps): else the mesh would end at the box
    instead of the surface, silently.
    """
    lo, hi = domain.bbox
    d = len(lo)
    axes = [np.linspace(a, b, FACE_SAMPLES) for a, b in zip(lo, hi)]
    faces = []
    for k in range(d):
        grid = np.stack(np.meshgrid(*(axes[:k] + axes[k + 1:]), indexing="ij"), -1).reshape(-1, d - 1)
        for side in (lo[k], hi[k]):
            faces.append(np.insert(grid, k, side, axis=1))
    x = np.vstack(faces)
    dist = domain(x)
    if (dist < -geps).any():
        i = int(np.argmin(dist))
        raise GeometryError(
            f"the domain reaches out of its bounding box: at {x[i].tolist()}, on the box, the "
            f"distance is {dist[i]:.3g} (inside); give a bbox that contains the whole domain"
        )
