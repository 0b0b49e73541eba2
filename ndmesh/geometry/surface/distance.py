"""Exact distances to a closed triangle surface, and inside/outside on a grid.

Three plain tools used by :class:`ndmesh.Surface`:

* :func:`closest_on_triangles` — the closest point of each triangle to each
  point, with the Voronoi region (face, edge or vertex) it lies in;
* :class:`ClosestPoints` — exact closest points on the whole surface for many
  points at once, from a bounding-box tree over the triangles, and the sign
  from angle-weighted pseudonormals (Bærentzen & Aanæs 2005: correct for
  closed manifolds);
* :func:`parity_inside` — inside/outside of every node of a regular grid by
  ray parity along grid lines, in time linear in the crossings.
"""

import numpy as np
from scipy.spatial import cKDTree

from .tree import box_gap2, ranges, split_order

# Region codes of closest_on_triangles: the face, its vertices a, b, c, and
# its edges ab, bc, ca.
FACE, VERT_A, VERT_B, VERT_C, EDGE_AB, EDGE_BC, EDGE_CA = range(7)
_CHUNK = 1 << 16  # point-triangle pairs evaluated per vectorised block
_LEAF = 4  # triangles per leaf of the closest-point tree
_BLOCK = 1 << 14  # query points searched together


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


def closest_on_triangles(p, a, b, c):
    """Closest point of triangle ``(a, b, c)`` to ``p``, row by row.

    Ericson's region test (Real-Time Collision Detection, §5.1.5), vectorised.

    Parameters
    ----------
    p, a, b, c : (n, 3) float

    Returns
    -------
    q : (n, 3) float
        Closest points.
    region : (n,) int8
        ``FACE``, ``VERT_A`` ... ``EDGE_CA``: where on the triangle ``q`` lies.
    """
    ab, ac, ap = b - a, c - a, p - a
    bp, cp = p - b, p - c
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        s = 1.0 / (va + vb + vc)
        v, w = vb * s, vc * s  # interior barycentrics
        t_ab = d1 / (d1 - d3)
        t_ca = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    # Conditions in Ericson's priority order; the first that holds wins.
    conds = [
        (d1 <= 0) & (d2 <= 0),
        (d3 >= 0) & (d4 <= d3),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),
        (d6 >= 0) & (d5 <= d6),
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
    ]
    codes = [VERT_A, VERT_B, EDGE_AB, VERT_C, EDGE_CA, EDGE_BC]
    region = np.select(conds, codes, FACE).astype(np.int8)
    # Barycentric weights of b and c, in region-code order.
    wb = np.choose(region, [v, 0.0, 1.0, 0.0, t_ab, 1.0 - t_bc, 0.0])
    wc = np.choose(region, [w, 0.0, 0.0, 1.0, 0.0, t_bc, t_ca])
    q = a + wb[:, None] * ab + wc[:, None] * ac
    return q, region


def pseudonormals(vertices, faces, normals):
    """Angle-weighted vertex normals and edge normals, per face, ``(m, 7, 3)``.

    Row ``k`` of face ``f`` is the pseudonormal of region code ``k`` of that
    face: the face normal, the three vertex normals (angle-weighted sums of
    the incident face normals), the three edge normals (sums of the two
    adjacent face normals). ``(x − q) · n`` then has the sign of the signed
    distance for the closest point ``q`` of any point ``x``.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        A closed, consistently oriented manifold.
    normals : (m, 3) float
        Unit outward face normals.
    """
    m, n = len(faces), len(vertices)
    corners = vertices[faces]  # (m, 3, 3)
    angles = np.empty((m, 3))
    for k in range(3):
        u = corners[:, (k + 1) % 3] - corners[:, k]
        v = corners[:, (k + 2) % 3] - corners[:, k]
        cross = np.linalg.norm(np.cross(u, v), axis=1)
        angles[:, k] = np.arctan2(cross, _dot(u, v))
    vnorm = np.zeros((n, 3))
    for k in range(3):
        np.add.at(vnorm, faces[:, k], angles[:, k, None] * normals)
    # Edge k of a face runs from corner k to corner k + 1; its two faces are
    # found through the sorted vertex pair.
    a = faces.ravel()
    b = faces[:, [1, 2, 0]].ravel()
    keys = np.minimum(a, b) * n + np.maximum(a, b)
    _, inv = np.unique(keys, return_inverse=True)
    enorm = np.zeros((inv.max() + 1, 3))
    np.add.at(enorm, inv, np.repeat(normals, 3, axis=0))
    out = np.empty((m, 7, 3))
    out[:, FACE] = normals
    out[:, VERT_A : VERT_C + 1] = vnorm[faces]
    e = enorm[inv].reshape(m, 3, 3)  # edges ab, bc, ca
    out[:, EDGE_AB], out[:, EDGE_BC], out[:, EDGE_CA] = e[:, 0], e[:, 1], e[:, 2]
    return out


