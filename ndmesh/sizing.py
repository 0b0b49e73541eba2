"""Size functions h(x): the mesh size at each point.

``h`` is the mesh size: the spacing of the starting points (DistMesh's
``h0``), so edges come out about ``h`` long in 2-D, ``1.2·h`` in 3-D and
``1.4·h`` in 4-D (see ``docs/sizing.md``). The engine accepts a float
(uniform size) or a callable ``h(points) -> (n,)`` giving the local mesh
size in the same sense, in absolute units. :func:`as_size_function` turns
either into a checked callable plus the smallest size, which sets the
lattice spacing.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from .errors import SizeError

SizeFunction = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""A size function: ``h(points (n, d) float) -> (n,) float``, the local mesh size."""


class Uniform:
    """The constant size function ``h(x) = h0``."""

    def __init__(self, h0):
        self.h0 = float(h0)

    def __call__(self, p):
        return np.full(len(p), self.h0)


def _values(fh, p):
    """``fh(p)`` as a float array ``(n,)``, its shape checked."""
    try:
        v = np.asarray(fh(p), dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise SizeError(f"the size function h(points) failed on (n, d) points: {exc}") from exc
    if v.shape == () or v.shape == (1,):
        v = np.full(len(p), float(v.reshape(-1)[0]))
    if v.shape != (len(p),):
        raise SizeError(f"h(points) must return shape ({len(p)},), got {v.shape}")
    return v


def _refused(v, p):
    raise SizeError(
        f"h(points) must be positive and finite inside the domain; "
        f"it gave {v} at {np.asarray(p).tolist()}"
    )


class DomainSize:
    """A callable size ``h`` that counts only inside the domain, as in the paper.

    Values are checked where the domain's distance is below ``geps``; a point
    further out whose value is not positive and finite (the paper's sizes
    grow from a hole's boundary and are negative inside it) takes the value
    at its projection onto the boundary. Outside values never reach the mesh:
    the loop asks for sizes at its points and at midpoints of its bars.

    Parameters
    ----------
    fh : callable
        ``fh(points (n, d)) -> (n,)``.
    domain : Geometry
    geps : float
        The inside tolerance.
    """

    def __init__(self, fh, domain, geps):
        self.fh, self.domain, self.geps = fh, domain, float(geps)

    def __call__(self, p):
        with np.errstate(all="ignore"):  # outside values may be nonsense; they are replaced
            v = _values(self.fh, p)
        bad = ~(np.isfinite(v) & (v > 0))
        if bad.any():
            idx = np.flatnonzero(bad)
            inside = self.domain.distance(p[idx]) < self.geps
            if inside.any():
                _refused(v[idx[inside][0]], p[idx[inside][0]])
            x = self.domain.project(p[idx], steps=6)
            w = _values(self.fh, x)
            if not (np.isfinite(w) & (w > 0)).all():
                k = int(np.flatnonzero(~(np.isfinite(w) & (w > 0)))[0])
                _refused(w[k], x[k])
            v[idx] = w
        return v


def _inside_samples(domain, per_axis, rng, samples):
    """A grid and random points of ``domain.bbox``, those with distance < 0; ``(k, d)``."""
    bbox = domain.bbox
    d = bbox.shape[1]
    axes = [np.linspace(lo, hi, per_axis) for lo, hi in bbox.T]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    probe = np.vstack([grid, bbox[0] + rng.random((samples, d)) * np.ptp(bbox, axis=0)])
    return probe[domain.distance(probe) < 0]


def smallest_size(size, domain, *, samples=4096, seed=0, starts=16, steps=40):
    """The smallest value of ``size`` inside ``domain``: coarse samples, then refined.

    The domain's feature points, a grid and random points of its box that
    lie inside are sampled; around the ``starts`` smallest values a compass
    search (``2d`` directions, the radius halved when nothing improves) walks
    down for ``steps`` steps, staying inside. A point source between the
    samples is found to within rounding: a cone ``0.005 + 0.3 |x - c|`` on a
    4 x 4 square gives 0.005, where the samples alone gave 0.0153.

    Parameters
    ----------
    size : callable
        ``size(points (n, d)) -> (n,)``, positive inside.
    domain : Geometry

    Returns
    -------
    float
    """
    bbox = domain.bbox
    d = bbox.shape[1]
    rng = np.random.default_rng(seed)
    per_axis = max(2, int(round(samples ** (1 / d))))
    x = np.vstack([domain.corners().reshape(-1, d), _inside_samples(domain, per_axis, rng, samples)])
    if len(x) == 0:
        return float(size(domain.bbox.mean(axis=0, keepdims=True))[0])
    v = size(x)
    order = np.argsort(v, kind="stable")[:starts]
    best, score = x[order], v[order]
    radius = np.full(len(best), float(np.ptp(bbox, axis=0).max()) / per_axis)
    dirs = np.vstack([np.eye(d), -np.eye(d)])
    for _ in range(steps):
        cand = (best[:, None, :] + radius[:, None, None] * dirs[None]).reshape(-1, d)
        vc = np.full(len(cand), np.inf)
        ok = domain.distance(cand) < 0
        vc[ok] = size(cand[ok])
        vc = vc.reshape(len(best), len(dirs))
        k = vc.argmin(axis=1)
        gain = vc[np.arange(len(k)), k] < score
        best[gain] = cand.reshape(len(best), len(dirs), d)[gain, k[gain]]
        score[gain] = vc[gain, k[gain]]
        radius[~gain] /= 2
    return float(min(score.min(), v.min()))


def as_size_function(h, domain, *, geps=1e-3, samples=4096, seed=0):
    """Return ``(size, h_min, is_uniform)`` for a float or callable ``h``.

    Parameters
    ----------
    h : float or callable
        The mesh size, or ``h(points (n, d)) -> (n,)``, which needs to be
        positive only inside the domain (see :class:`DomainSize`). A callable
        with an ``h_min`` attribute gives its smallest value itself; else it
        is found by :func:`smallest_size`.
    domain : Geometry
        Where ``h`` counts.
    geps : float
        The inside tolerance, times the smallest size (``Settings.geps``).
    """
    if callable(h):
        rough = DomainSize(h, domain, 0.0)
        given = getattr(h, "h_min", None)
        h0 = float(given) if given is not None else smallest_size(rough, domain, samples=samples, seed=seed)
        if not (np.isfinite(h0) and h0 > 0):
            raise SizeError(f"the smallest size inside the domain must be positive, got {h0}")
        return DomainSize(h, domain, geps * h0), h0, False
    try:
        h0 = float(h)
    except (TypeError, ValueError) as exc:
        raise SizeError(f"h must be a positive number or a callable, got {h!r}") from exc
    if not np.isfinite(h0) or h0 <= 0:
        raise SizeError(f"h must be positive and finite, got {h0}")
    return Uniform(h0), h0, True


# -- graded sizes on a background grid ---------------------------------------------
class GridSize:
    """A size function stored at the nodes of a regular grid, multilinear between.

    Points outside the grid take the value at the nearest grid point.

    Parameters
    ----------
    values : (n1, ..., nd) float
        Sizes at the nodes ``lower + i * spacing``.
    lower : (d,) float
    spacing : float
    """

    def __init__(self, values, lower, spacing):
        self.values = np.asarray(values, dtype=np.float64)
        self.lower = np.asarray(lower, dtype=np.float64)
        self.spacing = float(spacing)

    def __call__(self, p):
        from scipy import ndimage

        n = np.array(self.values.shape) - 1
        u = np.clip((np.asarray(p, dtype=np.float64) - self.lower) / self.spacing, 0, n)
        return ndimage.map_coordinates(self.values, u.T, order=1, prefilter=False)


def gradient_limited(points, sizes, bbox, *, h_max, grading=0.3, spacing=None,
                     max_nodes=300_000):
    """The largest size below ``h_max`` and the point sizes with ``|∇h| ≤ grading``.

    ``h(x) = min(h_max, min_i sizes_i + g |x − points_i|)``, evaluated at the
    nodes of a background grid by passing the nearest source from node to
    node until nothing improves (a Dijkstra-like sweep with exact Euclidean
    cones), and interpolated multilinearly. The cone slope is
    ``g = grading / sqrt(d)``: then every partial derivative of the
    interpolant is at most ``g`` and ``|∇h| ≤ grading`` holds everywhere.

    Parameters
    ----------
    points : (k, d) float
        Where the size is prescribed.
    sizes : (k,) float
        The sizes there (values above ``h_max`` do nothing).
    bbox : (2, d) float
        Box the size function must cover.
    h_max : float
        The size far from every point.
    grading : float
        Bound on ``|∇h|``.
    spacing : float, optional
        Grid spacing; by default half the smallest size, coarsened to keep
        at most ``max_nodes`` nodes.

    Returns
    -------
    GridSize
    """
    pts = np.asarray(points, dtype=np.float64)
    hs = np.asarray(sizes, dtype=np.float64).reshape(-1)
    box = np.asarray(bbox, dtype=np.float64)
    d = box.shape[1]
    if pts.shape != (len(hs), d) or not (np.isfinite(hs).all() and (hs > 0).all()):
        raise SizeError(f"points must be (k, {d}) with k positive finite sizes")
    if not (h_max > 0 and grading > 0):
        raise SizeError(f"h_max and grading must be positive, got {h_max} and {grading}")
    hs = np.minimum(hs, h_max)
    ext = np.ptp(box, axis=0)
    if spacing is None:
        smallest = hs.min() if len(hs) else h_max
        spacing = max(smallest / 2, float(np.prod(ext) / max_nodes) ** (1 / d))
    n = np.ceil(ext / spacing).astype(np.int64) + 3
    lower = box[0] - spacing
    g = grading / np.sqrt(d)
    x = np.stack(np.meshgrid(*[lower[k] + spacing * np.arange(n[k]) for k in range(d)],
                             indexing="ij"), -1)
    src = np.zeros(x.shape)
    h0 = np.full(x.shape[:-1], np.inf)
    if len(hs):
        node = np.clip(np.round((pts - lower) / spacing).astype(np.int64), 0, n - 1)
        cone = hs + g * np.linalg.norm(x[tuple(node.T)] - pts, axis=1)
        order = np.argsort(-cone)  # the smallest cone per node is written last
        src[tuple(node[order].T)] = pts[order]
        h0[tuple(node[order].T)] = hs[order]
    val = h0 + g * np.linalg.norm(x - src, axis=-1)
    # Jump flooding (strides n/2, n/4, ..., 1) spreads the sources fast; unit
    # passes until nothing improves then make H_i <= H_j + g·spacing exact for
    # all neighbours, which bounds every partial derivative by g.
    jumps = [1 << k for k in range(int(np.log2(max(n.max(), 2))), 0, -1)]
    for stride in itertools.chain(jumps, itertools.repeat(1)):
        changed = False
        for axis in range(d):
            for step in (stride, -stride):
                s_n, h_n = np.roll(src, step, axis=axis), np.roll(h0, step, axis=axis)
                v_n = h_n + g * np.linalg.norm(x - s_n, axis=-1)
                better = v_n < val
                if better.any():
                    changed = True
                    src[better], h0[better], val[better] = s_n[better], h_n[better], v_n[better]
        if stride == 1 and not changed:
            break
    return GridSize(np.minimum(val, h_max), lower, spacing)


# -- sizes from a surface --------------------------------------------------------------
FACET_EDGE = 1.7  # the longest edges of boundary facets, times the size (corpus, uniform h: p90 1.6; graded
# icospheres at their nominal density: p90 1.54-1.58, and the longest facets decide the Hausdorff distance)


def _thickness(surface, points, normals, t_max):
    """Distance from each surface point to the far side, along the inward normal.

    Sphere tracing with the signed distance: step by ``|d|`` (at least a
    quarter grid cell and 5 % of the way so far, so grazing rays stay cheap)
    until the ray leaves the solid; ``t_max`` where it does not within
    ``t_max``.
    """
    step = 0.25 * surface.spacing
    t = np.full(len(points), 2 * step)
    out = np.full(len(points), t_max)
    todo = np.arange(len(points))
    while len(todo):
        d = surface.distance(points[todo] - t[todo, None] * normals[todo])
        left = d >= 0
        out[todo[left]] = t[todo[left]]
        t[todo] += np.maximum(np.maximum(-d, step), 0.05 * t[todo])
        todo = todo[~left & (t[todo] < t_max)]
    return out


def surface_size(surface, h, *, tolerance=0.05, sharp=0.5, layers=3, h_min=None,
                 grading=0.3):
    """A size function graded from the shape of a :class:`~ndmesh.Surface`.

    The size is ``h`` far from the surface and smaller where the surface asks
    for it, then gradient-limited (:func:`gradient_limited`):

    * the mesh's boundary facets have edges up to about ``L = 1.7·size``
      (``FACET_EDGE``); across a crease of angle θ between face normals such
      a facet deviates by about ``(L/2) tan(θ/2)`` from the surface, and on a
      curved surface of curvature κ ≈ θ / ℓ (ℓ: the distance between the two
      face centroids) its centre sags by ``ρ² κ / 2`` (ρ ≈ L/√3, its
      circumradius): both are kept below ``tolerance · h``;
    * along sharp feature edges (beyond the surface's ``feature_angle``),
      which are kept exactly, the size is ``sharp · h``;
    * where the solid is thin, at least ``layers`` cells span its thickness
      (measured along the inward normal).

    Parameters
    ----------
    surface : Surface
    h : float
        The largest size.
    tolerance : float
        Allowed deviation of the mesh boundary from the surface, times ``h``
        (``math.inf``: no grading by curvature or creases).
    sharp : float
        Size along feature edges, times ``h`` (1: none).
    layers : float
        Cells across the thickness of thin parts.
    h_min : float, optional
        The smallest size; default ``h / 3``.
    grading : float
        Bound on ``|∇h|``.

    Returns
    -------
    GridSize
        Callable ``h(points (n, 3)) -> (n,)``.
    """
    from .geometry.surface.distance import triangle_samples
    from .geometry.surface.features import edge_angles

    h = float(h)
    h_min = h / 3 if h_min is None else float(h_min)
    if not (0 < h_min <= h and tolerance > 0 and sharp > 0 and layers > 0):
        raise SizeError("surface_size needs 0 < h_min <= h and positive tolerance, sharp, layers")
    v, f = surface.vertices, surface.faces
    edges, pairs, angle = edge_angles(v, f, surface.normals)
    centroid = v[f].mean(axis=1)
    ell = np.linalg.norm(centroid[pairs[:, 0]] - centroid[pairs[:, 1]], axis=1)
    theta = np.radians(np.maximum(angle, 1e-6))
    size = np.minimum(2 * tolerance * h / np.tan(theta / 2),
                      np.sqrt(6 * tolerance * h * ell / theta)) / FACET_EDGE
    size[angle > surface.feature_angle] = sharp * h
    s = surface.spacing
    # Where several creases meet, the spread of the face normals at the vertex
    # (twice the largest angle to their mean) acts as the crease angle.
    n = surface.normals
    mean = np.zeros_like(v)
    for k in range(3):
        np.add.at(mean, f[:, k], n)
    mean /= np.maximum(np.linalg.norm(mean, axis=1), 1e-300)[:, None]
    spread = np.zeros(len(v))
    for k in range(3):
        np.maximum.at(spread, f[:, k], np.arccos(np.clip((mean[f[:, k]] * n).sum(1), -1, 1)))
    vsize = 2 * tolerance * h / np.tan(np.clip(spread, 1e-9, np.pi / 2 - 1e-9)) / FACET_EDGE
    vsize[surface.feature_edges.ravel()] = sharp * h  # kept exactly: no sag to bound
    pts, hs = [v[vsize < h]], [vsize[vsize < h]]
    for a, b, he in zip(v[edges[:, 0]], v[edges[:, 1]], size):
        if he < h:
            k = max(int(np.ceil(np.linalg.norm(b - a) / s)), 1)
            pts.append(a + np.linspace(0, 1, k + 1)[:, None] * (b - a))
            hs.append(np.full(k + 1, he))
    samples, owner, _ = triangle_samples(v[f], s)
    thick = _thickness(surface, samples, surface.normals[owner], layers * h) / layers
    pts.append(samples[thick < h])
    hs.append(thick[thick < h])
    pts, hs = np.vstack(pts), np.concatenate(hs)
    return gradient_limited(pts, np.clip(hs, h_min, h), surface.bbox, h_max=h, grading=grading)
