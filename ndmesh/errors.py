"""Exceptions raised by ndmesh for bad input.

Every error a user can cause is an :class:`NdmeshError` (a ``ValueError``)
whose message says what to fix.
"""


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


def require(module, extra):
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
