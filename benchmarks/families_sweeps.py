"""The sweep families of :mod:`benchmarks.families`: extrusions and revolutions of random
polygons, and the check that the input's sharp features are kept.

A member is a random star-shaped polygon (5–9 vertices, every interior angle
between ``MIN_ANGLE`` and ``360° − MIN_ANGLE``) extruded along z, or revolved
about z: either a ring (the polygon off the axis) or a solid whose profile
has one edge on the axis. Its facts add the input's corners ``(k, 3)`` and
dense samples of its sharp edges ``(s, 3)``, which :func:`feature_gaps`
measures against the mesh: every corner must be a mesh vertex and every
edge sample within ``EDGE_GAP·h`` of a boundary edge of the mesh.
"""

import numpy as np
from scipy.spatial import cKDTree

from ndmesh import Extrusion, Polygon, Revolution
from ndmesh.geometry.tips import corner_angles
from ndmesh.simplices import boundary_facets, edges

MIN_ANGLE = 50.0  # degrees: the smallest interior angle a drawn polygon may have
EDGE_GAP, CORNER_GAP = 0.05, 1e-9  # times h: the targets (a corner is a vertex)
DENSE = 20  # edge samples per h
NEAREST = 32  # boundary edges whose midpoints are nearest an edge sample, checked exactly


def star(rng, *, angles=(0.0, 2 * np.pi), radii=(0.5, 1.0), closed=True):
    """Vertices ``(m, 2)`` at sorted random polar angles within ``angles`` and random radii.

    Closed: 5–9 vertices round the whole circle. Open (a fan from ``angles[0]`` to
    ``angles[1]``): 3–6 vertices strictly between them. Redrawn until every interior
    angle of the polygon the caller closes lies in ``[MIN_ANGLE, 360° − MIN_ANGLE]``.
    """
    lo, hi = angles
    m = int(rng.integers(5, 10) if closed else rng.integers(3, 7))
    gap = 0.5 * (hi - lo) / m  # no two polar angles closer than half the even spacing
    while True:
        t = np.sort(rng.uniform(lo, hi, m))
        if closed and np.diff(np.r_[t, t[0] + 2 * np.pi]).min() < gap:
            continue
        if not closed and np.diff(np.r_[lo, t, hi]).min() < gap:
            continue
        r = rng.uniform(*radii, m)
        return np.column_stack([r * np.cos(t), r * np.sin(t)])


def _angles_ok(a):
    return bool(a.min() >= MIN_ANGLE and a.max() <= 360 - MIN_ANGLE)


def _moments(v):
    """Area and first moment about the axis r = 0 (``∫ r dA``) of the simple polygon ``v (m, 2)``."""
    x, y = v.T
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    s = np.sign(cross.sum())
    return s * cross.sum() / 2, s * ((x + xn) * cross).sum() / 6


def _dense(a, b, h):
    """Points from ``a (3,)`` to ``b (3,)`` at spacing about ``h / DENSE``, ``(k, 3)``."""
    n = max(2, int(np.ceil(DENSE * np.linalg.norm(b - a) / h)) + 1)
    return a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)


def extrusion(rng, h_of):
    """A random star polygon (size 1–2) extruded along z to a height of 0.5–1.5."""
    scale = rng.uniform(1.0, 2.0)
    while not _angles_ok(corner_angles(v := scale * star(rng))):
        pass
    z1 = rng.uniform(0.5, 1.5)
    area = _moments(v)[0]
    h = h_of(area * z1)
    corners = np.vstack([np.c_[v, np.zeros(len(v))], np.c_[v, np.full(len(v), z1)]])
    m = len(v)
    sides = [(corners[i], corners[i + m]) for i in range(m)]
    rims = [(corners[i + k], corners[(i + 1) % m + k]) for k in (0, m) for i in range(m)]
    edge_samples = np.vstack([_dense(a, b, h) for a, b in sides + rims])
    angle = min(90.0, float(corner_angles(v).min()))
    return Extrusion(Polygon(v), z1), h, {
        "angle": angle, "volume": area * z1, "corners": corners, "edges": edge_samples,
        "member": f"{m}-gon, height {z1:.2f}, smallest input angle {angle:.0f}°",
    }


def revolution(rng, h_of):
    """A random star polygon revolved about z: a ring (kind 0, the polygon 0.2–0.6 off the
    axis) or a solid (kind 1, a fan of 3–6 vertices closed by an edge on the axis)."""
    kind = int(rng.integers(2))
    while True:
        if kind == 0:
            v = star(rng)
            v[:, 0] += rng.uniform(0.2, 0.6) - v[:, 0].min()
        else:
            r0, r1 = rng.uniform(0.5, 1.0, 2)
            v = np.vstack([[0.0, -r0], star(rng, angles=(-np.pi / 2, np.pi / 2), closed=False), [0.0, r1]])
        on = v[:, 0] == 0
        inputs = np.where(on, 2, 1) * corner_angles(v)  # a corner on the axis: a cone of apex 2β
        if _angles_ok(inputs):
            break
    moment = _moments(v)[1]
    volume = 2 * np.pi * moment
    h = h_of(volume)
    off = v[~on]
    corners = np.c_[np.zeros((on.sum(), 2)), v[on, 1]]
    circles = []
    for r, z in off:
        n = max(8, int(np.ceil(DENSE * 2 * np.pi * r / h)))
        a = np.linspace(0, 2 * np.pi, n, endpoint=False)
        circles.append(np.c_[r * np.cos(a), r * np.sin(a), np.full(n, z)])
    angle = float(inputs.min())
    name = ["ring", "solid"][kind]
    return Revolution(Polygon(v)), h, {
        "angle": angle, "volume": volume, "corners": corners, "edges": np.vstack(circles),
        "member": f"{name}, {len(v)}-gon, smallest input angle {angle:.0f}°",
    }


def feature_gaps(points, cells, corners, edge_samples):
    """How far the mesh is from keeping the input's sharp features.

    Parameters
    ----------
    points : (n, 3) float
    cells : (m, 4) int
    corners : (k, 3) float
        The input's corners.
    edge_samples : (s, 3) float
        Dense samples of the input's sharp edges.

    Returns
    -------
    corner_gap, edge_gap : float
        The largest distance from a corner to its nearest mesh vertex, and from
        an edge sample to its nearest boundary edge of the mesh (the one-sided
        Hausdorff distance from the sharp edges to the boundary edges).
    """
    corner_gap = float(cKDTree(points).query(corners)[0].max()) if len(corners) else 0.0
    if not len(edge_samples):
        return corner_gap, 0.0
    e = edges(boundary_facets(cells))
    a, b = points[e[:, 0]], points[e[:, 1]]
    k = min(NEAREST, len(e))
    _, near = cKDTree(0.5 * (a + b)).query(edge_samples, k=k)
    near = near.reshape(len(edge_samples), k)
    ab, ax = b[near] - a[near], edge_samples[:, None] - a[near]  # (s, k, 3)
    t = np.clip((ab * ax).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0.0, 1.0)
    gap = np.linalg.norm(ax - t[..., None] * ab, axis=-1).min(axis=1)
    return corner_gap, float(gap.max())
