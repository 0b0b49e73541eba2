"""Local repair of a pinched boundary in the final triangulation.

The final triangulation keeps a subset of the Delaunay cells of the points.
Where the keep rule decides differently for neighbouring cells around one
ridge (an edge in 3-D, a triangle in 4-D), the kept cells meet at that ridge
in two or more sectors: the boundary is pinched there, four or more boundary
facets share the ridge (:func:`ndmesh.simplices.open_ridges`). It happens
where the surface bends within a cell size (a cone's apex, a scan's thin
parts), between feature points closer than h, and across parts thinner than
a cell, where most cells have all their vertices on the boundary (4-D: a
hole 0.3·h from a face, random CSG).

:func:`mended` changes the kept set around the pinched ridges only, in
rounds: it tries to drop the kept flat cells whose vertices are all on the
boundary there (the cells that bridge two sheets of the surface), then to
add the dropped cells inside the domain there (the cells that fill the gap
between two sectors), and takes a change only if it leaves fewer open
ridges. Cells of negligible volume are never added. These changes take the
cells around all pinched ridges at once; where some ridges stay pinched, a
local search around each changes one or two cells at a time: it may drop a
cell whose vertices are all on the boundary (that exposes no interior
vertex) or add an addable one, and takes the change that leaves the fewest
open ridges there. Only where both leave pinched ridges does it add the
dropped cells there whose vertices are all on the surface though their
centroid is outside (``outside``), then search locally again with them:
all of them at once, or each one that alone leaves fewer open ridges. Where
the surface folds inward within a cell size (a scan's groove, the concave
crease between overlapping shells) every cell of the gap between the two
sectors has its centroid beyond the fold, and filling it changes no vertex.
"""

from itertools import combinations

import numpy as np

from ..simplices import open_ridges, open_ridges_at, row_groups

ROUNDS = 12  # repair rounds; each takes the best of the changes
LOCAL = 2  # the local search changes at most this many cells around one pinched ridge


def touching(cells, ridges):
    """``(m,) bool``: cells that contain one of ``ridges (r, k)`` (vertex sets)."""
    m, k1 = cells.shape
    k = ridges.shape[1]
    if len(ridges) == 0 or len(cells) == 0:
        return np.zeros(m, dtype=bool)
    subsets = list(combinations(range(k1), k))
    faces = np.concatenate([cells[:, list(s)] for s in subsets])  # (m * s, k)
    rows = np.concatenate([np.sort(ridges, axis=1), np.sort(faces, axis=1)])
    order, new = row_groups(rows, stable=True)
    group = np.cumsum(new) - 1
    gid = np.empty(len(rows), dtype=np.int64)
    gid[order] = group
    bad = np.zeros(group[-1] + 1, dtype=bool)
    bad[gid[: len(ridges)]] = True
    hit = bad[gid[len(ridges):]].reshape(len(subsets), m)
    return hit.any(axis=0)


def _gainers(cells, keep, cand):
    """The cells of ``cand`` (dropped) that alone would each leave fewer open ridges,
    best first, no two sharing a ridge, ``(k,) int``."""
    k1 = cells.shape[1]
    drop = [list(c) for c in combinations(range(k1), k1 - 1)]
    f = np.sort(cells[keep][:, drop].reshape(-1, k1 - 1), axis=1)
    rows, count = np.unique(f, axis=0, return_counts=True)
    exposed = {tuple(r) for r in rows[count == 1].tolist()}
    ridges = {}
    for r in exposed:
        for x in combinations(r, k1 - 2):
            ridges[x] = ridges.get(x, 0) + 1
    gain = []
    for c in cand:
        change = {}
        for facet in combinations(sorted(cells[c].tolist()), k1 - 1):
            step = -1 if facet in exposed else 1  # a facet of no kept cell is exposed then
            for x in combinations(facet, k1 - 2):
                change[x] = change.get(x, 0) + step
        before = sum(ridges.get(x, 0) not in (0, 2) for x in change)
        after = sum(ridges.get(x, 0) + dx not in (0, 2) for x, dx in change.items())
        gain.append((after - before, int(c), list(change)))
    taken, out = set(), []
    for g, c, ridge_set in sorted(gain):
        if g < 0 and taken.isdisjoint(ridge_set):
            taken.update(ridge_set)
            out.append(c)
    return np.array(out, dtype=np.int64)


