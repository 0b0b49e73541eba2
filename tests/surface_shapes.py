"""Closed triangle surfaces built from scratch for the surface tests."""

import numpy as np


def icosphere(level=2, radius=1.0):
    """A sphere: the icosahedron subdivided ``level`` times, outward faces."""
    t = (1 + 5**0.5) / 2
    v = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
        dtype=float,
    )
    f = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    )
    for _ in range(level):
        v, f = _subdivided(v, f)
    return radius * v / np.linalg.norm(v, axis=1)[:, None], f


def _subdivided(v, f):
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(e, axis=0, return_inverse=True)
    mid = len(v) + inv.reshape(3, -1).T  # midpoints of edges ab, bc, ca
    v = np.vstack([v, v[uniq].mean(axis=1)])
    a, b, c = f.T
    ab, bc, ca = mid.T
    f = np.concatenate([np.c_[a, ab, ca], np.c_[b, bc, ab], np.c_[c, ca, bc], np.c_[ab, bc, ca]])
    return v, f


def cube(n=4, lower=(0.0, 0.0, 0.0), side=1.0):
    """The cube ``[lower, lower + side]³``, each face an n×n grid of square pairs.

    Each face has its own copy of its edge vertices (as in an STL file); the
    Surface merges them.
    """
    s = np.linspace(0, 1, n + 1)
    u, w = np.meshgrid(s, s, indexing="ij")
    grid = np.c_[u.ravel(), w.ravel()]
    q = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    quads = np.c_[q[:-1, :-1].ravel(), q[1:, :-1].ravel(), q[1:, 1:].ravel(), q[:-1, 1:].ravel()]
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    verts, faces = [], []
    for axis in range(3):
        for side_ in (0.0, 1.0):
            p = np.insert(grid, axis, side_, axis=1)
            t = tris.copy()
            # Outward: flip the faces whose normal points inward.
            a, b, c = p[t[0]]
            normal = np.cross(b - a, c - a)
            if (normal[axis] > 0) != (side_ == 1.0):
                t = t[:, ::-1]
            faces.append(t + sum(len(x) for x in verts))
            verts.append(p)
    return np.asarray(lower) + side * np.vstack(verts), np.vstack(faces)


def torus(R=1.0, r=0.4, nu=48, nv=24):
    """A torus around the z axis, outward faces."""
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)
    U, V = np.meshgrid(u, v, indexing="ij")
    pts = np.c_[
        ((R + r * np.cos(V)) * np.cos(U)).ravel(),
        ((R + r * np.cos(V)) * np.sin(U)).ravel(),
        (r * np.sin(V)).ravel(),
    ]
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * nv + j).ravel()
    b = (((i + 1) % nu) * nv + j).ravel()
    c = (((i + 1) % nu) * nv + (j + 1) % nv).ravel()
    d = (i * nv + (j + 1) % nv).ravel()
    return pts, np.concatenate([np.c_[a, b, c], np.c_[a, c, d]])


def rounded_prism(width=2.0, depth=1.0, radius=0.3, height=1.0, n_arc=8):
    """A prism over a ``width × depth`` rectangle whose corners are rounded to ``radius``.

    Each rounded corner is ``n_arc`` segments, so the sides turn by less than
    30° between faces and only the two rims are sharp: closed curves that
    bend with ``radius`` at the corners (``width = depth = 2·radius``: a
    cylinder). The caps are fans round their centres; faces point outward.
    """
    cx, cy = width / 2 - radius, depth / 2 - radius
    ring = []
    for k, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
        a = np.pi / 2 * (k + np.linspace(0, 1, n_arc + 1))
        ring.append(np.c_[sx * cx + radius * np.cos(a), sy * cy + radius * np.sin(a)])
    ring = np.vstack(ring)
    keep = np.r_[True, np.linalg.norm(np.diff(ring, axis=0), axis=1) > 1e-12 * width]
    ring = ring[keep]
    if np.linalg.norm(ring[-1] - ring[0]) <= 1e-12 * width:
        ring = ring[:-1]
    n = len(ring)
    pts = np.vstack([np.c_[ring, np.zeros(n)], np.c_[ring, np.full(n, height)],
                     [[0, 0, 0], [0, 0, height]]])
    i = np.arange(n)
    j = (i + 1) % n
    sides = np.concatenate([np.c_[i, j, j + n], np.c_[i, j + n, i + n]])
    caps = np.concatenate([np.c_[np.full(n, 2 * n), j, i], np.c_[np.full(n, 2 * n + 1), i + n, j + n]])
    return pts, np.concatenate([sides, caps])
