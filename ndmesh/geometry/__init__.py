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
from .grid import Grid
from .implicit import Implicit
from .polygon import Polygon
from .primitives import Ball, Box, Cylinder, Ellipsoid, HalfSpace, Torus
from .surface import Surface
from .transform import Transformed

__all__ = [
    "Ball",
    "Box",
    "Cylinder",
    "Difference",
    "Ellipsoid",
    "Geometry",
    "Grid",
    "HalfSpace",
    "Implicit",
    "Intersection",
    "Polygon",
    "SmoothDifference",
    "SmoothIntersection",
    "SmoothUnion",
    "Surface",
    "Torus",
    "Transformed",
    "Union",
]
