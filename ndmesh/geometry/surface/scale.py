"""A surface's feature curves at the mesh size ``h``: the features the geometry needs there.

A feature edge (:func:`.features.sharp_edges`) is a property of two
triangles. A scanned or finely tessellated surface has many between its own
triangles, in short chains that branch and zigzag far below the mesh size;
taken as they are, their corners are fixed points a fraction of ``h`` apart
and the cells between them are slivers that no stage may mend. At size ``h``
(taken at the vertices) the curves are:

- the connected sets of feature edges at least ``SHORT · h`` long in all
  (shorter ones are noise, or detail a mesh of size ``h`` cannot follow);
- less their spurs: a curve from a free end to a junction shorter than
  ``SPUR · h`` goes, the shortest at each junction first, until none is
  left (the junction may so become a point along one curve);
- split at their corners: junctions of three or more curves, free ends, and
  the points where the curve turns by more than the feature angle between
  its chords ``TURN · h`` long to either side (the largest turn within that
  distance along the curve).

A CAD edge is long and straight or smoothly bent between true corners, so
it keeps every part of it; noise at the scale of the triangles does not.
"""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .features import feature_curves

SHORT, SPUR, TURN = 1.0, 0.5, 0.5  # times the local h


def curves_at(vertices, edges, hv, angle):
    """The feature curves and corners at scale ``hv``.

    Parameters
    ----------
    vertices : (n, 3) float
    edges : (e, 2) int
        Feature edges.
    hv : (n,) float
        The mesh size at the vertices.
    angle : float
        The feature angle in degrees: a curve that turns by more at scale
        ``TURN · hv`` has a corner there.

    Returns
    -------
    curves : list of (k,) int
        Vertex indices along each curve, as :func:`.features.feature_curves`.
    corners : (c,) int
    """
    edges = _long_parts(vertices, np.asarray(edges, dtype=np.int64).reshape(-1, 2), hv)
    while True:
        curves, ends = feature_curves(vertices, edges, angle=180.0)
        spurs = _spurs(vertices, edges, curves, hv)
        if not spurs:
            break
        gone = {(min(a, b), max(a, b)) for c in spurs for a, b in zip(c[:-1], c[1:])}
        edges = _long_parts(vertices, np.array([e for e in edges.tolist() if tuple(sorted(e)) not in gone],
                                               dtype=np.int64).reshape(-1, 2), hv)
    out, turned = [], []
    for c in curves:
        at = _turn_corners(vertices, c, hv, angle)
        turned.extend(c[at].tolist())
        out.extend(_split(c, at))
    corners = np.unique(np.concatenate([ends, np.array(turned, dtype=np.int64)]))
    return out, corners


def _lengths(vertices, path):
    """Arc length along ``path (k,)`` of vertex ids, ``(k,)`` from 0."""
    step = np.linalg.norm(np.diff(vertices[path], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(step)])


def _long_parts(vertices, edges, hv):
    """``edges`` without the connected sets of edges shorter than ``SHORT`` times their largest h."""
    if len(edges) == 0:
        return edges
    n = len(vertices)
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    part = connected_components(graph, directed=False)[1][edges[:, 0]]
    length = np.bincount(part, np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1))
    scale = np.zeros(len(length))
    np.maximum.at(scale, part, np.maximum(hv[edges[:, 0]], hv[edges[:, 1]]))
    return edges[length[part] >= SHORT * scale[part]]


def _spurs(vertices, edges, curves, hv):
    """The shortest spur at each junction: an open curve from a free end to a junction
    shorter than ``SPUR`` times the junction's h."""
    deg = np.bincount(edges.ravel(), minlength=len(vertices))
    best = {}
    for c in curves:
        a, b = int(c[0]), int(c[-1])
        if a == b or (deg[a] == 1) == (deg[b] == 1):
            continue
        joint = b if deg[a] == 1 else a
        length = _lengths(vertices, c)[-1]
        if length < SPUR * hv[joint] and (joint not in best or length < best[joint][0]):
            best[joint] = (length, c)
    return [c for _, c in best.values()]


def _turn_corners(vertices, path, hv, angle):
    """Indices into ``path`` where it turns by more than ``angle`` between chords ``TURN · h``
    long (the largest turn within that arc length), its ends excluded."""
    closed = path[0] == path[-1] and len(path) > 3
    if len(path) < 3:
        return np.zeros(0, dtype=np.int64)
    x, s = vertices[path], _lengths(vertices, path)
    total = s[-1]
    if closed:  # three laps, the middle one measured
        x = np.vstack([x[:-1], x[:-1], x])
        s = np.concatenate([s[:-1] - total, s[:-1], s + total])
    lap = slice(len(path) - 1, 2 * len(path) - 2) if closed else slice(1, len(path) - 1)
    mid, xm = s[lap], x[lap]
    r = TURN * hv[path[lap] if not closed else path[:-1]]
    ahead = np.column_stack([np.interp(mid + r, s, x[:, k]) for k in range(3)])
    behind = np.column_stack([np.interp(mid - r, s, x[:, k]) for k in range(3)])
    u, w = xm - behind, ahead - xm
    cos = (u * w).sum(axis=1) / np.maximum(np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1), 1e-300)
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    offset = 0 if closed else 1
    picked = []
    for i in np.argsort(-turn, kind="stable"):
        if turn[i] <= angle:
            break
        gap = np.abs(mid[picked] - mid[i]) if picked else np.array([np.inf])
        if closed:
            gap = np.minimum(gap, total - gap)
        near_end = not closed and min(mid[i], total - mid[i]) < r[i]
        if gap.min() >= r[i] and not near_end:
            picked.append(i)
    return np.sort(np.array(picked, dtype=np.int64) + offset)


def _split(path, at):
    """``path`` cut at its indices ``at`` (a closed path is first rotated to start at one)."""
    if len(at) == 0:
        return [path]
    if path[0] == path[-1]:
        path = np.concatenate([path[at[0]:-1], path[:at[0] + 1]])
        at = at[1:] - at[0]
    cuts = [0, *at.tolist(), len(path) - 1]
    return [path[a:b + 1] for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
