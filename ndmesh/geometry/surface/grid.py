"""The background grid of a surface: exact distances near it, B-splines far away.

The grid cells within ``BAND`` cells of the surface each keep the list of
triangles that can hold the closest point of any point in the cell (a
triangle qualifies when its distance to the cell centre is within two
half-diagonals of the nearest one's), so a query point in such a cell gets
its exact distance from a handful of triangles. Elsewhere the signed distance
comes from a cubic B-spline :class:`Grid` of node values: exact near the
surface, ``|x − q|`` with ``q`` the closest point found for the nearest exact
node further out, and the sign from ray parity.

With a ``winding`` number (:class:`~.winding.WindingNumber`) instead, the
sign comes from it: ``w ≥ 1/2`` is inside at the nodes near the surface,
each far node takes the sign of its nearest near node, and the band cells
where the winding number and the pseudonormals disagree (at intersections
of shells and at gaps) are flagged, so that query points in them get the
winding-number sign too.
"""

import logging

import numpy as np
from scipy import ndimage

from ..grid import Grid
from .distance import _CHUNK, best_of_pairs, closest_on_triangles, parity_inside

log = logging.getLogger(__name__)

_SWEEPS = 2  # neighbour sweeps that improve the far node distances
BAND = 1.5  # cells whose centre is closer than BAND·dx to the surface are exact
# Sideways offsets of the parity rays, in grid cells: small and generic.
_SHIFTS = [(1.234567e-3, 3.141593e-3), (2.718282e-3, 1.414214e-3), (3.819660e-3, 2.236068e-3)]


def _ranges(start, count):
    """Concatenated ``arange(start[i], start[i] + count[i])``."""
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    return np.repeat(start, count) + local


