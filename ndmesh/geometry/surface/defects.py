"""Open surfaces: their holes, closing the small ones, and refusing the rest.

A hole is a loop of boundary edges (edges with one face). ``repair=True``
closes each hole with a fan of triangles around the loop's centroid. A
surface whose holes would need more new area than ``SHEET_RATIO`` of its
own area encloses nothing to speak of (an open sheet, a triangle soup): it
is refused, with the counts and the places.
"""

import numpy as np

from ...errors import GeometryError

SHEET_RATIO = 0.25  # fill area over surface area above which nothing is enclosed
_SHOW = 3


def _where(points):
    shown = ", ".join(f"({x:.4g}, {y:.4g}, {z:.4g})" for x, y, z in points[:_SHOW])
    return shown + (", ..." if len(points) > _SHOW else "")


def _n(k, word):
    return f"{k} {word}" + ("" if k == 1 else "s")


def boundary_loops(faces):
    """Loops of boundary half-edges, each a list of vertex ids in order.

    A boundary half-edge ``a → b`` is one whose edge has no opposite
    half-edge ``b → a``. Each loop follows the boundary with the faces on
    its left; where loops touch at a vertex, the walk takes any way on.

    Parameters
    ----------
    faces : (m, 3) int

    Returns
    -------
    list of (k,) int arrays
    """
    a, b = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    directed = set(zip(a.tolist(), b.tolist()))
    nxt = {}
    for u, v in zip(a.tolist(), b.tolist()):
        if (v, u) not in directed:
            nxt.setdefault(u, []).append(v)
    loops = []
    while nxt:
        start = next(iter(nxt))
        loop, u = [start], start
        while True:
            v = nxt[u].pop()
            if not nxt[u]:
                del nxt[u]
            if v == start or v not in nxt:
                break
            loop.append(v)
            u = v
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def _fans(vertices, loops):
    """Centroids of the loops and the fan triangles closing them."""
    centres = np.array([vertices[lp].mean(axis=0) for lp in loops]).reshape(-1, 3)
    tris = [
        np.column_stack([np.roll(lp, -1), lp, np.full(len(lp), len(vertices) + i)])
        for i, lp in enumerate(loops)
    ]
    return centres, np.concatenate(tris) if tris else np.empty((0, 3), dtype=np.int64)


def _area(vertices, faces):
    t = vertices[faces]
    return float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


def _unmerged(vertices, loops, tol):
    """Boundary vertices within ``tol`` of another boundary vertex."""
    from scipy.spatial import cKDTree

    ids = np.unique(np.concatenate(loops))
    pairs = cKDTree(vertices[ids]).query_pairs(tol, output_type="ndarray")
    return ids[np.unique(pairs)] if len(pairs) else ids[:0]


def holes_closed(vertices, faces, *, repair, tol):
    """Close the holes of an open surface, or raise a message that names them.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Consistently oriented where it is manifold.
    repair : bool
        Close the holes (when they are small); otherwise refuse.
    tol : float
        The distance under which ``repair`` merges vertices: boundary
        vertices this close to each other are named as unmerged.

    Returns
    -------
    vertices : (n + k, 3) float
        With the centroid of each of the ``k`` holes appended.
    faces : (m + j, 3) int
    n_holes : int
    """
    loops = boundary_loops(faces)
    if not loops:
        return vertices, faces, 0
    if not repair:
        close = _unmerged(vertices, loops, tol)
        if len(close):
            raise GeometryError(
                f"the surface is open along unmerged vertices: {len(close)} boundary vertices lie "
                f"within {tol:.3g} of another (gaps between faces that should share them), e.g. "
                f"at {_where(vertices[close])}; pass repair=True to merge them"
            )
    centres, fan = _fans(vertices, loops)
    v = np.vstack([vertices, centres])
    fill, own = _area(v, fan), _area(vertices, faces)
    sizes = np.array([len(lp) for lp in loops])
    n_edges = int(sizes.sum())
    big = np.argsort(-sizes)
    where = _where(centres[big])
    if fill > SHEET_RATIO * own:
        kind = "a triangle soup" if len(loops) > 0.5 * len(faces) else "an open sheet"
        raise GeometryError(
            f"the surface encloses no volume: it looks like {kind}, with {n_edges} boundary "
            f"edges in {_n(len(loops), 'open loop')} whose closing would add {100 * fill / own:.0f} % "
            f"of its area (the largest loops, of {', '.join(map(str, sizes[big[:_SHOW]]))} "
            f"edges, around {where}). Give a closed surface (a solid's boundary)."
        )
    if not repair:
        raise GeometryError(
            f"the surface is open: {n_edges} boundary edges in {_n(len(loops), 'hole')} (the largest "
            f"of {', '.join(map(str, sizes[big[:_SHOW]]))} edges, around {where}), "
            f"{100 * fill / own:.1f} % of its area; pass repair=True to close them"
        )
    return v, np.vstack([faces, fan]), len(loops)
