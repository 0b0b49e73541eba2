"""ndmesh: DistMesh-style simplex meshes in 2-D, 3-D and 4-D.

>>> import ndmesh
>>> mesh = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.2)
>>> mesh.dim
2
"""

import logging

from .errors import GeometryError, MeshIOError, NdmeshError, SizeError
from .geometry import *  # noqa: F401,F403
from .geometry import __all__ as _geometry_all
from .mesh import Mesh

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"


def __getattr__(name):
    # Heavier parts load on first use so `import ndmesh` stays cheap.
    if name == "generate":
        from .engine import generate

        return generate
    if name in ("read", "write"):
        from . import io

        return getattr(io, name)
    if name in ("quality", "report"):  # submodules: ndmesh.quality.summary(mesh)
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'ndmesh' has no attribute {name!r}")


__all__ = [
    "generate",
    "read",
    "write",
    "Mesh",
    "NdmeshError",
    "GeometryError",
    "SizeError",
    "MeshIOError",
    *_geometry_all,
]
