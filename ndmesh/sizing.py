"""Size functions h(x): the target edge length at each point.

The engine accepts a float (uniform size) or a callable ``h(points) -> (n,)``
giving absolute edge lengths. :func:`as_size_function` turns either into a
checked callable plus the smallest size, which sets the lattice spacing.
"""

import numpy as np

from .errors import SizeError


class Uniform:
    """The constant size function ``h(x) = h0``."""

    def __init__(self, h0):
        self.h0 = float(h0)

    def __call__(self, p):
        return np.full(len(p), self.h0)


def _checked(fh, p):
    try:
        v = np.asarray(fh(p), dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise SizeError(f"the size function h(points) failed on (n, d) points: {exc}") from exc
    if v.shape == () or v.shape == (1,):
        v = np.full(len(p), float(v.reshape(-1)[0]))
    if v.shape != (len(p),):
        raise SizeError(f"h(points) must return shape ({len(p)},), got {v.shape}")
    if not np.isfinite(v).all() or (v <= 0).any():
        bad = p[~(np.isfinite(v) & (v > 0))][0]
        raise SizeError(
            f"h(points) must be positive and finite everywhere in the bounding box; "
            f"it gave {v[~(np.isfinite(v) & (v > 0))][0]} at {bad.tolist()}"
        )
    return v


def as_size_function(h, bbox, *, samples=4096, seed=0):
    """Return ``(size, h_min_estimate, is_uniform)`` for a float or callable ``h``.

    Parameters
    ----------
    h : float or callable
        Target edge length, or ``h(points (n, d)) -> (n,)``.
    bbox : (2, d) float
        Box used to estimate the smallest size of a callable ``h``.
    """
    if callable(h):
        d = bbox.shape[1]
        rng = np.random.default_rng(seed)
        per_axis = max(2, int(round(samples ** (1 / d))))
        axes = [np.linspace(lo, hi, per_axis) for lo, hi in bbox.T]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
        probe = np.vstack([grid, bbox[0] + rng.random((samples, d)) * np.ptp(bbox, axis=0)])
        values = _checked(h, probe)
        return (lambda p: _checked(h, p)), float(values.min()), False
    try:
        h0 = float(h)
    except (TypeError, ValueError) as exc:
        raise SizeError(f"h must be a positive number or a callable, got {h!r}") from exc
    if not np.isfinite(h0) or h0 <= 0:
        raise SizeError(f"h must be positive and finite, got {h0}")
    return Uniform(h0), h0, True
