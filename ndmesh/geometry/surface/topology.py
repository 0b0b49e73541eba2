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
from .defects import holes_closed
from .winding import WindingNumber

log = logging.getLogger(__name__)
_SHOW = 3  # locations quoted in an error message
_PROBES = 16  # vertices per shell that test nesting
_MAX_SHELLS = 200  # shells whose nesting is tested pairwise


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
        In the edge order of :func:`edge_table`. An edge without exactly two
        faces (open or non-manifold) pairs its first face with itself.
    agree : (e,) bool
        True when the shared edge runs in opposite directions in the two
        faces (consistent orientation), and for the self pairs.
    """
    key, _, count = edge_table(faces, n)
    order = np.argsort(key, kind="stable")
    starts = np.cumsum(count) - count
    first = order[starts]
    second = np.where(count == 2, order[np.minimum(starts + 1, len(order) - 1)], first)
    a = faces.ravel()
    agree = (a[first] != a[second]) | (count != 2)  # opposite directions start apart
    return np.stack([first, second], axis=1) // 3, agree


def unbalanced_edges(faces, n):
    """Edges not traversed equally often in each direction, ``(k, 2) int``.

    A surface bounds a solid (its winding number is an integer off the
    surface) exactly when every edge is balanced, manifold or not.
    """
    a, b = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys, inv = np.unique(lo * n + hi, return_inverse=True)
    net = np.bincount(inv.reshape(-1), np.where(a < b, 1, -1), minlength=len(keys))
    bad = keys[net != 0]
    return np.stack([bad // n, bad % n], axis=1)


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


def _probes(vertices, faces, shells, k=_PROBES):
    """Up to ``k`` vertices of each shell, spread over it: ``(c, k, 3)``."""
    out = []
    for sh in shells:
        v = np.unique(faces[sh])
        out.append(vertices[v[np.linspace(0, len(v) - 1, k).astype(np.int64)]])
    return np.array(out)


def oriented_outward(vertices, faces):
    """Orient every connected shell so that the enclosed solid is on the inside.

    An outer shell gets a positive volume; a shell nested inside an odd
    number of others (a cavity) gets a negative one. A shell is nested in
    another when all its probe vertices are inside it; when only some are,
    the two overlap (or intersect), and both keep their positive volume.

    Returns
    -------
    faces : (m, 3) int
    shells : int
    overlapping : int
        Pairs of shells that overlap.
    """
    m = len(faces)
    key, _, count = edge_table(faces, len(vertices))  # shells: faces joined by any edge
    first = np.argsort(key, kind="stable")[np.cumsum(count) - count]
    graph = coo_matrix((np.ones(3 * m), (np.arange(3 * m) // 3, first[key] // 3)), shape=(m, m))
    ncomp, label = connected_components(graph, directed=False)
    out = faces.copy()
    order = np.argsort(label, kind="stable")
    shells = np.split(order, np.cumsum(np.bincount(label, minlength=ncomp))[:-1])
    for s in shells:
        if signed_volume(vertices, out[s]) < 0:
            out[s] = out[s][:, ::-1]
    overlapping = 0
    if 1 < ncomp <= _MAX_SHELLS:  # nesting depth of each shell, from probe vertices
        probe = _probes(vertices, out, shells)
        depth = np.zeros(ncomp, dtype=int)
        for c, s in enumerate(shells):
            w = WindingNumber(vertices, out[s])(probe.reshape(-1, 3)).reshape(ncomp, -1)
            inside = (np.abs(w) > 0.5).mean(axis=1)
            inside[c] = 0.0
            depth += inside == 1
            overlapping += int(((inside > 0) & (inside < 1)).sum())
        for c, s in enumerate(shells):
            if depth[c] % 2:
                out[s] = out[s][:, ::-1]
    if (out != faces).any():
        log.info("oriented the surface outward (it was inside-out)")
    return out, ncomp, overlapping // 2 + overlapping % 2


def _unused_dropped(v, f):
    used = np.unique(f)
    remap = np.full(len(v), -1)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def checked(vertices, faces, *, repair=False, tol=None):
    """Clean and check a triangle surface; return ``(vertices, faces, report)``.

    Exactly coincident vertices are always merged and unused ones dropped.
    Shells that overlap or nest, and non-manifold edges, are kept: the
    winding number decides what they enclose. Holes are closed with
    ``repair``; without it an open surface is refused.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    repair : bool
        Also merge vertices closer than ``tol``, drop degenerate and
        duplicate faces, and close small holes.
    tol : float, optional
        Merge distance for ``repair``; default 1e-6 of the box diagonal.

    Returns
    -------
    vertices : (k, 3) float
    faces : (j, 3) int
    report : dict
        ``shells``, ``overlapping`` (pairs of shells), ``non_manifold_edges``,
        ``holes_closed``, ``vertices_merged``, ``faces_dropped``.
    """
    diag = float(np.linalg.norm(np.ptp(vertices[faces].reshape(-1, 3), axis=0)))
    if not diag > 0:
        raise GeometryError("the surface is flat or a single point: all vertices coincide")
    v, f = merged_vertices(vertices, faces)
    area_tol = (1e-12 * diag) ** 2
    n_v, n_f = len(np.unique(f)), len(f)
    tol = 1e-6 * diag if tol is None else float(tol)
    if repair:
        v, f = merged_vertices(v, f, tol=tol)
        f = dropped_degenerate(v, f, area_tol=area_tol)
        if len(f) == 0:
            raise GeometryError("no faces are left after dropping degenerate ones")
    v, f = _unused_dropped(v, f)
    report = {"vertices_merged": n_v - len(v), "faces_dropped": n_f - len(f)}
    bad = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    bad |= face_areas(v, f) <= area_tol
    if bad.any():
        raise GeometryError(
            f"the surface has {int(bad.sum())} degenerate (zero-area) faces, e.g. at "
            f"{_where(v[f[bad]].mean(axis=1))}; pass repair=True to drop them"
        )
    f = oriented_consistently(v, f)
    v, f, report["holes_closed"] = holes_closed(v, f, repair=repair, tol=tol)
    if report["holes_closed"]:
        log.info("closed %d holes of the surface", report["holes_closed"])
        f = oriented_consistently(v, f)
    count = edge_table(f, len(v))[2]
    report["non_manifold_edges"] = int((count > 2).sum())
    f, report["shells"], report["overlapping"] = oriented_outward(v, f)
    loose = unbalanced_edges(f, len(v))
    if len(loose):
        raise GeometryError(
            f"the surface does not close: {len(loose)} edges are shared by faces that do not "
            f"pair up in opposite directions (non-manifold fins or flaps), e.g. at "
            f"{_where(v[loose].mean(axis=1))}. Remove the extra faces (e.g. in MeshLab, or with "
            "pyvista's clean)."
        )
    return v, f, report


def raw_arrays(vertices, faces):
    """Validate the raw arrays: shapes, finite coordinates, valid indices."""
    try:
        v = np.array(vertices, dtype=np.float64)
        f = np.array(faces)
    except (TypeError, ValueError) as exc:
        raise GeometryError("Surface needs numeric vertices (n, 3) and faces (m, 3)") from exc
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
        raise GeometryError(f"Surface vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        raise GeometryError(
            f"Surface faces must be a non-empty (m, 3) array of vertex indices, got {f.shape}"
        )
    integral = np.issubdtype(f.dtype, np.integer) or (
        np.issubdtype(f.dtype, np.floating) and (f == np.round(f)).all()
    )
    if not integral:
        raise GeometryError("Surface faces must hold integer vertex indices")
    f = f.astype(np.int64)
    if f.min() < 0 or f.max() >= len(v):
        raise GeometryError(
            f"Surface faces refer to vertex {int(f.max()) if f.max() >= len(v) else int(f.min())}, "
            f"but there are {len(v)} vertices (0 to {len(v) - 1})"
        )
    bad = ~np.isfinite(v[np.unique(f)]).all(axis=1)
    if bad.any():
        idx = np.unique(f)[bad]
        raise GeometryError(
            f"the surface has {len(idx)} vertices with NaN or infinite coordinates, e.g. "
            f"vertex {int(idx[0])} = {v[idx[0]].tolist()}; fix or remove them"
        )
    return v, f
