"""gmsh through its Python API: OCC geometry of the analytic cases, STL for files.

Shared by the gmsh rows (Delaunay + Netgen, HXT, 2-D Frontal-Delaunay) and by
the input surface of TetGen and pytetwild (:mod:`validation.tools.surface`).
gmsh runs single-threaded (``General.NumThreads = 1``) like every other tool.
"""

import math
import os
import tempfile
import time

import numpy as np

from ..cases import HOLE_R, TORUS_R, TORUS_r, read_nut

ELEMENT = {2: 2, 3: 4}  # gmsh element type of triangles and tetrahedra


def _occ(case):
    """Build the analytic shape in gmsh's OCC kernel."""
    import gmsh

    occ = gmsh.model.occ
    s = case.shape
    if s == "ball":
        occ.addSphere(0, 0, 0, 1.0)
    elif s == "cube":
        occ.addBox(0, 0, 0, 1, 1, 1)
    elif s == "cube-minus-ball":
        occ.cut([(3, occ.addBox(-1, -1, -1, 2, 2, 2))], [(3, occ.addSphere(0, 0, 0, HOLE_R))])
    elif s == "torus":
        occ.addTorus(0, 0, 0, TORUS_R, TORUS_r)
    elif s == "disk":
        occ.addDisk(0, 0, 0, 1.0, 1.0)
    elif s == "square-hole":
        occ.cut([(2, occ.addRectangle(-1, -1, 0, 2, 2))], [(2, occ.addDisk(0, 0, 0, HOLE_R, HOLE_R))])
    else:
        raise ValueError(f"no OCC model for {s!r}")
    occ.synchronize()


def _write_stl(path, points, triangles):
    with open(path, "w") as f:
        f.write("solid s\n")
        for a, b, c in points[triangles]:
            n = np.cross(b - a, c - a)
            n = n / (np.linalg.norm(n) or 1.0)
            f.write(f"facet normal {n[0]:.9g} {n[1]:.9g} {n[2]:.9g}\n outer loop\n")
            for v in (a, b, c):
                f.write(f"  vertex {v[0]:.17g} {v[1]:.17g} {v[2]:.17g}\n")
            f.write(" endloop\nendfacet\n")
        f.write("endsolid s\n")


def _from_stl(points, triangles):
    """A volume bounded by the given closed triangle surface, kept as it is.

    ``classifySurfaces`` splits the triangles into discrete surfaces at 40°
    creases; without ``createGeometry`` gmsh has no parametrization to remesh
    them with, so the volume mesh keeps exactly the input triangles (as TetGen
    does).
    """
    import gmsh

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "surface.stl")
        _write_stl(path, points, triangles)
        gmsh.merge(path)
    gmsh.model.mesh.classifySurfaces(40 * math.pi / 180, True, False)
    surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
    loop = gmsh.model.geo.addSurfaceLoop(surfaces)
    gmsh.model.geo.addVolume([loop])
    gmsh.model.geo.synchronize()


def _extract(dim):
    import gmsh

    tags, coords, _ = gmsh.model.mesh.getNodes()
    points = coords.reshape(-1, 3)
    index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    _, nodes = gmsh.model.mesh.getElementsByType(ELEMENT[dim])
    cells = index[nodes.astype(np.int64)].reshape(-1, dim + 1)
    return points[:, :dim].copy(), cells


def run(case, options, *, dim, geometry_from_file=False, surface=None):
    """Mesh ``case`` to dimension ``dim`` with gmsh ``options`` (name -> number).

    ``surface``, a pair ``(points (n, 3), triangles (m, 3))``, is meshed
    instead of the case (which may then be None), as the nut is.
    Returns ``(points, cells, seconds)``; the time covers building the geometry
    and ``gmsh.model.mesh.generate`` (gmsh meshes its own surface).
    """
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("surface" if case is None else case.name)
        t0 = time.perf_counter()
        if surface is not None:
            _from_stl(*surface)
        elif geometry_from_file:
            _from_stl(*read_nut())
        else:
            _occ(case)
        for name, value in options.items():
            gmsh.option.setNumber(name, value)
        gmsh.model.mesh.generate(dim)
        seconds = time.perf_counter() - t0
        points, cells = _extract(dim)
    finally:
        gmsh.finalize()
    return points, cells, seconds


def volume_options(size, algorithm3d, netgen):
    return {
        "Mesh.MeshSizeMax": size,
        "Mesh.MeshSizeFromCurvature": 0,
        "Mesh.MeshSizeFromPoints": 0,
        "Mesh.Algorithm": 6,  # Frontal-Delaunay surfaces
        "Mesh.Algorithm3D": algorithm3d,
        "Mesh.Optimize": 1,
        "Mesh.OptimizeNetgen": 1 if netgen else 0,
    }


def mesh_3d(case, size, *, algorithm3d, netgen, surface=None):
    """``surface``: ``(points, triangles)`` to mesh instead of the case (see :func:`run`)."""
    options = volume_options(size, algorithm3d, netgen)
    from_file = surface is not None or case.shape == "nut"
    points, cells, seconds = run(case, options, dim=3, geometry_from_file=from_file, surface=surface)
    name = "the surface" if surface is not None else "nut.ply"
    source = f"{name} as STL, classifySurfaces(40°), no createGeometry: input triangles kept" if from_file else "OCC kernel"
    return {
        "points": points,
        "cells": cells,
        "seconds": seconds,
        "options": {**options, "General.NumThreads": 1, "geometry": source},
    }
