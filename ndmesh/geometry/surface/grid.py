"""The background grid of a surface: exact distances near it, B-splines far away.

A query point in one of the grid cells whose centre lies within ``BAND``
cells of the surface gets its exact distance from the bounding-box tree of
:class:`~.distance.ClosestPoints`, searched from the cell's own start nodes
(:func:`~.tree.frontier`: the nodes no longer than ``_START`` cells that can
hold the closest triangle of a point of the cell) with the face closest to
the cell centre as the first bound. Elsewhere the signed distance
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
from .distance import _CHUNK, closest_on_triangles, parity_inside
from .tree import frontier, ranges

log = logging.getLogger(__name__)

_SWEEPS = 2  # neighbour sweeps that improve the far node distances
BAND = 1.5  # cells whose centre is closer than BAND·dx to the surface are exact
_START = 2.0  # a cell's search starts at tree nodes no longer than _START·dx
# Sideways offsets of the parity rays, in grid cells: small and generic.
_SHIFTS = [(1.234567e-3, 3.141593e-3), (2.718282e-3, 1.414214e-3), (3.819660e-3, 2.236068e-3)]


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
                 risky=None):
        self.cp, self.lower, self.dx = closest, np.asarray(lower, float), float(spacing)
        self.shape = np.asarray(shape, dtype=np.int64)
        self.cells = self.shape - 1
        self.winding, self.ambiguous = winding, (0, 0)
        dmin = self._band_cells()
        self.unsafe = np.zeros(len(self.band_ijk), dtype=bool)
        if risky is not None and risky.any():  # cells that may be closest to a face crossing into the solid
            self.unsafe |= self._near_faces(np.flatnonzero(risky), dmin)
        self.grid = self._node_grid(vertices, faces)

    # -- construction -------------------------------------------------------------
    def _near_faces(self, faces, dmin):
        """Band cells that may hold points closest to one of ``faces``, ``(cells,) bool``.

        A face can be closest to a point of a cell only if its distance to the
        centre is within 2ρ of the nearest face's, ``dmin`` (ρ: half the cell
        diagonal).
        """
        corners, dx = self.cp.corners[faces], self.dx
        rho = 0.5 * np.sqrt(3) * dx
        reach = float(dmin.max(initial=0.0)) + 2 * rho
        lo = np.floor((corners.min(axis=1) - reach - self.lower) / dx).astype(np.int64)
        hi = np.floor((corners.max(axis=1) + reach - self.lower) / dx).astype(np.int64)
        lo, hi = np.clip(lo, 0, self.cells - 1), np.clip(hi, 0, self.cells - 1)
        ext = hi - lo + 1
        count = ext.prod(axis=1)
        out = np.zeros(len(self.band_ijk), dtype=bool)
        ends = np.cumsum(count)
        start = 0
        while start < len(corners):  # blocks of about _CHUNK * 16 candidate pairs
            stop = int(np.searchsorted(ends, ends[start] - count[start] + 16 * _CHUNK, "right"))
            stop = max(stop, start + 1)
            f = np.repeat(np.arange(start, stop), count[start:stop])
            local = ranges(np.zeros(stop - start, dtype=np.int64), count[start:stop])
            e = ext[f]
            ijk = lo[f] + np.stack(
                [local // (e[:, 1] * e[:, 2]), (local // e[:, 2]) % e[:, 1], local % e[:, 2]], 1
            )
            band = self.lookup[np.ravel_multi_index(ijk.T, self.cells)]
            f, ijk, band = f[band >= 0], ijk[band >= 0], band[band >= 0]
            c = self.lower + dx * (ijk + 0.5)
            t = corners[f]
            d = np.sqrt(((c - closest_on_triangles(c, t[:, 0], t[:, 1], t[:, 2])[0]) ** 2).sum(1))
            out[band[d <= dmin[band] + 2 * rho]] = True
            start = stop
        return out

    def _band_cells(self):
        """The cells whose centre is within ``BAND`` cells of the surface; their distances."""
        dx = self.dx
        # Every point of the surface lies within cp.radius of a sample, so a
        # centre within BAND·dx of the surface is within `reach` cells (per
        # axis) of a cell holding a sample.
        samples = self.cp.tree.data
        ijk = np.clip(np.floor((samples - self.lower) / dx).astype(np.int64), 0, self.cells - 1)
        held = np.zeros(tuple(self.cells), dtype=np.uint8)
        held[tuple(ijk.T)] = 1
        reach = int(np.ceil(BAND + self.cp.radius / dx + 0.5))
        near = ndimage.maximum_filter(held, size=2 * reach + 1, mode="constant")
        flat = np.flatnonzero(near)
        centre = self.lower + dx * (np.stack(np.unravel_index(flat, self.cells), axis=1) + 0.5)
        # A centre farther than BAND·dx + radius from every sample is out.
        r = self.cp.tree.query(centre, distance_upper_bound=BAND * dx + self.cp.radius)[0]
        flat, centre = flat[np.isfinite(r)], centre[np.isfinite(r)]
        dist, _, seed = self.cp.query(centre)[:3]
        keep = dist < BAND * dx
        flat, dist, self.seed = flat[keep], dist[keep], seed[keep]
        self.band_ijk = np.stack(np.unravel_index(flat, self.cells), axis=1)
        self.lookup = np.full(int(np.prod(self.cells)), -1, dtype=np.int64)
        self.lookup[flat] = np.arange(len(flat))
        # A point x of a cell is within dist + ρ of the surface (ρ: half the
        # cell diagonal), so its closest triangle is within dist + ρ of the
        # cell: the search for the cell's points starts at the tree nodes
        # that hold those triangles.
        rho = 0.5 * np.sqrt(3) * dx
        cube = centre[keep][:, None, :] + 0.5 * dx * np.array([[-1.0], [1.0]])
        self.start = frontier(self.cp.box, self.cp.left, cube, (dist + rho) * (1 + 1e-9), _START * dx)
        log.debug("surface grid %s: %d cells near the surface, %.1f start nodes each",
                  self.shape.tolist(), len(flat), self.start[1].mean() if len(flat) else 0.0)
        return dist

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
        first, count, nodes = self.start
        dist, q, face, sign, normal = self.cp.query(p, (first[band], count[band], nodes, self.seed[band]))
        risky = self.unsafe[band] & (dist > 0)
        if risky.any():
            sign[risky] = np.where(self.winding(p[risky]) >= 0.5, -1.0, 1.0)
        return dist, q, face, sign, normal
