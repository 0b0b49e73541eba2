"""Sampling of sharp 1-D features (edges, rims) at a target spacing ``h``.

A feature curve is a map ``t ∈ [0, 1] -> (d,)``; it is sampled so that
consecutive points are about ``h`` apart, where ``h`` is a number or a size
function ``h(points) -> (n,)`` (absolute edge lengths). With a size function
the points follow the arc length weighted by ``1/h``.
"""

import numpy as np

from ..errors import SizeError

_FINE = 256  # sub-intervals used to integrate 1/h along a curve


def _h_values(h, x):
    """``h`` evaluated at ``x (k, d)``, checked positive and finite, ``(k,)``."""
    if callable(h):
        v = np.asarray(h(x), dtype=np.float64)
        if v.shape in ((), (1,), (len(x), 1)):
            v = np.broadcast_to(v.reshape(-1), (len(x),))
        if v.shape != (len(x),):
            raise SizeError(
                f"the size function returned shape {v.shape}, expected ({len(x)},)"
            )
    else:
        try:
            v = np.full(len(x), float(h))
        except (TypeError, ValueError) as exc:
            raise SizeError(f"h must be a positive number or a callable, got {h!r}") from exc
    if not (np.isfinite(v).all() and (v > 0).all()):
        raise SizeError("the edge length h must be positive and finite on the features")
    return v


def sample_curve(curve, length, h, *, closed=False):
    """Points along a curve at spacing about ``h``.

    Parameters
    ----------
    curve : callable
        ``curve(t)`` maps ``t (k,)`` in ``[0, 1]`` to points ``(k, d)``.
    length : float
        Arc length of the curve (its speed is assumed constant).
    h : float or callable
        Target spacing, or ``h(points) -> (k,)``.
    closed : bool
        A closed curve (``curve(0) == curve(1)``) gets at least 3 points and
        no duplicate end point; an open one keeps both end points.

    Returns
    -------
    (k, d) float
    """
    t_fine = np.linspace(0.0, 1.0, _FINE + 1)
    inv = 1.0 / _h_values(h, curve(t_fine))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * length / _FINE)])
    n = max(round(cum[-1]), 3 if closed else 1)
    t = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, t_fine)
    return curve(t[:-1] if closed else t)


def sample_segment(a, b, h):
    """Points on the segment from ``a (d,)`` to ``b (d,)``, end points included."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return sample_curve(
        lambda t: a + t[:, None] * (b - a), float(np.linalg.norm(b - a)), h
    )
