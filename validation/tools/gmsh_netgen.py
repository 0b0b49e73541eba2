"""gmsh Delaunay 3-D (``Mesh.Algorithm3D = 1``) with the Netgen optimizer."""

from . import gmsh_common

LABEL = "gmsh Delaunay+Netgen"
PACKAGE = "gmsh"
LICENSE = "GPL-2.0-or-later (with linking exception)"
PARAMETER = "Mesh.MeshSizeMax"
FACTOR = 0.9  # first MeshSizeMax, times h (measured: gives about ndmesh's count)


def initial(case, target_cells):
    return FACTOR * case.h


def rescale(value, ratio):
    return value * ratio ** (1 / 3)


def mesh(case, value, surface=None):
    return gmsh_common.mesh_3d(case, value, algorithm3d=1, netgen=True)