def triangle_samples(corners, spacing):
    """Centroids of a uniform subdivision of each triangle.

    Returns the sample points ``(s, 3)``, the face of each ``(s,)`` and the
    covering radius: every point of every triangle lies within it of one of
    its own samples (2/3 of the longest sub-edge bounds centroid-to-corner).
    """
    edges = np.linalg.norm(corners[:, [1, 2, 0]] - corners, axis=2).max(axis=1)
    levels = np.maximum(1, np.ceil(2 * edges / (3 * spacing))).astype(np.int64)
    pts, owner = [], []
    for n in np.unique(levels):
        sel = np.flatnonzero(levels == n)
        bary = []
        for i in range(n):
            for j in range(n - i):
                bary.append((i + 1 / 3, j + 1 / 3, n - 1 - i - j + 1 / 3))
                if i + j <= n - 2:
                    bary.append((i + 2 / 3, j + 2 / 3, n - 2 - i - j + 2 / 3))
        w = np.array(bary) / n  # (k, 3) weights of corners a, b, c
        pts.append(np.einsum("kc,mcx->mkx", w, corners[sel]).reshape(-1, 3))
        owner.append(np.repeat(sel, len(w)))
    radius = float((2 * edges / (3 * levels)).max())
    return np.vstack(pts), np.concatenate(owner), radius


def best_of_pairs(p, owner, faces_of_pairs, corners):
    """Closest point over candidate faces given as (point, face) pairs.

    Parameters
    ----------
    p : (n, 3) float
    owner : (k,) int
        The point of each pair, sorted, every point present at least once.
    faces_of_pairs : (k,) int
        The candidate face of each pair.
    corners : (m, 3, 3) float
        Triangle corners.

    Returns
    -------
    dist, q, face, region : (n,), (n, 3), (n,), (n,)
        Unsigned distance, closest point, its face and Voronoi region.
    """
    k = len(owner)
    if k == 0:
        return np.empty(0), np.empty((0, 3)), np.empty(0, dtype=np.int64), np.empty(0, np.int8)
    d2 = np.empty(k)
    q = np.empty((k, 3))
    region = np.empty(k, dtype=np.int8)
    for s in range(0, k, _CHUNK):
        sl = slice(s, s + _CHUNK)
        tri = corners[faces_of_pairs[sl]]
        pp = p[owner[sl]]
        q[sl], region[sl] = closest_on_triangles(pp, tri[:, 0], tri[:, 1], tri[:, 2])
        d2[sl] = ((pp - q[sl]) ** 2).sum(axis=1)
    # owner is sorted: the pairs of each point are one run; pick its minimum.
    starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
    best = np.minimum.reduceat(d2, starts)
    hit = np.flatnonzero(d2 == best[owner])
    first = hit[np.r_[True, owner[hit][1:] != owner[hit][:-1]]]
    return np.sqrt(d2[first]), q[first], faces_of_pairs[first], region[first]


