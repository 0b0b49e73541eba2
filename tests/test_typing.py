"""The public API carries type hints (PEP 561), and the package says so with ``py.typed``."""

import inspect
import pathlib
import types
import typing

import pytest

import ndmesh
from ndmesh import io, quality
from ndmesh.checks import Checks
from ndmesh.quality import report
from ndmesh.slicing import Slice

ROOT = pathlib.Path(__file__).parent.parent


def _functions(module):
    return [getattr(module, n) for n in module.__all__ if inspect.isfunction(getattr(module, n))]


def _methods(cls):
    return [f for n, f in vars(cls).items() if inspect.isfunction(f) and not n.startswith("_")]


PUBLIC = [
    ndmesh.generate,
    *_functions(io),
    *_functions(quality),
    report.rich_table, report.histograms, report.picture, report.write_text,
    ndmesh.Mesh.__init__, *_methods(ndmesh.Mesh), ndmesh.Mesh.dim.fget,
    quality.QualityReport.__init__, *_methods(quality.QualityReport),
    ndmesh.Settings.for_dim, ndmesh.Settings.replace,
    ndmesh.InvalidMeshError.__init__, ndmesh.InvalidMeshWarning.__init__,
    ndmesh.errors.require,
]
# Names the annotations use that load only when needed (TYPE_CHECKING imports).
LAZY = {
    "Checks": Checks,
    "Slice": Slice,
    "meshio": types.SimpleNamespace(Mesh=object),
    "pyvista": types.SimpleNamespace(UnstructuredGrid=object),
    "rich": types.SimpleNamespace(table=types.SimpleNamespace(Table=object)),
}


@pytest.mark.parametrize("f", PUBLIC, ids=lambda f: f.__qualname__)
def test_public_callables_are_annotated_and_the_hints_resolve(f):
    sig = inspect.signature(f)
    bare = [n for n, p in sig.parameters.items() if n not in ("self", "cls") and p.annotation is p.empty]
    assert bare == [], f"{f.__qualname__}: parameters without a type hint: {bare}"
    assert sig.return_annotation is not sig.empty, f"{f.__qualname__} has no return type"
    hints = typing.get_type_hints(f, localns=LAZY)
    assert "return" in hints


def test_the_array_hints_say_numpy_arrays():
    hints = typing.get_type_hints(ndmesh.Mesh)
    assert "float64" in str(hints["points"]) and "int64" in str(hints["cells"])
    assert "ndarray" in str(typing.get_type_hints(quality.radius_ratio)["return"])


def test_py_typed_is_shipped_as_package_data():
    assert (ROOT / "ndmesh" / "py.typed").is_file()
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[tool.setuptools.package-data]", 1)[1].split("\n[", 1)[0]
    assert '"py.typed"' in section


def _geometry_api():
    from ndmesh.geometry.base import Geometry

    classes = [ndmesh.Ball, ndmesh.Box, ndmesh.HalfSpace, ndmesh.Ellipsoid, ndmesh.Cylinder,
               ndmesh.Torus, ndmesh.Polygon, ndmesh.Grid, ndmesh.Surface, ndmesh.Extrusion,
               ndmesh.Revolution, ndmesh.Implicit]
    out = [f for n, f in vars(Geometry).items() if inspect.isfunction(f) and not n.startswith("_")]
    out += [Geometry.__call__, Geometry.__or__, Geometry.__and__, Geometry.__sub__]
    out += [c.__init__ for c in classes] + [ndmesh.Grid.from_geometry, ndmesh.Surface.from_file]
    out += [getattr(c, m) for c in classes for m in ("distance", "gradient") if m in vars(c)]
    return out


@pytest.mark.parametrize("f", _geometry_api(), ids=lambda f: f.__qualname__)
def test_the_geometry_api_is_annotated_and_the_hints_resolve(f):
    from ndmesh.geometry import csg, features, grouping, transform

    sig = inspect.signature(f)
    bare = [n for n, p in sig.parameters.items()
            if n not in ("self", "cls") and p.kind is not p.VAR_KEYWORD and p.annotation is p.empty]
    assert bare == [], f"{f.__qualname__}: parameters without a type hint: {bare}"
    assert sig.return_annotation is not sig.empty, f"{f.__qualname__} has no return type"
    lazy = {**vars(csg), **vars(features), **vars(grouping), **vars(transform)}
    assert "return" in typing.get_type_hints(f, localns=lazy)
