"""The cells of a slice: VTK-ordered simplices, wedges, pyramids and quads.

Their orientation, their conforming split into simplices (each
quadrilateral face by its diagonal through its lowest point id), and the
faces that bound a set of them. Plain functions on ``points (n, k)`` and
``cells (m, n_t) int``.
"""

from math import factorial

import numpy as np

from .linalg import det

# Faces of each cell type in VTK order, for the boundary of a slice.
FACES = {
    "tetra": [(0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2)],
    "wedge": [(0, 2, 1), (3, 4, 5), (0, 1, 4, 3), (1, 2, 5, 4), (2, 0, 3, 5)],
    "pyramid": [(0, 3, 2, 1), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)],
    "triangle": [(0, 1), (1, 2), (2, 0)],
    "quad": [(0, 1), (1, 2), (2, 3), (3, 0)],
}


def signed(P, simplices):
    """Signed volumes ``(m,)`` of simplices ``(m, k + 1)`` of points ``(n, k)``."""
    if len(simplices) == 0:
        return np.zeros(0)
    k = P.shape[1]
    return det(P[simplices[:, 1:]] - P[simplices[:, :1]]) / factorial(k)


def oriented(kind, c, P):
    """Cells reordered to VTK's positive orientation."""
    if kind in ("tetra", "triangle"):
        flip = signed(P, c) < 0
        c = c.copy()
        c[flip, :2] = c[flip, 1::-1]
        return c
    if kind == "wedge":
        flip = signed(P, c[:, [0, 1, 2, 3]]) < 0
        return np.where(flip[:, None], c[:, [0, 2, 1, 3, 5, 4]], c)
    if kind == "pyramid":
        flip = signed(P, c[:, [0, 1, 2, 4]]) < 0
        return np.where(flip[:, None], c[:, [0, 3, 2, 1, 4]], c)
    flip = signed(P, c[:, [0, 1, 2]]) < 0  # quad
    return np.where(flip[:, None], c[:, [0, 3, 2, 1]], c)


def split_quad(q):
    """Two triangles ``(2m, 3)`` per quad ``(m, 4)``, cut through its lowest point."""
    through02 = np.minimum(q[:, 0], q[:, 2]) < np.minimum(q[:, 1], q[:, 3])
    first = np.where(through02[:, None], q[:, [0, 1, 2]], q[:, [1, 2, 3]])
    second = np.where(through02[:, None], q[:, [0, 2, 3]], q[:, [1, 3, 0]])
    return np.stack([first, second], axis=1).reshape(-1, 3)


def _split_wedge(w):
    """Three tetrahedra per wedge ``(m, 6)``: ``(3m, 4)``, by the lowest-id rule."""
    # Rotate each wedge so that its lowest point is vertex 0 (6 symmetries).
    perms = np.array(
        [[0, 1, 2, 3, 4, 5], [1, 2, 0, 4, 5, 3], [2, 0, 1, 5, 3, 4],
         [3, 5, 4, 0, 2, 1], [4, 3, 5, 1, 0, 2], [5, 4, 3, 2, 1, 0]]
    )  # fmt: skip
    r = np.take_along_axis(w, perms[np.argmin(w, axis=1)], axis=1)
    apex = r[:, [0, 3, 4, 5]]  # vertex 0 with the opposite triangle
    diag15 = np.minimum(r[:, 1], r[:, 5]) < np.minimum(r[:, 2], r[:, 4])
    t2 = np.where(diag15[:, None], r[:, [0, 1, 2, 5]], r[:, [0, 1, 2, 4]])
    t3 = np.where(diag15[:, None], r[:, [0, 1, 5, 4]], r[:, [0, 2, 5, 4]])
    return np.stack([apex, t2, t3], axis=1).reshape(-1, 4)


def _split_pyramid(p):
    """Two tetrahedra per pyramid ``(m, 5)``: ``(2m, 4)``."""
    tri = split_quad(p[:, :4])
    return np.column_stack([tri, np.repeat(p[:, 4], 2)])


SPLIT = {"wedge": (_split_wedge, 3), "pyramid": (_split_pyramid, 2), "quad": (split_quad, 2)}


def simplices_of(kind, c, P):
    """The split of ``c`` into positively oriented simplices, and each one's owner row."""
    if kind not in SPLIT:
        return c, np.arange(len(c))
    split, count = SPLIT[kind]
    simplex = "tetra" if c.shape[1] > 4 else "triangle"
    return oriented(simplex, split(c), P), np.repeat(np.arange(len(c)), count)


def boundary(cells, P):
    """Faces used by one cell only, as outward simplices ``(b, k)``."""
    faces = []
    for kind, c in cells.items():
        for local in FACES[kind]:
            faces.append(c[:, list(local)])
    if not faces:
        return np.zeros((0, P.shape[1]), dtype=np.int64)
    once = []
    for width in sorted({f.shape[1] for f in faces}):
        same = np.concatenate([f for f in faces if f.shape[1] == width])
        _, inverse, counts = np.unique(
            np.sort(same, axis=1), axis=0, return_inverse=True, return_counts=True
        )
        once.append(same[counts[inverse.ravel()] == 1])
    tri = [f if f.shape[1] == P.shape[1] else split_quad(f) for f in once]
    return np.concatenate(tri)
