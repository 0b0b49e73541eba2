"""Skip a test whose optional dependency is missing, naming the ndmesh extra that brings it.

With a core-only install (``pip install .``) every test that needs an extra
skips with a reason such as ``needs matplotlib: the viz extra (pip install
'ndmesh[viz]')``, instead of failing.
"""

import pytest

# The module each extra brings, as in pyproject.toml's optional-dependencies.
EXTRAS = {
    "matplotlib": "viz",
    "pyvista": "viz",
    "tetgen": "validate",
    "pytetwild": "validate",
    "gmsh": "validate",
    "triangle": "validate",
    "h5py": "xdmf",
    "skfem": "test",
    "hypothesis": "test",
    "mkdocs": "docs",
    "igl": "fast",
    "shull": "shull",
}


def reason(module):
    """The skip reason for a missing ``module``: it names the extra."""
    extra = EXTRAS[module]
    return f"needs {module}: the {extra} extra (pip install 'ndmesh[{extra}]')"


def needs(module, **kwargs):
    """``pytest.importorskip(module)`` with a reason naming the extra; returns the module."""
    return pytest.importorskip(module, reason=reason(module), **kwargs)