class ClosestPoints:
    """Exact closest points, distances and signs for a closed triangle surface.

    The closest triangle of a point comes from a bounding-box tree over the
    triangles (:func:`~.tree.split_order`): the triangle of the nearest
    sample point (a k-d tree over :func:`triangle_samples`) gives an upper
    bound on the distance, and the tree is searched level by level for every
    point at once, opening only the boxes closer than the best triangle so
    far. No other triangle can be closer, so the answer is exact, and the
    work per point grows with the depth of the tree and with the triangles
    within its distance, not with the triangle count. A caller that knows
    where a point is (:class:`~.grid.SurfaceGrid`, per grid cell) can start
    its search at a few nodes below the root, with a face near it as the
    first bound.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        Closed, manifold, oriented outward.
    normals : (m, 3) float
        Unit outward face normals.
    spacing : float
        Spacing of the sample points indexed by the k-d tree.
    """

    def __init__(self, vertices, faces, normals, *, spacing):
        self.corners = vertices[faces]  # (m, 3, 3)
        self.pseudo = pseudonormals(vertices, faces, normals)
        samples, self.owner, self.radius = triangle_samples(self.corners, spacing)
        self.tree = cKDTree(samples)
        order, self.start, self.stop, self.left = split_order(self.corners.mean(axis=1), _LEAF)
        self.order = order
        # Node boxes: reduceat over [start, stop) of the triangles in tree order.
        cuts = np.column_stack([self.start, self.stop]).ravel()
        pad = np.zeros((1, 3))
        lo = np.minimum.reduceat(np.vstack([self.corners.min(axis=1)[order], pad]), cuts)[::2]
        hi = np.maximum.reduceat(np.vstack([self.corners.max(axis=1)[order], pad]), cuts)[::2]
        self.box = np.stack([lo, hi], axis=1)  # (k, 2, 3)

    def signed(self, p, result):
        """Add the sign and pseudonormal to a ``best_of_pairs`` result."""
        dist, q, face, region = result
        normal = self.pseudo[face, region]
        return dist, q, face, np.sign(_dot(p - q, normal)), normal

    def query(self, p, start=None):
        """Exact closest surface points of ``p (n, 3)``.

        ``start``, optional, is ``(first, count, nodes, seed)``: point ``i``
        is searched from the tree nodes ``nodes[first[i]:first[i] + count[i]]``,
        which must hold its closest triangle (see :func:`~.tree.frontier`),
        with the distance to face ``seed[i]`` as the first bound. Without it
        every point is searched from the root, with the face of its nearest
        sample as the first bound.

        Returns
        -------
        dist : (n,) float
            Unsigned distances.
        q : (n, 3) float
            Closest points.
        face : (n,) int
            The face each ``q`` lies on.
        sign : (n,) float
            +1 outside, -1 inside (0 only for points on the surface).
        normal : (n, 3) float
            The (unnormalised) pseudonormal at ``q``.
        """
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        n = len(p)
        dist, q = np.empty(n), np.empty((n, 3))
        face, region = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int8)
        for s in range(0, n, _BLOCK):
            sl = slice(s, s + _BLOCK)
            x = p[sl]
            if start is None:
                pt, node = np.arange(len(x)), np.zeros(len(x), dtype=np.int64)
                seed = self.owner[self.tree.query(x)[1]]
            else:
                first, count, nodes, seed = start
                pt = np.repeat(np.arange(len(x)), count[sl])
                node, seed = nodes[ranges(first[sl], count[sl])], seed[sl]
            dist[sl], q[sl], face[sl], region[sl] = self._closest(x, pt, node, seed)
        return self.signed(p, (dist, q, face, region))

    def _closest(self, p, pt, node, seed):
        """``best_of_pairs`` over the triangles under ``node`` for each ``p[pt]``.

        ``pt`` is sorted and the nodes of each point hold its closest
        triangle; the distance to face ``seed`` is the first bound.
        """
        n = len(p)
        dist, q, face, region = best_of_pairs(p, np.arange(n), seed, self.corners)
        best = dist**2
        while len(pt):
            keep = box_gap2(self.box[node], p[pt]) < best[pt]  # the box may hold a closer triangle
            pt, node = pt[keep], node[keep]
            leaf = self.left[node] < 0
            if leaf.any():
                count = self.stop[node[leaf]] - self.start[node[leaf]]
                owner = np.repeat(pt[leaf], count)  # sorted: pt stays sorted
                tri = self.order[ranges(self.start[node[leaf]], count)]
                new = np.r_[True, owner[1:] != owner[:-1]]
                who = owner[new]
                d, qq, f, r = best_of_pairs(p[who], np.cumsum(new) - 1, tri, self.corners)
                better = d < dist[who]
                w = who[better]
                dist[w], q[w], face[w], region[w] = d[better], qq[better], f[better], r[better]
                best[w] = d[better] ** 2
            inner = ~leaf
            pt = np.repeat(pt[inner], 2)
            node = np.repeat(self.left[node[inner]], 2)
            node[1::2] += 1
        return dist, q, face, region


