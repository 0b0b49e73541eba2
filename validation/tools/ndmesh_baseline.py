"""The distmeshnd-style baseline: ndmesh with sliver removal off (``slivers=False``)."""

from . import ndmesh_tool

LABEL = "ndmesh slivers=False (distmeshnd-style)"
PACKAGE = None
LICENSE = "MIT"
PARAMETER = "h"
initial, rescale = ndmesh_tool.initial, ndmesh_tool.rescale


def mesh(case, value, surface=None):
    return ndmesh_tool.mesh(case, value, surface, options={"slivers": False})
