"""Peeling: flat cells that lie on the surface, removed keeping the boundary a manifold.

What each boundary vertex may do (slide, move within flat faces or along a
crease, stay) is :mod:`ndmesh.constraints`; peeling asks it which vertices
sit in smooth spots.
"""

from itertools import combinations

import numpy as np

from ...geometry.points import kd_tree, normals_inside
from ...simplices import cell_neighbors

FLAT_COS = np.cos(np.radians(40.0))  # a peeled cell's vertex normals lie within 40°
# A segment between two fixed points runs along a sharp curve when its midpoint is this
# close to it (times h; a chord between consecutive samples sags by about SAG = 0.04·h);
# the curves are probed at spacing CHORD_STEP·h.
CHORD_TOL, CHORD_STEP = 0.1, 0.05


def feature_chords(domain, h, size, crease=None):
    """``chord(points, i (k,), j (k,)) -> (k,) bool``: the segments between fixed points
    ``i`` and ``j`` that run along a sharp feature, so that peeling keeps them on the
    boundary: both are samples of a CSG crease (``crease (n,) bool``), or their midpoint
    is within ``CHORD_TOL`` times the local size of one of ``domain.sharp_curves(h)``."""
    curves = domain.sharp_curves(h)
    probes = [c.at(np.linspace(0.0, 1.0, int(np.ceil(c.length / (CHORD_STEP * float(size(c.at(np.array(
        [0.5]))).min())))) + 2)) for c in curves]
    tree = kd_tree(np.vstack(probes)) if probes else None

    def chord(points, i, j):
        out = np.zeros(len(i), dtype=bool) if crease is None else crease[i] & crease[j]
        if tree is not None and len(i):
            mid = 0.5 * (points[i] + points[j])
            out |= tree.query(mid)[0] <= CHORD_TOL * size(mid)
        return out

    return chord


def _keys(rows, n):
    """One int64 key per sorted vertex row of at most 3 vertices (n below 2·10^6)."""
    key = np.zeros(len(rows), dtype=np.int64)
    for j in range(rows.shape[1]):
        key = key * n + rows[:, j]
    return key


def _boundary_face_keys(cells, nbr, size):
    """Keys of all ``size``-vertex faces of the boundary facets."""
    c, i = np.nonzero(nbr < 0)
    k = cells.shape[1]
    facets = cells[c][np.arange(k)[None, :] != i[:, None]].reshape(len(c), k - 1)
    combos = np.array(list(combinations(range(k - 1), size)))
    rows = np.sort(facets[:, combos].reshape(-1, size), axis=1)
    return np.unique(_keys(rows, int(cells.max()) + 1))


def peeled(points, cells, bad, *, smooth, domain, pinned=None, chord=None):
    """Remove flat cells that lie on the surface, keeping the boundary a manifold.

    A cell is peeled when it is ``bad``, its vertices are ``pinned`` or
    boundary vertices in smooth spots (``smooth``, as from :func:`classify`:
    never fixed or feature vertices) whose surface normals agree (one pinned
    vertex may sit on a sharp feature: a flat cell on a cylinder's side that
    touches the rim; with several, their normals are taken a little inside
    the cell and must agree too, and the facet opposite a free vertex must be
    exposed, or an edge between fixed points could leave the boundary; in 3-D
    with ``chord``, :func:`feature_chords`, it may be hidden when that edge
    is no chord of a sharp curve and its fixed points stay in other cells), at
    least two of its facets
    are boundary facets, and the face spanned by the vertices opposite those
    facets is not on the boundary yet (otherwise the boundary would pinch).

    Parameters
    ----------
    points : (n, d) float
    cells : (m, d + 1) int
    bad : (m,) bool
    smooth : (n,) bool
    domain : Geometry
    pinned : (n,) bool, optional
        The fixed points (none by default).
    chord : callable, optional
        From :func:`feature_chords`.

    Returns
    -------
    (m,) bool
        The cells to keep.
    """
    d = points.shape[1]
    nbr = cell_neighbors(cells)
    open_ = nbr < 0
    k = open_.sum(axis=1)
    pinned = np.zeros(len(points), dtype=bool) if pinned is None else pinned
    ok = bad & (k >= 2) & (smooth | pinned)[cells].all(axis=1)
    # With two or more pinned vertices, the facet opposite a free vertex must
    # be exposed: it holds every face among the pinned ones (a feature edge, a
    # rim triangle), which so stays on the boundary.
    many = pinned[cells].sum(axis=1) >= 2
    exposed = (~open_ & ~pinned[cells]).any(axis=1)
    if chord is not None and d == 3:
        exposed |= ok & many & ~exposed & _hidden_edge_free(points, cells, open_, pinned, chord)
    ok &= ~many | exposed
    cand = np.flatnonzero(ok)
    out = np.ones(len(cells), dtype=bool)
    if len(cand) == 0:
        return out
    # A pinned vertex may sit on a feature, where the gradient picks either
    # face: alone its normal is moot; with others it is taken a tenth of the
    # way toward the centroid, on the face the cell runs along.
    use = ~pinned[cells[cand]] | many[cand][:, None]
    inward = pinned[cells[cand]] & many[cand][:, None]
    normals = normals_inside(domain.gradient, points[cells[cand]], inward)
    mean = (normals * use[..., None]).sum(axis=1)
    mean /= np.maximum(np.sqrt((mean**2).sum(axis=1)), 1e-300)[:, None]
    agree = np.einsum("cvd,cd->cv", normals, mean) > FLAT_COS
    cand = cand[(agree | ~use).all(axis=1)]
    keep = np.ones(len(cand), dtype=bool)
    n = int(cells.max()) + 1
    for size in range(2, d):  # the opposite face must not be on the boundary yet
        sel = k[cand] == size
        if sel.any():
            rows = np.sort(cells[cand[sel]][open_[cand[sel]]].reshape(-1, size), axis=1)
            taken = np.isin(_keys(rows, n), _boundary_face_keys(cells, nbr, size))
            keep[np.flatnonzero(sel)[taken]] = False
    cand = cand[keep]
    # One cell per vertex per round: the conditions were checked on the old boundary.
    claim = np.full(len(points), len(cand))
    np.minimum.at(claim, cells[cand].ravel(), np.repeat(np.arange(len(cand)), d + 1))
    won = cand[(claim[cells[cand]] == np.arange(len(cand))[:, None]).all(axis=1)]
    out[won] = False
    return out


def _hidden_edge_free(points, cells, open_, pinned, chord):
    """``(m,) bool``: cells with exactly two open facets whose common edge, which peeling
    hides, joins two fixed points by no chord of a sharp curve, and whose fixed points
    are in other cells too."""
    out = open_.sum(axis=1) == 2
    idx = np.flatnonzero(out)
    if len(idx) == 0:
        return out
    edge = cells[idx][~open_[idx]].reshape(len(idx), 2)
    used = np.bincount(cells.ravel(), minlength=len(points))
    alone = (pinned[cells[idx]] & (used[cells[idx]] < 2)).any(axis=1)
    out[idx] = ~alone & ~chord(points, edge[:, 0], edge[:, 1])
    return out


def peel(p, t, s, target, smooth, domain, pinned, rounds=200, chord=None):
    """Peel flat surface cells (scores ``s`` below ``target``) round by round with
    :func:`peeled`; returns the cells, their scores and the number removed."""
    m = len(t)
    for _ in range(rounds):
        keep = peeled(p, t, s < target, smooth=smooth, domain=domain, pinned=pinned, chord=chord)
        if keep.all():
            break
        t, s = t[keep], s[keep]
    return t, s, m - len(t)