def parity_inside(vertices, faces, lower, spacing, shape, *, shift):
    """Inside flags of the grid nodes ``lower + i * spacing`` by ray parity.

    Rays run along axis 0 through the node rows, moved sideways by ``shift``
    (a small, generic offset in axes 1 and 2) so that they miss the
    surface's edges and vertices. Every triangle marks the crossing with the
    rays its projection covers; a cumulative sum along the rows counts the
    crossings before each node.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        A closed surface.
    lower, spacing : (3,) float
    shape : (3,) int
    shift : (2,) float
        Sideways offset of the rays, in axes 1 and 2.

    Returns
    -------
    inside : shape bool
    odd_rays : int
        Rays with an odd number of crossings (0 for a closed surface).
    """
    nx, ny, nz = shape
    tri = vertices[faces]
    y = (tri[:, :, 1] - lower[1] - shift[0]) / spacing[1]  # ray j sits at y = j
    z = (tri[:, :, 2] - lower[2] - shift[1]) / spacing[2]
    j0 = np.clip(np.ceil(y.min(axis=1)), 0, ny).astype(np.int64)
    j1 = np.clip(np.floor(y.max(axis=1)), -1, ny - 1).astype(np.int64)
    k0 = np.clip(np.ceil(z.min(axis=1)), 0, nz).astype(np.int64)
    k1 = np.clip(np.floor(z.max(axis=1)), -1, nz - 1).astype(np.int64)
    nj, nk = np.maximum(j1 - j0 + 1, 0), np.maximum(k1 - k0 + 1, 0)
    count = nj * nk
    f = np.repeat(np.arange(len(faces)), count)
    local = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    jj = j0[f] + local // nk[f]
    kk = k0[f] + local % nk[f]
    # 2-D barycentrics of the ray (jj, kk) in the projected triangle.
    ya, yb, yc = y[f, 0] - jj, y[f, 1] - jj, y[f, 2] - jj
    za, zb, zc = z[f, 0] - kk, z[f, 1] - kk, z[f, 2] - kk
    wa = yb * zc - yc * zb
    wb = yc * za - ya * zc
    wc = ya * zb - yb * za
    area = wa + wb + wc
    hit = ((wa >= 0) & (wb >= 0) & (wc >= 0) | (wa <= 0) & (wb <= 0) & (wc <= 0)) & (
        area != 0
    )
    f, jj, kk = f[hit], jj[hit], kk[hit]
    w = np.stack([wa[hit], wb[hit], wc[hit]], axis=1) / area[hit, None]
    x = ((w * tri[f, :, 0]).sum(axis=1) - lower[0]) / spacing[0]
    i0 = np.clip(np.ceil(x), 0, nx).astype(np.int64)  # first node after the crossing
    marks = np.zeros((nx + 1, ny, nz), dtype=np.int32)
    np.add.at(marks, (i0, jj, kk), 1)
    crossings = np.cumsum(marks, axis=0)
    odd = int((crossings[-1] % 2).sum())
    return (crossings[:nx] % 2).astype(bool), odd
