"""The input surface shared by the surface-input meshers (TetGen, pytetwild).

Analytic shapes: gmsh's Frontal-Delaunay surface mesh of the OCC model at
edge length ``SURFACE_FACTOR · h``, every vertex on the exact surface,
corners and feature edges included. The nut: the file's own triangles.
Both tools get exactly the same triangles.
"""

import time

import numpy as np

from ..cases import read_nut
from . import gmsh_common

SURFACE_FACTOR = 1.0  # input surface edge length, times the case's h
LABEL = "input surface"
PACKAGE = None


def make(case):
    """The input surface of ``case``: a dict with ``points (n, 3)``, ``triangles (m, 3)``, ``options``."""
    if case.shape == "nut":
        points, tri = read_nut()
        return {"points": points, "triangles": tri, "seconds": 0.0, "options": {"source": "nut.ply as shipped"}}
    import gmsh

    size = SURFACE_FACTOR * case.h
    options = {"Mesh.MeshSizeMax": size, "Mesh.MeshSizeFromCurvature": 0, "Mesh.MeshSizeFromPoints": 0, "Mesh.Algorithm": 6}
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(case.name + "-surface")
        t0 = time.perf_counter()
        gmsh_common._occ(case)
        for name, value in options.items():
            gmsh.option.setNumber(name, value)
        gmsh.model.mesh.generate(2)
        seconds = time.perf_counter() - t0
        points, tri = gmsh_common._extract(2)
        points = gmsh.model.mesh.getNodes()[1].reshape(-1, 3)  # keep z
    finally:
        gmsh.finalize()
    from ndmesh.simplices import compacted

    points, tri = compacted(points, tri)
    tri = _outward(case, points, tri)
    source = f"gmsh OCC surface mesh, Frontal-Delaunay, MeshSizeMax = {SURFACE_FACTOR:g}·h"
    return {"points": points, "triangles": tri, "seconds": seconds, "options": {**options, "source": source}}


def _outward(case, points, tri):
    """Each triangle oriented so its normal points out of the domain (by the exact gradient)."""
    from ..cases import domain

    a, b, c = (points[tri[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    outward = domain(case).gradient((a + b + c) / 3)
    flip = np.einsum("ij,ij->i", normal, outward) < 0
    tri = tri.copy()
    tri[flip] = tri[flip][:, ::-1]
    return tri
