"""gmsh 2-D Frontal-Delaunay (``Mesh.Algorithm = 6``)."""

from . import gmsh_common

LABEL = "gmsh Frontal-Delaunay"
PACKAGE = "gmsh"
LICENSE = "GPL-2.0-or-later (with linking exception)"
PARAMETER = "Mesh.MeshSizeMax"
FACTOR = 1.0


def initial(case, target_cells):
    return FACTOR * case.h


def rescale(value, ratio):
    return value * ratio ** (1 / 2)


def mesh(case, value, surface=None):
    options = {"Mesh.MeshSizeMax": value, "Mesh.MeshSizeFromCurvature": 0, "Mesh.MeshSizeFromPoints": 0, "Mesh.Algorithm": 6}
    points, cells, seconds = gmsh_common.run(case, options, dim=2)
    return {"points": points, "cells": cells, "seconds": seconds, "options": {**options, "geometry": "OCC kernel"}}
