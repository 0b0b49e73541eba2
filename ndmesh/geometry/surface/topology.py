"""Cleaning and checking triangle surfaces: closed, manifold, oriented outward.

Plain functions on ``vertices (n, 3) float`` and ``faces (m, 3) int``; each
returns new arrays. :func:`checked` runs them in order and raises a
:class:`~ndmesh.errors.GeometryError` that names the problem, how many and
where, when the surface cannot bound a volume.
"""

import logging

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial import cKDTree

from ...errors import GeometryError

log = logging.getLogger(__name__)
_SHOW = 3  # locations quoted in an error message


def _where(points):
    """A few coordinates for an error message."""
    shown = ", ".join(f"({x:.4g}, {y:.4g}, {z:.4g})" for x, y, z in points[:_SHOW])
    return shown + (", ..." if len(points) > _SHOW else "")


def merged_vertices(vertices, faces, *, tol=0.0):
    """Merge vertices closer than ``tol`` (exactly equal ones when ``tol == 0``).

    STL stores three separate vertices per face, so merging exact duplicates
    is what gives the faces their connectivity.

    Returns
    -------
    vertices : (k, 3) float
        The unique vertices, in order of first use.
    faces : (m, 3) int
    """
    if tol > 0:
        pairs = cKDTree(vertices).query_pairs(tol, output_type="ndarray")
        n = len(vertices)
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        label = connected_components(graph, directed=False)[1]
    else:
        label = np.unique(vertices, axis=0, return_inverse=True)[1].reshape(-1)
    _, first, inv = np.unique(label, return_index=True, return_inverse=True)
    order = np.argsort(first)  # keep the original order of the kept vertices
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return vertices[first[order]], rank[inv.reshape(-1)][faces]


def dropped_degenerate(vertices, faces, *, area_tol):
    """Remove faces with a repeated vertex, zero area or a duplicate face."""
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
    f = faces[distinct & (faces[:, 0] != faces[:, 2])]
    f = f[face_areas(vertices, f) > area_tol]
    _, first = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    return f[np.sort(first)]


def face_areas(vertices, faces):
    """Triangle areas ``(m,)``."""
    t = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)


def edge_table(faces, n):
    """Half-edges grouped by undirected edge.

    Returns
    -------
    key : (3m,) int
        Undirected edge id of each half-edge; half-edge ``3f + k`` runs from
        corner ``k`` to corner ``k + 1`` of face ``f``.
    uniq : (e, 2) int
        The undirected edges (``i < j``).
    count : (e,) int
        Faces at each edge (2 for a closed manifold).
    """
    a, b = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys, key, count = np.unique(lo * n + hi, return_inverse=True, return_counts=True)
    return key.reshape(-1), np.stack([keys // n, keys % n], axis=1), count


def check_closed_manifold(vertices, faces):
    """Raise unless every edge has exactly two faces."""
    _, uniq, count = edge_table(faces, len(vertices))
    mid = vertices[uniq].mean(axis=1)
    problems = []
    if (count == 1).any():
        problems.append(
            f"{int((count == 1).sum())} open (boundary) edges, e.g. at {_where(mid[count == 1])}"
        )
    if (count > 2).any():
        problems.append(
            f"{int((count > 2).sum())} non-manifold edges shared by 3 or more faces, "
            f"e.g. at {_where(mid[count > 2])}"
        )
    if problems:
        raise GeometryError(
            "the surface must be closed and manifold to bound a volume, but it has "
            + " and ".join(problems)
            + ". Fill the holes or remove the extra faces (e.g. in MeshLab, or with "
            "pyvista's fill_holes / clean), or try repair=True for gaps from "
            "unmerged vertices."
        )


def face_adjacency(faces, n):
    """Pairs of faces sharing an edge and whether they agree in orientation.

    Returns
    -------
    pairs : (e, 2) int
    agree : (e,) bool
        True when the shared edge runs in opposite directions in the two
        faces (consistent orientation).
    """
    key, _, _ = edge_table(faces, n)
    order = np.argsort(key, kind="stable")
    h = order.reshape(-1, 2)  # two half-edges per edge on a closed manifold
    a = faces.ravel()
    agree = a[h[:, 0]] != a[h[:, 1]]  # opposite directions start at different vertices
    return h // 3, agree


def oriented_consistently(vertices, faces):
    """Flip faces so that every edge is traversed once in each direction.

    Raises for a non-orientable surface (a Möbius strip or Klein bottle).
    """
    m = len(faces)
    pairs, agree = face_adjacency(faces, len(vertices))
    if agree.all():
        return faces
    # Walk each component from a seed face: a neighbour keeps its orientation
    # across an agreeing edge and flips across a disagreeing one.
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m)).tocsr()
    ncomp, label = connected_components(graph, directed=False)
    flip = np.zeros(m, dtype=bool)
    weight = {(int(min(i, j)), int(max(i, j))): bool(g) for (i, j), g in zip(pairs, agree)}
    for c in range(ncomp):
        seed = int(np.flatnonzero(label == c)[0])
        order, pred = breadth_first_order(graph, seed, directed=False)
        for f in order[1:]:
            p = pred[f]
            flip[f] = flip[p] ^ (not weight[(min(f, p), max(f, p))])
    out = faces.copy()
    out[flip] = out[flip][:, ::-1]
    _, agree = face_adjacency(out, len(vertices))
    if not agree.all():
        bad = vertices[out[pairs[~agree, 0]]].mean(axis=1)
        raise GeometryError(
            f"the surface is not orientable (a Möbius-like twist): its faces cannot all be "
            f"oriented consistently, e.g. near {_where(bad)}"
        )
    log.info("re-oriented %d faces to make the surface consistently oriented", int(flip.sum()))
    return out


