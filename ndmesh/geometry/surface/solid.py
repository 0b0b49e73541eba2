"""The solid a triangle surface encloses, and the structures that measure it.

:func:`enclosed` decides how the sign of the distance is found. A clean
closed surface keeps ray parity along the grid lines, checked against the
pseudonormals (fast, and exact for a closed manifold). Where the two
disagree (self-intersections), or the shells overlap, or edges are
non-manifold, the solid is the region of winding number ≥ 1/2
(:class:`~.winding.WindingNumber`): faces that have that region on both
sides or on neither are dropped (they lie inside the solid or outside it),
the distance is to the faces that are left, and the sign comes from the
winding number where the pseudonormals can be wrong.
"""

import logging

import numpy as np

from ...errors import GeometryError
from .distance import ClosestPoints
from .grid import SurfaceGrid
from .winding import WindingNumber

log = logging.getLogger(__name__)


def enclosed(vertices, faces, normals, checks, *, grid, winding=None):
    """The boundary of the solid, its exact distance and its background grid.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Oriented outward, shell by shell (:func:`.topology.checked`).
    normals : (m, 3) float
        Unit face normals.
    checks : dict
        The report of :func:`.topology.checked`.
    grid : tuple
        ``(lower (3,) float, spacing float, shape (3,) int)`` of the grid.
    winding : bool or None
        True: always the winding number; False: refuse when ray parity is
        ambiguous; None: the winding number only then.

    Returns
    -------
    faces : (k, 3) int
        The faces that bound the solid.
    normals : (k, 3) float
    closest : ClosestPoints
    surface_grid : SurfaceGrid
    report : dict
        ``checks`` with ``sign``, ``interior_faces`` and, when ray parity
        was tried, ``ambiguous_nodes`` and ``odd_rays``.
    """
    v, (lower, dx, shape) = vertices, grid
    report = dict(checks, sign="ray parity", interior_faces=0)
    sg = None
    plain = not (checks["overlapping"] or checks["non_manifold_edges"])
    if winding is not True and (plain or winding is False):
        cp = ClosestPoints(v, faces, normals, spacing=dx)
        sg = SurfaceGrid(cp, v, faces, lower, dx, shape)
        report["ambiguous_nodes"], report["odd_rays"] = sg.ambiguous
        if sg.grid is not None:
            return faces, normals, cp, sg, report
        if winding is False:
            raise GeometryError(
                "inside and outside are ambiguous: ray parity and the surface normals "
                f"disagree at {sg.ambiguous[0]} grid nodes ({sg.ambiguous[1]} rays cross "
                "the surface an odd number of times): the surface intersects itself or "
                "its shells overlap. Leave winding=None to mesh the solid of winding "
                "number ≥ 1/2."
            )
    w = WindingNumber(v, faces)
    keep = solid_boundary(w, v, faces, normals)
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    keep &= np.isin(np.arange(len(keep)), first)  # one of each doubled face
    if not keep.any():
        raise GeometryError("the surface encloses nothing: no face has the solid "
                            "(winding number ≥ 1/2) on one side only")
    f, n = faces[keep], normals[keep]
    risky = ~clear_vertices(w, v, faces, normals)[f].all(axis=1)
    cp = ClosestPoints(v, f, n, spacing=dx)
    sg = SurfaceGrid(cp, v, f, lower, dx, shape, winding=w, risky=risky)
    report.update(sign="winding number", interior_faces=int((~keep).sum()),
                  uncertain_cells=int(sg.unsafe.sum()))
    log.info("surface: %s", note(report))
    return f, n, cp, sg, report


def solid_boundary(winding, vertices, faces, normals):
    """Faces with winding number ≥ 1/2 on exactly one side, ``(m,) bool``.

    The sides are probed a ten-thousandth of the face's size from its
    centroid.
    """
    t = vertices[faces]
    size = np.linalg.norm(t[:, 1:] - t[:, :1], axis=2).max(axis=1)
    c, off = t.mean(axis=1), 1e-4 * size[:, None] * normals
    w = winding(np.vstack([c - off, c + off]))
    behind, front = np.split(w >= 0.5, 2)
    return behind != front


def clear_vertices(winding, vertices, faces, normals):
    """Vertices with the solid just behind them and not just in front, ``(n,) bool``.

    A kept face with a vertex that is not clear crosses into the solid (at
    an intersection of shells): the pseudonormals near it can be wrong.
    """
    t = vertices[faces]
    size = np.linalg.norm(t[:, 1:] - t[:, :1], axis=2).max(axis=1)
    n = len(vertices)
    normal, reach = np.zeros((n, 3)), np.zeros(n)
    for k in range(3):
        np.add.at(normal, faces[:, k], normals)
        np.maximum.at(reach, faces[:, k], size)
    length = np.linalg.norm(normal, axis=1)
    normal /= np.where(length > 0, length, 1.0)[:, None]
    off = 1e-4 * reach[:, None] * normal
    behind, front = np.split(winding(np.vstack([vertices - off, vertices + off])) >= 0.5, 2)
    return behind & ~front & (length > 0)


def note(r):
    """One sentence on what the surface checks found and did."""
    parts = []
    if r["vertices_merged"] or r["faces_dropped"]:
        parts.append(f"repair merged {r['vertices_merged']} vertices and dropped "
                     f"{r['faces_dropped']} faces")
    if r["holes_closed"]:
        parts.append(f"repair closed {r['holes_closed']} holes")
    if r["shells"] > 1:
        parts.append(f"{r['shells']} shells ({r['overlapping']} overlapping pairs)")
    if r["non_manifold_edges"]:
        parts.append(f"{r['non_manifold_edges']} non-manifold edges")
    if r.get("ambiguous_nodes") or r.get("odd_rays"):
        parts.append("self-intersections (ray parity and the normals disagree at "
                     f"{r['ambiguous_nodes']} grid nodes)")
    if r["sign"] == "winding number":
        parts.append(f"meshed the solid of winding number ≥ 1/2; {r['interior_faces']} "
                     "faces inside it were dropped")
    return "; ".join(parts) if parts else "clean closed surface"