def mended(cells, keep, *, removable, addable, preferred=None, outside=None, droppable=None,
           rounds=ROUNDS):
    """The kept mask ``keep (m,) bool`` of ``cells (m, d + 1)`` with pinched ridges repaired.

    Parameters
    ----------
    cells : (m, d + 1) int
        All candidate cells (the Delaunay cells inside the convex hull).
    keep : (m,) bool
        The keep rule's choice.
    removable, addable : (m,) bool
        Cells that the repair may drop (flat all-boundary cells) and add
        (dropped cells inside the domain with non-negligible volume).
    preferred : (m,) bool, optional
        Addable cells to try first (well-shaped ones): the others are added
        only where these leave more open ridges.
    outside : (m,) bool, optional
        Cells to add only where the other changes leave pinched ridges
        (dropped cells with every vertex on the surface, centroid outside).
    droppable : (m,) bool, optional
        Cells that the local search may drop, one or two around a pinched
        ridge at a time (the cells whose vertices are all on the boundary);
        without it, only the ``removable`` ones.

    Returns
    -------
    (m,) bool
        A new mask; the same as ``keep`` where nothing is pinched.
    """
    keep = keep.copy()
    bad = open_ridges(cells[keep])
    droppable = removable if droppable is None else droppable
    keep, bad = _bulk(cells, keep, bad, removable, addable, preferred, None, rounds)
    keep, bad = _local(cells, keep, bad, droppable, addable, rounds)
    if len(bad) and outside is not None:  # last: cells on the surface across a fold
        keep, bad = _bulk(cells, keep, bad, removable, addable, preferred, outside, rounds)
        keep, bad = _local(cells, keep, bad, droppable, addable | outside, rounds)
    return keep


def _bulk(cells, keep, bad, removable, addable, preferred, outside, rounds):
    """Rounds of changes to all the cells around the ``bad (r, d - 1)`` ridges at once:
    the new ``(keep, bad)``."""
    for _ in range(rounds):
        if len(bad) == 0:
            break
        near = touching(cells, bad)
        best = None
        add = near & ~keep & addable
        good = add if preferred is None else add & preferred
        for change in (near & keep & removable, good, add):
            if not change.any():
                continue
            trial = keep ^ change
            left = open_ridges(cells[trial])
            if len(left) < len(bad) and (best is None or len(left) < len(best[1])):  # ties: the first
                best = (trial, left)
        last = np.flatnonzero(near & ~keep & outside) if best is None and outside is not None else []
        for change in (last, _gainers(cells, keep, last)) if len(last) else ():
            trial = keep.copy()
            trial[change] = True
            left = open_ridges(cells[trial])
            if len(left) < len(bad) and (best is None or len(left) < len(best[1])):
                best = (trial, left)
        if best is None:
            break
        keep, bad = best
    return keep, bad


def _local(cells, keep, bad, droppable, addable, rounds):
    """Rounds of the local search around each of the ``bad`` ridges: the new ``(keep, bad)``."""
    for _ in range(rounds):
        if len(bad) == 0:
            break
        changed = False
        for ridge in bad:
            change = _local_change(cells, keep, ridge, droppable, addable)
            if change is not None:
                keep[change] = ~keep[change]
                changed = True
        if not changed:
            break
        bad = open_ridges(cells[keep])
    return keep, bad


def _local_change(cells, keep, ridge, droppable, addable):
    """The cells ``(k,) int`` (k <= LOCAL) to toggle around ``ridge`` that leave the
    fewest open ridges, if fewer than now; else None.

    Only the cells with a vertex among those of the cells around the ridge
    (``patch``) are looked at: the ridges with such a vertex (all those a
    change can affect) have every cell of their facets there, so their
    status in the patch is the one in the mesh.
    """
    near = np.flatnonzero(touching(cells, ridge[None]))
    verts = np.unique(cells[near])
    patch = np.flatnonzero(np.isin(cells, verts).any(axis=1))
    local, kept = cells[patch], keep[patch]
    where = np.searchsorted(patch, near)  # near is a subset of the sorted patch
    cand = where[np.where(kept[where], droppable[near], addable[near])]

    def count(mask):
        return open_ridges_at(local[mask], verts)

    best, fewest = None, count(kept)
    for size in range(1, LOCAL + 1):
        for combo in combinations(cand.tolist(), size):
            trial = kept.copy()
            trial[list(combo)] = ~trial[list(combo)]
            n = count(trial)
            if n < fewest:  # ties: the first (the smallest change, in cell order)
                best, fewest = combo, n
        if best is not None:
            return patch[list(best)]
    return None
