"""ndmesh: DistMesh-style simplex meshes in 2-D, 3-D and 4-D.

>>> import ndmesh
>>> mesh = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.2)
>>> mesh.dim
2
"""

import logging
from typing import TYPE_CHECKING, Any

from .errors import (
    ConvergenceWarning,
    GeometryError,
    InvalidMeshError,
    InvalidMeshWarning,
    MeshIOError,
    NdmeshError,
    SizeError,
)
from .geometry import (  # noqa: F401  (listed in __all__ through _geometry_all)
    Ball,
    Box,
    Cylinder,
    Difference,
    Ellipsoid,
    Extrusion,
    Geometry,
    HalfSpace,
    Implicit,
    Intersection,
    Polygon,
    Revolution,
    SmoothDifference,
    SmoothIntersection,
    SmoothUnion,
    Torus,
    Transformed,
    Union,
)
from .geometry import __all__ as _geometry_all
from .mesh import Mesh
from .settings import Settings

if TYPE_CHECKING:  # what the lazy names below are, for type checkers (PEP 561: py.typed)
    from .geometry import Grid, Surface
    from .io import read, write
    from .pipeline import generate

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"


# Heavier parts load on first use so `import ndmesh` stays cheap.
_SUBMODULES = {
    "checks": ".checks",
    "distmesh": ".distmesh",
    "improve": ".improve",
    "io": ".io",
    "quality": ".quality",
    "report": ".quality.report",
    "simplices": ".simplices",
    "sizing": ".sizing",
    "slivers": ".improve.slivers",
    "tags": ".tags",
}


def __getattr__(name: str) -> Any:
    import importlib

    if name == "generate":
        from .pipeline import generate

        return generate
    if name in ("Grid", "Surface"):  # they need scipy.spatial and scipy.ndimage
        from . import geometry

        return getattr(geometry, name)
    if name in ("read", "write"):
        from . import io

        return getattr(io, name)
    if name in _SUBMODULES:  # ndmesh.quality.summary(mesh), ndmesh.slivers.remove(...)
        return importlib.import_module(_SUBMODULES[name], __name__)
    raise AttributeError(f"module 'ndmesh' has no attribute {name!r}")


__all__ = [
    "generate",
    "read",
    "write",
    "Mesh",
    "Settings",
    "ConvergenceWarning",
    "InvalidMeshError",
    "InvalidMeshWarning",
    "NdmeshError",
    "GeometryError",
    "SizeError",
    "MeshIOError",
    *_geometry_all,
]
