"""What the surface benchmark measures on a tetrahedral mesh of a surface file.

Every measure compares a mesh ``points (n, 3)``, ``cells (m, 4)`` with the
:class:`ndmesh.Surface` read from the file (its solid: after the winding
number has dropped interior faces, for dirty input):

* validity (:func:`measured`): :func:`ndmesh.checks.validity` with the
  surface as the domain (oriented, closed, inside and on the surface to
  1e-3·h), after the cells are :func:`turned` the way round the mesh's total
  volume says;
* :func:`volume_error`: the mesh volume over :attr:`Surface.volume`, minus 1;
* :func:`hausdorff`: the symmetric Hausdorff distance between the mesh's
  boundary triangles and the surface's :attr:`~ndmesh.Surface.solid_faces`.
  Both are sampled so that every point of either lies within about
  ``spacing`` of a sample (:func:`triangle_points`: vertices and edges
  included); each sample's distance to the other side is exact
  (point to triangle: ``Surface.closest_points`` one way,
  :class:`~ndmesh.geometry.surface.distance.ClosestPoints` on the mesh
  boundary the other);
  The same distance where the surface is smooth: over the samples whose
  closest input face, and the input faces closest to the corners of the
  mesh facet of the sample (or closest to it), all have a curvature radius
  of at least ``SMOOTH·h`` (:func:`face_radii`; a crease within h counts as
  curvature, so the input is not smooth near its feature edges, whose
  distance :func:`feature_hausdorff` measures). There chords of the mesh's
  edges can keep within 0.05·h of the input;
* :func:`feature_hausdorff`: how far the surface's feature edges
  (``Surface.feature_edges``, normals more than ``feature_angle`` apart) are
  from the mesh's boundary edges, and the Hausdorff distance between them and
  the mesh's creases (boundary edges sharp by the same rule); and the false
  creases: those where the input's normals at the closest points of the two
  facets' centroids differ by less than ``feature_angle`` (a crease across a
  bend tighter than the facets is the bend, not a false one).
"""

import numpy as np
from scipy.spatial import cKDTree

from ndmesh import quality
from ndmesh.checks import validity
from ndmesh.geometry.surface.distance import ClosestPoints
from ndmesh.geometry.surface.features import sharp_edges
from ndmesh.simplices import boundary_facets, compacted, signed_volumes
from validation.fidelity import distance_to_surface

SPACING = 1 / 8  # sample spacing of the distances, times h
# times h: the input is smooth where its curvature radius is at least this (within
# h, on one patch); chords of 1.2·h on a radius of 4·h sag by 0.045·h
SMOOTH = 4.0


def turned(points, cells):
    """``(points, cells)`` without unused points, cells reversed when the total volume is negative.

    TetGen and gmsh orient cells the other way round from ndmesh; a global
    turn keeps the cells that are really inverted inverted.
    """
    p, c = compacted(np.asarray(points, float), np.asarray(cells, np.int64))
    if signed_volumes(p, c).sum() < 0:
        c = c[:, [1, 0, 2, 3]]
    return p, c


def _normals(points, facets):
    t = points[facets]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]


def triangle_points(points, facets, spacing, *, owners=False):
    """Samples ``(s, 3)`` of the triangles, in rows parallel to each one's longest edge
    (and with ``owners``, the triangle of each, ``(s,) int``).

    The rows are at most ``spacing`` apart, from the longest edge to the
    opposite vertex, and so are the points along each row, so every point of
    a triangle lies within about ``spacing`` of a sample and a sliver gets
    few: about area / spacing² + perimeter / spacing of them.
    """
    t = np.asarray(points, float)[facets]
    m = np.arange(len(t))
    edge = np.linalg.norm(t[:, [1, 2, 0]] - t, axis=2)  # edge k runs from corner k to k + 1
    k = edge.argmax(axis=1)
    a, b, c, length = t[m, k], t[m, (k + 1) % 3], t[m, (k + 2) % 3], edge[m, k]
    height = np.linalg.norm(np.cross(b - a, c - a), axis=1) / np.maximum(length, 1e-300)
    rows = np.ceil(height / spacing).astype(np.int64) + 1
    tri = np.repeat(m, rows)
    u = (np.arange(tri.size) - np.repeat(np.cumsum(rows) - rows, rows)) / np.maximum(rows[tri] - 1, 1)
    start = a[tri] + u[:, None] * (c[tri] - a[tri])
    end = b[tri] + u[:, None] * (c[tri] - b[tri])
    n = np.ceil((1 - u) * length[tri] / spacing).astype(np.int64) + 1
    row = np.repeat(np.arange(tri.size), n)
    w = (np.arange(row.size) - np.repeat(np.cumsum(n) - n, n)) / np.maximum(n[row] - 1, 1)
    x = start[row] + w[:, None] * (end[row] - start[row])
    return (x, tri[row]) if owners else x


