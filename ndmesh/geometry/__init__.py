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
from .primitives import Ball, Box
from .transform import Transformed

__all__ = [
    "Geometry",
    "Ball",
    "Box",
    "Union",
    "Intersection",
    "Difference",
    "SmoothUnion",
    "SmoothIntersection",
    "SmoothDifference",
    "Transformed",
]