def _propagated(lower, dx, q, sweeps=_SWEEPS):
    """Distances ``|x − q|`` at the nodes after improving ``q`` from the neighbours.

    ``q (nx, ny, nz, 3)`` holds, for every node, a surface point (initially the
    closest point of the nearest exact node). Each sweep lets every node take
    a neighbour's point when that one is closer, which fixes most of the error
    of the nearest-exact-node guess near medial surfaces.
    """
    axes = [lower[k] + dx * np.arange(q.shape[k]) for k in range(3)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    d2 = ((x - q) ** 2).sum(axis=-1)
    for _ in range(sweeps):
        for axis in range(3):
            for step in (1, -1):
                qn = np.roll(q, step, axis=axis)
                dn = ((x - qn) ** 2).sum(axis=-1)
                better = dn < d2
                q[better], d2[better] = qn[better], dn[better]
    return np.sqrt(d2)


class SurfaceGrid:
    """Exact-near, interpolated-far signed distance of a closed surface.

    Parameters
    ----------
    closest : ClosestPoints
        Of the surface.
    vertices : (n, 3) float
    faces : (m, 3) int
    lower : (3,) float
        First grid node.
    spacing : float
        Grid spacing dx.
    shape : (3,) int
        Nodes per axis.
    winding : callable, optional
        ``winding(points (n, 3)) -> (n,)``, the winding number, for the sign.
        Without it the sign is by ray parity, and ``grid`` is None when ray
        parity and the pseudonormals disagree (``ambiguous`` then holds the
        number of disagreeing nodes and of odd rays).
    subset_of : (SurfaceGrid, (m0,) bool), optional
        An ambiguous grid of a larger set of faces and which of them these
        ``faces`` are: its cell-triangle pairs are reused.
    risky : (m,) bool, optional
        Faces near which the pseudonormal sign may be wrong: the cells that
        may be closest to them take the winding-number sign.

    Attributes
    ----------
    grid : Grid or None
    ambiguous : tuple of int
        ``(disagreeing nodes, odd rays)``; zeros for a clean surface.
    """

    def __init__(self, closest, vertices, faces, lower, spacing, shape, *, winding=None,
                 subset_of=None, risky=None):
        self.cp, self.lower, self.dx = closest, np.asarray(lower, float), float(spacing)
        self.shape = np.asarray(shape, dtype=np.int64)
        self.cells = self.shape - 1
        self.winding, self.ambiguous, self._pairs = winding, (0, 0), None
        self._band_cells(subset_of)
        self.unsafe = np.zeros(len(self.band_ijk), dtype=bool)
        if risky is not None:  # cells that may be closest to a face crossing into the solid
            cell = np.repeat(np.arange(len(self.count)), self.count)
            self.unsafe |= np.bincount(cell, risky[self.tris], minlength=len(self.count)) > 0
        self.grid = self._node_grid(vertices, faces)
        if self.grid is not None:
            self._pairs = None

    # -- construction -------------------------------------------------------------
    def _pairs_near(self, reach):
        """All (cell, triangle, distance) with the cell centre within ``reach``."""
        corners, dx = self.cp.corners, self.dx
        lo = np.floor((corners.min(axis=1) - reach - self.lower) / dx - 0.5).astype(np.int64)
        hi = np.ceil((corners.max(axis=1) + reach - self.lower) / dx - 0.5).astype(np.int64)
        lo, hi = np.clip(lo, 0, self.cells - 1), np.clip(hi, 0, self.cells - 1)
        ext = hi - lo + 1
        count = ext.prod(axis=1)
        n = corners[:, 1] - corners[:, 0]
        n = np.cross(n, corners[:, 2] - corners[:, 0])
        n /= np.linalg.norm(n, axis=1)[:, None]
        side = np.cross(np.roll(corners, -1, axis=1) - corners, n[:, None, :])
        side /= np.linalg.norm(side, axis=2)[:, :, None]
        cells, tris, dists = [], [], []
        ends = np.cumsum(count)
        start = 0
        while start < len(corners):  # blocks of about _CHUNK * 16 candidate pairs
            stop = int(np.searchsorted(ends, ends[start] - count[start] + 16 * _CHUNK, "right"))
            stop = max(stop, start + 1)
            f = np.repeat(np.arange(start, stop), count[start:stop])
            local = _ranges(np.zeros(stop - start, dtype=np.int64), count[start:stop])
            e = ext[f]
            ijk = lo[f] + np.stack(
                [local // (e[:, 1] * e[:, 2]), (local // e[:, 2]) % e[:, 1], local % e[:, 2]], 1
            )
            c = self.lower + dx * (ijk + 0.5)
            # Cheap rejections first: the triangle's plane and its three edges'
            # outward side planes each bound the distance from below.
            near = np.abs(np.einsum("ij,ij->i", c - corners[f, 0], n[f])) <= reach
            for k in range(3):
                near &= np.einsum("ij,ij->i", c - corners[f, k], side[f, k]) <= reach
            f, ijk, c = f[near], ijk[near], c[near]
            t = corners[f]
            d = np.sqrt(((c - closest_on_triangles(c, t[:, 0], t[:, 1], t[:, 2])[0]) ** 2).sum(1))
            ok = d <= reach
            cells.append(np.ravel_multi_index(ijk[ok].T, self.cells))
            tris.append(f[ok])
            dists.append(d[ok])
            start = stop
        return np.concatenate(cells), np.concatenate(tris), np.concatenate(dists)

    def _band_cells(self, subset_of=None):
        dx = self.dx
        rho = 0.5 * np.sqrt(3) * dx
        # A triangle can be closest to a point of a cell only if its distance to
        # the centre is within 2ρ of the nearest one's (ρ: half the cell diagonal).
        if subset_of is None:
            cell, tri, d = self._pairs = self._pairs_near(BAND * dx + 2 * rho)
        else:  # (grid, keep): the pairs of that grid's faces that are kept, renumbered
            (cell, tri, d), keep = subset_of[0]._pairs, subset_of[1]
            ok = keep[tri]
            cell, tri, d = cell[ok], (np.cumsum(keep) - 1)[tri[ok]], d[ok]
        order = np.lexsort((d, cell))
        cell, tri, d = cell[order], tri[order], d[order]
        starts = np.flatnonzero(np.r_[True, cell[1:] != cell[:-1]])
        dmin = d[starts]  # sorted by distance within each cell
        keep_cell = dmin < BAND * dx
        group = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(cell)]))
        keep = keep_cell[group] & (d <= dmin[group] + 2 * rho)
        band = np.full(len(starts), -1, dtype=np.int64)
        band[keep_cell] = np.arange(int(keep_cell.sum()))
        flat = cell[starts[keep_cell]]
        self.band_ijk = np.stack(np.unravel_index(flat, self.cells), axis=1)
        self.lookup = np.full(int(np.prod(self.cells)), -1, dtype=np.int64)
        self.lookup[flat] = np.arange(len(flat))
        self.tris = tri[keep]
        self.count = np.bincount(band[group[keep]], minlength=len(flat))
        self.ptr = np.cumsum(self.count) - self.count
        log.debug(
            "surface grid %s: %d cells near the surface, %.1f triangles each",
            self.shape.tolist(), len(flat), self.count.mean() if len(flat) else 0.0,
        )

    def _node_grid(self, vertices, faces):
        dx, shape = self.dx, self.shape
        corners = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
        node_ijk = (self.band_ijk[:, None, :] + corners[None]).reshape(-1, 3)
        flat, first = np.unique(np.ravel_multi_index(node_ijk.T, shape), return_index=True)
        nodes = self.lower + dx * np.stack(np.unravel_index(flat, shape), axis=1)
        dist, q, _, sign, _ = self.exact(nodes, first // 8)
        if self.winding is None:
            inside = self._parity(vertices, faces, flat, dist, sign)
            if inside is None:
                return None
        else:
            inside_near = self.winding(nodes) >= 0.5
            clear = dist > 1e-2 * dx
            wrong = clear & (inside_near != (sign < 0))
            corner_flat = np.ravel_multi_index(node_ijk.T, shape)
            self.unsafe |= wrong[np.searchsorted(flat, corner_flat)].reshape(-1, 8).any(axis=1)
            sign = np.where(inside_near, -1.0, 1.0)
            log.debug("winding-number sign: %d of %d near cells where the pseudonormals "
                      "disagree", int(self.unsafe.sum()), len(self.unsafe))
        known = np.zeros(int(np.prod(shape)), dtype=bool)
        known[flat] = True
        near_q = np.zeros((len(known), 3))
        near_q[flat] = q
        idx = ndimage.distance_transform_edt(
            ~known.reshape(shape), return_distances=False, return_indices=True
        )
        nearest = np.ravel_multi_index(idx.reshape(3, -1), shape)
        q_all = near_q[nearest].reshape(*shape, 3)
        if self.winding is not None:  # far nodes: the side of the nearest near node
            side = np.zeros(len(known), dtype=bool)
            side[flat] = inside_near
            inside = side[nearest]
        values = _propagated(self.lower, dx, q_all).reshape(-1)
        values = np.where(inside, -values, values)
        values[flat] = np.where(dist == 0, 0.0, sign) * dist
        return Grid(values.reshape(shape), [self.lower, self.lower + dx * (shape - 1)])

    def _parity(self, vertices, faces, flat, dist, sign):
        """Inside flags of all nodes by ray parity; None where it is ambiguous."""
        dx, shape = self.dx, self.shape
        inside, odd = None, 1
        for shift in _SHIFTS:
            inside, odd = parity_inside(
                vertices, faces, self.lower, np.full(3, dx), shape, shift=dx * np.array(shift)
            )
            if odd == 0:
                break
            log.debug("ray parity: %d rays with an odd count; moving the rays", odd)
        inside = inside.reshape(-1)
        clear = dist > 1e-2 * dx  # away from the rays' sideways shift
        disagree = int((inside[flat][clear] != (sign[clear] < 0)).sum())
        if odd or disagree:
            self.ambiguous = (disagree, odd)  # the pairs are kept for a winding-number grid
            log.info("ray parity and the surface normals disagree at %d grid nodes (%d odd "
                     "rays): the surface intersects itself or its shells overlap", disagree, odd)
            return None
        return inside

    # -- queries ------------------------------------------------------------------
    def band_of(self, p):
        """Band cell of each point ``p (n, 3)``, -1 where it is not near the surface."""
        ijk = np.floor((p - self.lower) / self.dx).astype(np.int64)
        ok = ((ijk >= 0) & (ijk < self.cells)).all(axis=1)
        out = np.full(len(p), -1, dtype=np.int64)
        out[ok] = self.lookup[np.ravel_multi_index(ijk[ok].T, self.cells)]
        return out

    def exact(self, p, band):
        """Exact ``(dist, q, face, sign, normal)`` for points ``p`` in band cells ``band``."""
        count = self.count[band]
        owner = np.repeat(np.arange(len(p)), count)
        tri = self.tris[_ranges(self.ptr[band], count)]
        dist, q, face, sign, normal = self.cp.signed(p, best_of_pairs(p, owner, tri, self.cp.corners))
        risky = self.unsafe[band] & (dist > 0)
        if risky.any():
            sign[risky] = np.where(self.winding(p[risky]) >= 0.5, -1.0, 1.0)
        return dist, q, face, sign, normal
