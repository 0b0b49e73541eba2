"""Checks of the arguments of :func:`ndmesh.generate`, before any of them reaches numpy.

One function per argument takes the value the caller gave and returns it
normalised (numpy integers become ``int``, numbers ``float``), or raises an
:class:`~ndmesh.errors.NdmeshError` subclass whose message names the
argument, says what is allowed and repeats what was given. :func:`checked`
runs them all; :func:`ndmesh.generate` calls it first.

==================  =====================================================  ==============
argument            allowed                                                error
==================  =====================================================  ==============
``h``               a positive finite real number, or a callable           SizeError
``fixed_points``    None, or a finite real ``(k, d)`` array                GeometryError
``seed``            an int ≥ 0 (numpy ints too) or a numpy Generator       ArgumentError
``max_iter``        None, or an int ≥ 1                                    ArgumentError
``time_limit``      None, or a positive finite real number (seconds)       ArgumentError
``callback``        None, or a callable                                    ArgumentError
``stage_callback``  None, or a callable                                    ArgumentError
``max_points``      an int ≥ 1                                             ArgumentError
``slivers``         True or False                                          ArgumentError
``min_dihedral``    None, or a real number strictly between 0 and 70 (°)   ArgumentError
``strict``          True or False                                          ArgumentError
==================  =====================================================  ==============

``bool`` and ``numpy.bool_`` are never numbers here, and strings are never
parsed: ``h="0.2"`` is an error, not 0.2. The module is pure: nothing is
printed, logged or changed.
"""

import math
import numbers

import numpy as np

from .errors import ArgumentError, GeometryError, SizeError

# Sliver removal aims at a minimum dihedral angle strictly inside this range
# (degrees); the regular tetrahedron's is 70.5, so no mesh reaches 70.
MIN_DIHEDRAL_RANGE = (0.0, 70.0)


def _shown(value, limit=60):
    """``repr(value)`` cut to ``limit`` characters, with its type."""
    text = repr(value)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return f"{text} ({type(value).__name__})"


def _is_bool(value):
    return isinstance(value, (bool, np.bool_))


def _is_int(value):
    return isinstance(value, numbers.Integral) and not _is_bool(value)


def _is_real(value):
    return isinstance(value, numbers.Real) and not _is_bool(value)


def _integer(value, name, *, low, error=ArgumentError):
    if not _is_int(value):
        raise error(f"{name} must be an integer >= {low}, got {_shown(value)}")
    value = int(value)
    if value < low:
        raise error(f"{name} must be an integer >= {low}, got {value}")
    return value


def _positive(value, name, *, error=ArgumentError, what="a positive finite number"):
    if not _is_real(value):
        raise error(f"{name} must be {what}, got {_shown(value)}")
    x = float(value)
    if not (math.isfinite(x) and x > 0):
        raise error(f"{name} must be {what}, got {x}")
    return x


def h_value(h):
    """The mesh size h: a positive finite real number, or a callable.

    Parameters
    ----------
    h : float or callable
        A callable ``h(points (n, d)) -> (n,)`` is returned as it is (its
        values are checked where it is evaluated, :mod:`ndmesh.sizing`).

    Returns
    -------
    float or callable

    Examples
    --------
    >>> h_value(0.25)
    0.25
    """
    if callable(h):
        return h
    return _positive(
        h, "h", error=SizeError,
        what="a positive finite edge length (a real number, not a string) or a callable h(points)",
    )


def fixed_points_value(fixed_points, d):
    """None, or the points as a new C-contiguous ``(k, d)`` float64 array.

    Parameters
    ----------
    fixed_points : (k, d) array_like of real, or None
        A single point may be given as a ``(d,)`` sequence; ``[]`` is no point.
    d : int
        The domain's dimension.

    Returns
    -------
    (k, d) float64 or None
    """
    if fixed_points is None:
        return None
    try:
        a = np.asarray(fixed_points)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise GeometryError(
            f"fixed_points must be a (k, {d}) array of real numbers, got {_shown(fixed_points)}"
        ) from exc
    if a.dtype.kind not in "iuf":
        raise GeometryError(
            f"fixed_points must be a (k, {d}) array of real numbers, got an array of dtype {a.dtype}"
        )
    if a.size == 0:
        return np.empty((0, d))
    if a.ndim == 1 and a.size == d:
        a = a.reshape(1, d)
    if a.ndim != 2 or a.shape[1] != d:
        raise GeometryError(
            f"fixed_points must have shape (k, {d}) for this {d}-D domain, got {a.shape}"
        )
    a = np.array(a, dtype=np.float64, order="C", copy=True)
    if not np.isfinite(a).all():
        row = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
        raise GeometryError(
            f"fixed_points must be finite; row {row} is {a[row].tolist()}"
        )
    return a


