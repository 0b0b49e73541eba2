"""One module per mesher, each with the same small interface.

Every tool module defines

* ``LABEL`` (the table's row name), ``PACKAGE`` (the import that must exist,
  ``None`` for ndmesh), ``LICENSE``, ``PARAMETER`` (what the size knob is);
* ``initial(case, target_cells) -> float``, the first size parameter;
* ``rescale(value, ratio) -> float``, the next one after a run gave
  ``ratio = cells / target_cells``;
* ``mesh(case, value, surface) -> dict`` with ``points``, ``cells``,
  ``seconds`` (the meshing call alone) and ``options`` (every option used).

The modules import their mesher inside ``mesh``; they run only in the worker
subprocess (:mod:`validation.worker`). TetGen (AGPL-3.0) is imported nowhere
else in the project.
"""

import importlib

TOOLS = {
    "ndmesh": "validation.tools.ndmesh_tool",
    "ndmesh-baseline": "validation.tools.ndmesh_baseline",
    "tetgen": "validation.tools.tetgen_tool",
    "pytetwild": "validation.tools.tetwild_tool",
    "gmsh-netgen": "validation.tools.gmsh_netgen",
    "gmsh-hxt": "validation.tools.gmsh_hxt",
    "gmsh-frontal": "validation.tools.gmsh_frontal",
    "triangle": "validation.tools.triangle_tool",
}
SURFACE_TOOLS = ("tetgen", "pytetwild")  # meshers that take the shared input surface


def load(name):
    """The tool module called ``name``."""
    if name not in TOOLS:
        raise ValueError(f"unknown tool {name!r}; choose from {sorted(TOOLS)}")
    return importlib.import_module(TOOLS[name])


def cells_per_volume(dim):
    """About how many ndmesh cells fill a unit volume at h = 1 (measured)."""
    return {2: 2.3, 3: 5.8, 4: 18.0}[dim]
