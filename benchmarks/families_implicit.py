"""The sharp features of the ``Implicit`` members of :mod:`benchmarks.families`, for the
corner and edge gaps: the corners ``(k, 3)`` and dense samples ``(s, 3)`` of the sharp
edges of a max of quadrics and planes, and of the cusp solids' rims and tips.

Each function takes the member's parameters and ``h`` and returns ``(corners, edges)``.
The cusp lines of the cusp prisms are not sharp edges of this kind (their input angle
is 0) and are not listed.
"""

import itertools

import numpy as np

from benchmarks.families_sweeps import DENSE


def circle(centre, radius, axis, h):
    """Samples ``(k, 3)`` of a circle about ``axis`` (a unit vector) at spacing h / DENSE."""
    axis = np.asarray(axis, float)
    u = np.cross(axis, [1.0, 0, 0] if abs(axis[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    t = np.linspace(0, 2 * np.pi, max(8, int(np.ceil(DENSE * 2 * np.pi * radius / h))), endpoint=False)
    return np.asarray(centre, float) + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def ellipse(ax, ay, z, h):
    t = np.linspace(0, 2 * np.pi, max(8, int(np.ceil(DENSE * 2 * np.pi * max(ax, ay) / h))), endpoint=False)
    return np.column_stack([ax * np.cos(t), ay * np.sin(t), np.full_like(t, z)])


def lens(r, e, h):
    return np.empty((0, 3)), circle([0, 0, 0], np.sqrt(r * r - e * e / 4), [1, 0, 0], h)


def capped_cylinder(ax, ay, c, h):
    return np.empty((0, 3)), np.vstack([ellipse(ax, ay, z, h) for z in (-c, c)])


def capped_hyperboloid(r, k, c, h):
    rim = np.sqrt(r * r + c * c / (k * k))
    return np.empty((0, 3)), np.vstack([circle([0, 0, z], rim, [0, 0, 1], h) for z in (-c, c)])


def cone(k, h):
    return np.zeros((1, 3)), circle([0, 0, 1], k, [0, 0, 1], h)


def spindle(h):
    return np.array([[0, 0, -1.0], [0, 0, 1.0]]), np.empty((0, 3))


def cut_ball(normals, offsets, h, tol=1e-9):
    """The unit ball cut by the planes ``normals (m, 3)·x <= offsets (m,)``: the corners
    where three surfaces meet and the samples of the arcs and segments where two do."""
    normals, offsets = np.asarray(normals, float), np.asarray(offsets, float)

    def f(p):
        return np.max([(p**2).sum(1) - 1] + [p @ n - o for n, o in zip(normals, offsets)], axis=0)

    corners, edges = [], []
    m = len(normals)
    for i, j in itertools.combinations(range(m), 2):  # the line where planes i and j cross
        d = np.cross(normals[i], normals[j])
        if np.linalg.norm(d) < 1e-12:
            continue
        d /= np.linalg.norm(d)
        p0 = np.linalg.lstsq(np.array([normals[i], normals[j], d]), [offsets[i], offsets[j], 0], rcond=None)[0]
        t = np.linspace(-2, 2, int(np.ceil(4 * DENSE / h)))
        line = p0 + t[:, None] * d
        edges.append(line[np.abs(f(line)) < tol])
        b = p0 @ d
        disc = b * b - (p0 @ p0 - 1)
        if disc > 0:  # where the line meets the sphere
            corners += [p0 + s * d for s in (-b - np.sqrt(disc), -b + np.sqrt(disc))]
        for k in range(j + 1, m):
            A = normals[[i, j, k]]
            if abs(np.linalg.det(A)) > 1e-12:
                corners.append(np.linalg.solve(A, offsets[[i, j, k]]))
    for n, o in zip(normals, offsets):  # the circle where plane and sphere cross
        if abs(o) < 1:
            rim = circle(o * n, np.sqrt(1 - o * o), n, h)
            edges.append(rim[np.abs(f(rim)) < tol])
    corners = np.array(corners).reshape(-1, 3)
    return corners[np.abs(f(corners)) < tol], np.vstack(edges)