def signed_volume(vertices, faces):
    """Enclosed volume; positive when the faces are oriented outward."""
    t = vertices[faces]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6)


def winding_numbers(points, vertices, faces):
    """Generalised winding number of a closed surface at ``points (n, 3)``, ``(n,)``.

    Sum of the signed solid angles of the faces over 4π (Van Oosterom and
    Strackee's formula): 1 inside an outward surface, 0 outside.
    """
    w = np.zeros(len(points))
    t = vertices[faces]
    for s in range(0, len(points), 256):
        r = t[None, :, :, :] - points[s : s + 256, None, None, :]  # (k, m, 3, 3)
        ln = np.linalg.norm(r, axis=3)
        a, b, c = r[..., 0, :], r[..., 1, :], r[..., 2, :]
        det = np.einsum("kmi,kmi->km", a, np.cross(b, c))
        den = (
            ln[..., 0] * ln[..., 1] * ln[..., 2]
            + np.einsum("kmi,kmi->km", a, b) * ln[..., 2]
            + np.einsum("kmi,kmi->km", b, c) * ln[..., 0]
            + np.einsum("kmi,kmi->km", c, a) * ln[..., 1]
        )
        w[s : s + 256] = 2 * np.arctan2(det, den).sum(axis=1) / (4 * np.pi)
    return w


def oriented_outward(vertices, faces):
    """Orient every connected shell so that the enclosed solid is on the inside.

    An outer shell gets a positive volume; a shell nested inside an odd
    number of others (a cavity) gets a negative one.
    """
    m = len(faces)
    pairs, _ = face_adjacency(faces, len(vertices))
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    ncomp, label = connected_components(graph, directed=False)
    out = faces.copy()
    shells = [np.flatnonzero(label == c) for c in range(ncomp)]
    for s in shells:
        if signed_volume(vertices, out[s]) < 0:
            out[s] = out[s][:, ::-1]
    if ncomp > 1:  # nesting depth of each shell, from a vertex of it
        probe = vertices[[out[s[0], 0] for s in shells]]
        depth = np.zeros(ncomp, dtype=int)
        for c, s in enumerate(shells):
            w = winding_numbers(probe, vertices, out[s])
            w[c] = 0.0
            depth += np.abs(w) > 0.5
        for c, s in enumerate(shells):
            if depth[c] % 2:
                out[s] = out[s][:, ::-1]
    if (out != faces).any():
        log.info("oriented the surface outward (it was inside-out)")
    return out, ncomp


def _unused_dropped(v, f):
    used = np.unique(f)
    remap = np.full(len(v), -1)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def checked(vertices, faces, *, repair=False, tol=None):
    """Clean and check a triangle surface; return ``(vertices, faces, shells)``.

    Exactly coincident vertices are always merged and unused ones dropped.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    repair : bool
        Also merge vertices closer than ``tol`` and drop degenerate and
        duplicate faces.
    tol : float, optional
        Merge distance for ``repair``; default 1e-6 of the box diagonal.
    """
    diag = float(np.linalg.norm(np.ptp(vertices[faces].reshape(-1, 3), axis=0)))
    if not diag > 0:
        raise GeometryError("the surface is flat or a single point: all vertices coincide")
    v, f = merged_vertices(vertices, faces)
    area_tol = (1e-12 * diag) ** 2
    if repair:
        v, f = merged_vertices(v, f, tol=1e-6 * diag if tol is None else float(tol))
        f = dropped_degenerate(v, f, area_tol=area_tol)
        if len(f) == 0:
            raise GeometryError("no faces are left after dropping degenerate ones")
    v, f = _unused_dropped(v, f)
    bad = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    bad |= face_areas(v, f) <= area_tol
    if bad.any():
        raise GeometryError(
            f"the surface has {int(bad.sum())} degenerate (zero-area) faces, e.g. at "
            f"{_where(v[f[bad]].mean(axis=1))}; pass repair=True to drop them"
        )
    check_closed_manifold(v, f)
    f = oriented_consistently(v, f)
    f, shells = oriented_outward(v, f)
    return v, f, shells