def seed_value(seed):
    """A non-negative integer (returned as ``int``) or a ``numpy.random.Generator`` (as it is).

    Examples
    --------
    >>> seed_value(np.int64(3))
    3
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if not _is_int(seed):
        raise ArgumentError(
            f"seed must be a non-negative integer or a numpy.random.Generator, got {_shown(seed)}"
        )
    return _integer(seed, "seed", low=0)


def max_iter_value(max_iter):
    """None (the engine's default for the dimension) or an integer ≥ 1."""
    return None if max_iter is None else _integer(max_iter, "max_iter", low=1)


def time_limit_value(time_limit):
    """None (no limit) or a positive finite number of seconds, as ``float``."""
    if time_limit is None:
        return None
    return _positive(time_limit, "time_limit", what="None or a positive finite number of seconds")


def callback_value(callback):
    """None or a callable, returned as it is."""
    if callback is not None and not callable(callback):
        raise ArgumentError(
            f"callback must be None or a callable taking an IterationState, got {_shown(callback)}"
        )
    return callback


def stage_callback_value(stage_callback):
    """None or a callable, returned as it is."""
    if stage_callback is not None and not callable(stage_callback):
        raise ArgumentError(
            "stage_callback must be None or a callable taking a stage name, "
            f"got {_shown(stage_callback)}"
        )
    return stage_callback


def max_points_value(max_points):
    """An integer ≥ 1: the guard on the size of the starting lattice."""
    return _integer(max_points, "max_points", low=1)


def _flag(value, name):
    """True or False (``numpy.bool_`` too), returned as ``bool``."""
    if not _is_bool(value):
        raise ArgumentError(f"{name} must be True or False, got {_shown(value)}")
    return bool(value)


def slivers_value(slivers):
    """True or False (``numpy.bool_`` too), returned as ``bool``."""
    return _flag(slivers, "slivers")


def strict_value(strict):
    """True or False (``numpy.bool_`` too), returned as ``bool``."""
    return _flag(strict, "strict")


def min_dihedral_value(min_dihedral):
    """None (the dimension's default) or degrees strictly inside :data:`MIN_DIHEDRAL_RANGE`."""
    if min_dihedral is None:
        return None
    lo, hi = MIN_DIHEDRAL_RANGE
    what = f"None or a number of degrees strictly between {lo:g} and {hi:g}"
    if not _is_real(min_dihedral):
        raise ArgumentError(f"min_dihedral must be {what}, got {_shown(min_dihedral)}")
    x = float(min_dihedral)
    if not lo < x < hi:  # NaN fails too
        raise ArgumentError(f"min_dihedral must be {what}, got {x}")
    return x


def checked(
    d,
    h,
    *,
    fixed_points=None,
    seed=0,
    max_iter=None,
    time_limit=None,
    callback=None,
    stage_callback=None,
    max_points=5_000_000,
    slivers=True,
    min_dihedral=None,
    strict=True,
):
    """Every argument of :func:`ndmesh.generate` after the domain, checked and normalised.

    Parameters
    ----------
    d : int
        The domain's dimension (``domain.dim``, already checked).
    h, fixed_points, seed, max_iter, time_limit, callback, stage_callback, max_points, slivers, min_dihedral, strict
        As for :func:`ndmesh.generate`, with the same defaults.

    Returns
    -------
    dict
        The same keys, with the values returned by the ``*_value`` functions.

    Raises
    ------
    SizeError, GeometryError, ArgumentError
        The first bad argument, in the order of the signature.

    Examples
    --------
    >>> checked(2, 0.1, seed=np.int32(7))["seed"]
    7
    """
    return {
        "h": h_value(h),
        "fixed_points": fixed_points_value(fixed_points, d),
        "seed": seed_value(seed),
        "max_iter": max_iter_value(max_iter),
        "time_limit": time_limit_value(time_limit),
        "callback": callback_value(callback),
        "stage_callback": stage_callback_value(stage_callback),
        "max_points": max_points_value(max_points),
        "slivers": slivers_value(slivers),
        "min_dihedral": min_dihedral_value(min_dihedral),
        "strict": strict_value(strict),
    }


__all__ = [
    "MIN_DIHEDRAL_RANGE",
    "callback_value",
    "checked",
    "fixed_points_value",
    "h_value",
    "max_iter_value",
    "max_points_value",
    "min_dihedral_value",
    "seed_value",
    "slivers_value",
    "stage_callback_value",
    "strict_value",
    "time_limit_value",
]
