"""Sharp features of a triangle surface: feature edges, corners, curves, patches.

An edge is a feature edge when the normals of its two faces differ by more
than the feature angle. Feature edges chain into curves that run from corner
to corner (or round a closed loop). A corner is a vertex where one or three
or more feature edges meet, or where a curve turns by more than the feature
angle. The patches are the connected regions of faces between feature edges.
"""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..features import polyline, sample_curve
from ..points import kd_tree
from .topology import edge_table, face_adjacency, face_areas

# A corner absorbs a point along the surface, not one across a thin wall: the
# segment to it is within SAME_SIDE of its length of the surface and their
# normals (round a vertex: the faces' mean) agree within 60° (SAME_NORMAL).
SAME_SIDE, SAME_NORMAL = 0.25, 0.5


def edge_angles(vertices, faces, normals):
    """Every edge, its two faces and the angle between their normals.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Closed and manifold.
    normals : (m, 3) float
        Unit face normals.

    Returns
    -------
    edges : (e, 2) int
    pairs : (e, 2) int
        The two faces of each edge.
    angle : (e,) float
        Degrees; 0 where the surface is flat.
    """
    _, uniq, _ = edge_table(faces, len(vertices))
    pairs, _ = face_adjacency(faces, len(vertices))  # in edge id order, like uniq
    cos = np.einsum("ij,ij->i", normals[pairs[:, 0]], normals[pairs[:, 1]])
    return uniq, pairs, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def sharp_edges(vertices, faces, normals, *, angle):
    """Feature edges: the face normals across them differ by more than ``angle``.

    Returns
    -------
    edges : (e, 2) int
        All edges.
    pairs : (e, 2) int
        The two faces of each edge.
    sharp : (e,) bool
    """
    edges, pairs, a = edge_angles(vertices, faces, normals)
    return edges, pairs, a > angle


def patches(faces, pairs, sharp):
    """Patch id of every face ``(m,)``: faces connected across smooth edges."""
    m = len(faces)
    smooth = pairs[~sharp]
    graph = coo_matrix((np.ones(len(smooth)), (smooth[:, 0], smooth[:, 1])), shape=(m, m))
    return connected_components(graph, directed=False)[1]


def _turn(vertices, a, v, b):
    """Angle in degrees between the directions a→v and v→b."""
    u, w = vertices[v] - vertices[a], vertices[b] - vertices[v]
    c = np.dot(u, w) / (np.linalg.norm(u) * np.linalg.norm(w))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def feature_curves(vertices, edges, *, angle):
    """Chain feature edges into curves and find the corners.

    Parameters
    ----------
    vertices : (n, 3) float
    edges : (e, 2) int
        Feature edges.
    angle : float
        A degree-2 vertex where the curve turns by more than ``angle``
        degrees is a corner.

    Returns
    -------
    curves : list of (k,) int
        Vertex indices along each curve; a closed curve repeats its first
        vertex at the end.
    corners : (c,) int
        Corner vertices.
    """
    n = len(vertices)
    nbrs = [[] for _ in range(n)]
    for i, (a, b) in enumerate(edges):
        nbrs[a].append((b, i))
        nbrs[b].append((a, i))
    deg = np.array([len(x) for x in nbrs])
    corner = (deg > 0) & (deg != 2)
    for v in np.flatnonzero(deg == 2):
        (a, _), (b, _) = nbrs[v]
        corner[v] = _turn(vertices, a, v, b) > angle
    used = np.zeros(len(edges), dtype=bool)

    def walk(start, nxt, edge):
        path = [start, nxt]
        used[edge] = True
        while not corner[path[-1]] and path[-1] != start:
            v = path[-1]
            step = [(w, e) for w, e in nbrs[v] if not used[e]]
            if not step:
                break
            w, e = step[0]
            used[e] = True
            path.append(w)
        return np.array(path)

    curves = []
    for v in np.flatnonzero(corner):
        for w, e in nbrs[v]:
            if not used[e]:
                curves.append(walk(v, w, e))
    for e in np.flatnonzero(~used):  # closed loops without a corner
        if not used[e]:
            a, b = edges[e]
            curves.append(walk(a, b, e))
    return curves, np.flatnonzero(corner)


def polylines(vertices, curves):
    """The feature curves as :class:`~ndmesh.geometry.features.Curve` (arc-length maps).

    Parameters
    ----------
    vertices : (n, 3) float
    curves : list of (k,) int
        From :func:`feature_curves`; curves of zero length are left out.
    """
    out = [polyline(vertices[c], closed=bool(c[0] == c[-1])) for c in curves]
    return [c for c in out if c is not None]


def resampled(vertices, curves, h):
    """Points along each curve at spacing about ``h`` (closer where it bends), corners included.

    Parameters
    ----------
    vertices : (n, 3) float
    curves : list of (k,) int
        From :func:`feature_curves`.
    h : float or callable
        Spacing, or ``h(points (n, 3)) -> (n,)``.

    Returns
    -------
    (p, 3) float
    """
    out = [np.empty((0, 3))]
    for c in polylines(vertices, curves):
        out.append(sample_curve(c.at, c.length, h, closed=c.closed, bends=True))
    return np.vstack(out)


def absorbed(points, n_corners, radius, distance, normals):
    """Indices of ``points`` kept when, greedily in order, each kept corner absorbs the
    points within its ``radius`` along the surface.

    Parameters
    ----------
    points : (k, 3) float
        Feature points on the surface, the ``n_corners`` corners first.
    n_corners : int
    radius : (k,) float
        Two points closer than the smaller of their radii may merge.
    distance, normals : callable
        The surface's signed distance ``(s, 3) -> (s,)`` and unit normals
        ``(s, 3) -> (s, 3)`` at surface points (see SAME_SIDE, SAME_NORMAL).

    Returns
    -------
    (m,) int
        Increasing; the corners kept are those below ``n_corners``.
    """
    drop = np.zeros(len(points), dtype=bool)
    if n_corners > 1:
        pairs = kd_tree(points).query_pairs(float(radius.max()), output_type="ndarray")
        i, j = pairs.T if len(pairs) else (np.zeros(0, dtype=np.int64),) * 2
        gap = np.linalg.norm(points[i] - points[j], axis=1)
        mid = np.abs(distance(0.5 * (points[i] + points[j])))
        n = normals(points)
        near = ((gap < np.minimum(radius[i], radius[j])) & (mid <= SAME_SIDE * gap) & (i < n_corners)
                & ((n[i] * n[j]).sum(axis=1) >= SAME_NORMAL))
        nbrs = [[] for _ in range(n_corners)]
        for a, b in zip(i[near], j[near]):
            nbrs[a].append(b)
        for a in range(n_corners):
            if not drop[a]:
                drop[nbrs[a]] = True
    return np.flatnonzero(~drop)


def vertex_normals(vertices, faces, normals):
    """Area-weighted sums of the unit face ``normals (m, 3)`` round each vertex, ``(n, 3)``
    (not normalised; zero at a vertex in no face)."""
    weighted = face_areas(vertices, faces)[:, None] * normals
    out = np.zeros((len(vertices), 3))
    for k in range(3):
        np.add.at(out, faces[:, k], weighted)
    return out