def face_radii(surface, h):
    """The input's curvature radius round each of its solid faces, ``(f,)`` (``inf`` if flat).

    The smallest centroid distance over normal angle (radians) to the faces
    whose centroids are within ``h``, across feature edges too (a crease of
    angle θ at distance δ gives δ/θ): on a finely tessellated sphere of
    radius R, R; within h of a 30° crease, at most 2·h.
    """
    v, f = surface.vertices, surface.solid_faces
    normal, centre = _normals(v, f), v[f].mean(axis=1)
    i, j = cKDTree(centre).query_pairs(h, output_type="ndarray").reshape(-1, 2).T
    angle = np.arccos(np.clip((normal[i] * normal[j]).sum(axis=1), -1.0, 1.0))
    ratio = np.linalg.norm(centre[i] - centre[j], axis=1) / np.maximum(angle, 1e-300)
    out = np.full(len(f), np.inf)
    np.minimum.at(out, i, ratio)
    np.minimum.at(out, j, ratio)
    return out


def segment_points(points, edges, spacing):
    """Points along the segments ``edges (k, 2)``, at most ``spacing`` apart, ends included."""
    return _pieces(points, edges, spacing)[0]


def _pieces(points, edges, spacing):
    """The segments cut into pieces of at most ``spacing``: ``(q (s, 3), pieces (r, 2))``."""
    p0, p1 = points[edges[:, 0]], points[edges[:, 1]]
    n = np.maximum(1, np.ceil(np.linalg.norm(p1 - p0, axis=1) / spacing)).astype(np.int64)
    k = np.repeat(np.arange(len(edges)), n + 1)
    start = np.cumsum(n + 1) - (n + 1)
    t = (np.arange(k.size) - np.repeat(start, n + 1)) / np.repeat(n, n + 1)
    j = np.flatnonzero(np.isin(np.arange(k.size), start + n, invert=True))  # not an edge's last
    return p0[k] + t[:, None] * (p1[k] - p0[k]), np.c_[j, j + 1]


def _to_segments(x, points, edges, spacing):
    """Exact distance ``(n,)`` from ``x`` to the segments (to the nearest pieces' centroids)."""
    return distance_to_surface(x, *_pieces(points, edges, spacing))


def hausdorff(points, facets, surface, *, spacing, smooth=None):
    """Symmetric Hausdorff distance between the triangles ``(points, facets)`` and ``surface``.

    Parameters
    ----------
    points : (n, 3) float
    facets : (f, 3) int
        The mesh's boundary triangles.
    surface : ndmesh.Surface
    spacing : float
        Every point of either surface lies within ``spacing`` of a sample.
    smooth : (f,) bool, optional
        The solid faces where the input is smooth (see :func:`face_radii`). A
        sample counts where its closest input face and those closest to the
        corners of its mesh facet (the facet closest to it, for a sample of
        the input) are all smooth: the facet's chords span smooth input.

    Returns
    -------
    dict
        ``hausdorff`` and its halves ``mesh_to_input`` and ``input_to_mesh``;
        with ``smooth``, also ``smooth`` (the same over the samples on or
        closest to smooth faces, 0 where none is) and ``smooth_area`` (their
        share of the input's area).
    """
    points = np.asarray(points, float)
    x, host = triangle_points(points, facets, spacing, owners=True)
    q, face = surface.closest_points(x)
    gap_x = np.linalg.norm(x - q, axis=1)
    y, owner = triangle_points(surface.vertices, surface.solid_faces, spacing, owners=True)
    edges = np.linalg.norm(points[facets[:, [1, 2, 0]]] - points[facets], axis=2).max(axis=1)
    # the k-d tree's own samples only speed the exact search up: about one per edge length
    near = ClosestPoints(points, facets, _normals(points, facets), spacing=max(spacing, np.median(edges)))
    gap_y, _, nearest = near.query(y)[:3]
    to_input, to_mesh = float(gap_x.max()), float(gap_y.max())
    out = {"hausdorff": max(to_input, to_mesh), "mesh_to_input": to_input, "input_to_mesh": to_mesh}
    if smooth is not None:
        under = np.zeros(len(points), bool)  # mesh vertices whose closest input face is smooth
        corners = np.unique(facets)
        under[corners] = smooth[surface.closest_points(points[corners])[1]]
        flat = under[facets].all(axis=1)  # mesh facets with all three corners over smooth input
        both = np.r_[gap_x[smooth[face] & flat[host]], gap_y[smooth[owner] & flat[nearest]], 0.0]
        v, f = surface.vertices, surface.solid_faces
        area = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
        out.update(smooth=float(both.max()), smooth_area=float(area[smooth].sum() / area.sum()))
    return out


