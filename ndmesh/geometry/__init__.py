"""Signed distance functions (negative inside) and their CSG combinations."""

from .base import Geometry
from .csg import (
    Difference,
    Intersection,
    SmoothDifference,
    SmoothIntersection,
    SmoothUnion,
    Union,
)
from .implicit import Implicit
from .polygon import Polygon
from .primitives import Ball, Box, Cylinder, Ellipsoid, HalfSpace, Torus
from .sweeps import Extrusion, Revolution
from .transform import Transformed


def __getattr__(name):
    # Grid and Surface need scipy.ndimage and scipy.spatial: they load on first use.
    if name == "Grid":
        from .grid import Grid

        return Grid
    if name == "Surface":
        from .surface import Surface

        return Surface
    raise AttributeError(f"module 'ndmesh.geometry' has no attribute {name!r}")

__all__ = [
    "Ball",
    "Box",
    "Cylinder",
    "Difference",
    "Ellipsoid",
    "Extrusion",
    "Geometry",
    "Grid",
    "HalfSpace",
    "Implicit",
    "Intersection",
    "Polygon",
    "Revolution",
    "SmoothDifference",
    "SmoothIntersection",
    "SmoothUnion",
    "Surface",
    "Torus",
    "Transformed",
    "Union",
]
