"""gmsh HXT (``Mesh.Algorithm3D = 10``) with gmsh's default optimizer."""

from . import gmsh_common

LABEL = "gmsh HXT"
PACKAGE = "gmsh"
LICENSE = "GPL-2.0-or-later (with linking exception)"
PARAMETER = "Mesh.MeshSizeMax"
FACTOR = 0.9


def initial(case, target_cells):
    return FACTOR * case.h


def rescale(value, ratio):
    return value * ratio ** (1 / 3)


def mesh(case, value, surface=None):
    return gmsh_common.mesh_3d(case, value, algorithm3d=10, netgen=False)