def feature_hausdorff(points, facets, surface, *, spacing):
    """Distances between the surface's feature edges and the mesh's boundary edges.

    A boundary edge is a crease when the normals of its two triangles differ
    by more than ``surface.feature_angle``, the rule of ``Surface.feature_edges``.

    Returns
    -------
    dict or None
        None when the surface has no feature edge; else ``input_to_edges``
        (the farthest feature point from every boundary edge: a feature the
        mesh has no edge along), ``hausdorff`` between the features and the
        creases with its halves ``input_to_mesh`` (a feature lost or
        rounded) and ``mesh_to_input`` (a crease the input does not have),
        ``inf`` when the mesh has no crease, ``sharp_edges`` (how many
        creases), ``false_creases`` (how many are false, see the module) and
        ``false_to_input`` (how far they reach from the features, 0 if none).
    """
    points = np.asarray(points, float)
    feature, v = surface.feature_edges, surface.vertices
    if not len(feature):
        return None
    normals = _normals(points, facets)
    edges, pairs, sharp = sharp_edges(points, facets, normals, angle=surface.feature_angle)
    x = segment_points(v, feature, spacing)
    out = {"input_to_edges": float(_to_segments(x, points, edges, spacing).max()), "sharp_edges": int(sharp.sum()),
           "false_creases": 0, "false_to_input": 0.0}
    if not sharp.any():
        return dict(out, hausdorff=float("inf"), input_to_mesh=float("inf"), mesh_to_input=float("inf"))
    creases = edges[sharp]
    to_mesh = float(_to_segments(x, points, creases, spacing).max())
    to_input = float(_to_segments(segment_points(points, creases, spacing), v, feature, spacing).max())
    out.update(hausdorff=max(to_mesh, to_input), input_to_mesh=to_mesh, mesh_to_input=to_input)
    face = surface.closest_points(points[facets[pairs[sharp].ravel()]].mean(axis=1))[1].reshape(-1, 2)
    n_in = _normals(v, surface.solid_faces)[face]
    false = (n_in[:, 0] * n_in[:, 1]).sum(axis=1) > np.cos(np.radians(surface.feature_angle))
    if false.any():
        y = segment_points(points, creases[false], spacing)
        out.update(false_creases=int(false.sum()), false_to_input=float(_to_segments(y, v, feature, spacing).max()))
    return out


def volume_error(points, cells, reference):
    """Mesh volume over ``reference``, minus 1 (cells of either orientation)."""
    return float(np.abs(signed_volumes(np.asarray(points, float), cells)).sum() / reference - 1)


def measured(points, cells, surface, *, h):
    """Every measure of one mesh, a JSON-ready dict (distances in the model's units)."""
    p, c = turned(points, cells)
    record = validity(p, c, surface, h=h)
    facets = boundary_facets(c)
    spacing = SPACING * h
    lo, _ = quality.min_max_dihedral(p, c)
    return {
        "cells": len(c),
        "valid": record.valid,
        "failed": [f"{k.name} {k.count}" + (f" (up to {k.worst:.2g}·h)" if k.worst else "")
                   for k in record.ran() if not k.ok],
        "min_dihedral": float(lo.min()),
        "q_mean": float(quality.radius_ratio(p, c).mean()),
        "volume_error": volume_error(p, c, surface.volume),
        "fidelity": hausdorff(p, facets, surface, spacing=spacing, smooth=face_radii(surface, h) >= SMOOTH * h),
        "features": feature_hausdorff(p, facets, surface, spacing=spacing),
    }
