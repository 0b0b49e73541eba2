"""Exceptions raised by ndmesh for bad input.

Every error a user can cause is an :class:`NdmeshError` (a ``ValueError``)
whose message says what to fix.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .checks import Checks


class NdmeshError(ValueError):
    """Base class for every ndmesh input error."""


class GeometryError(NdmeshError):
    """A distance function or geometry is malformed (NaN, wrong shape, empty)."""


class SizeError(NdmeshError):
    """The size function h is invalid, or too small for the memory guard."""


class MeshIOError(NdmeshError):
    """A file could not be read or written (unknown suffix, corrupt file)."""


class MissingDependencyError(NdmeshError, ImportError):
    """An optional dependency is not installed; the message names the extra."""


def require(module: str, extra: str) -> ModuleType:
    """Import an optional module or raise a message naming the pip extra.

    Parameters
    ----------
    module : str
        Module name, e.g. ``"pyvista"``.
    extra : str
        The ndmesh extra that installs it, e.g. ``"viz"``.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            f"{module} is required for this feature: pip install 'ndmesh[{extra}]'"
        ) from exc


class ConvergenceWarning(UserWarning):
    """The engine stopped at its iteration or time budget before converging."""


def _invalid_message(checks: Checks | str) -> str:
    if not hasattr(checks, "failures"):  # raised or warned with a plain message
        return str(checks)
    lines = checks.failures()
    return (
        f"the mesh failed {len(lines)} validity check{'s' if len(lines) > 1 else ''}:\n  "
        + "\n  ".join(lines)
        + "\nA finer h usually resolves features thinner than h; a coarser h can help "
        "when h is near the size of the smallest cells the domain allows. Pass "
        "strict=False to get the mesh back, flagged in mesh.info['checks'], instead "
        "of this error."
    )


class InvalidMeshError(NdmeshError):
    """A mesh failed the validity gate (:mod:`ndmesh.checks`).

    Attributes
    ----------
    checks : ndmesh.checks.Checks
        The record: which checks failed, how many offenders, where (``None``
        when the error was made from a plain message).
    """

    checks: Checks | None

    def __init__(self, checks: Checks | str) -> None:
        super().__init__(_invalid_message(checks))
        self.checks = None if isinstance(checks, str) or not hasattr(checks, "failures") else checks

    def __reduce__(self) -> tuple[Any, ...]:  # picklable despite the custom signature
        return type(self), (str(self) if self.checks is None else self.checks,)


class InvalidMeshWarning(UserWarning):
    """A mesh failed the validity gate and ``strict=False`` returned it anyway.

    ``warning.checks`` holds the :class:`ndmesh.checks.Checks` record
    (``None`` for ``warnings.warn("message", InvalidMeshWarning)``).
    """

    checks: Checks | None

    def __init__(self, checks: Checks | str) -> None:
        if hasattr(checks, "failures"):
            message = ("the mesh is invalid (strict=False returns it flagged in "
                       "mesh.info['checks']):\n  " + "\n  ".join(checks.failures()))
        else:
            message = str(checks)
        super().__init__(message)
        self.checks = None if isinstance(checks, str) or not hasattr(checks, "failures") else checks

    def __reduce__(self) -> tuple[Any, ...]:
        return type(self), (str(self) if self.checks is None else self.checks,)


class ArgumentError(NdmeshError):
    """An argument of :func:`ndmesh.generate` has the wrong type or lies out of range."""
