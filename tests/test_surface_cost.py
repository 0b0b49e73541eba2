"""The exact distance of a surface: exact, and no dearer per query with more triangles."""

import numpy as np
import pytest
from surface_shapes import icosphere

import ndmesh
from ndmesh.geometry.surface import distance, grid


def _brute(points, vertices, faces):
    t = vertices[faces]
    out = np.empty(len(points))
    for i, x in enumerate(points):
        q, _ = distance.closest_on_triangles(np.tile(x, (len(t), 1)), t[:, 0], t[:, 1], t[:, 2])
        out[i] = np.sqrt(((q - x) ** 2).sum(axis=1)).min()
    return out


def _near(n, scale, seed):
    """``n`` points within ``scale`` of the unit sphere, some on it."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return u * (1 + scale * rng.uniform(-1, 1, n) * (rng.random(n) < 0.7))[:, None]


@pytest.mark.parametrize("seed", [0, 1])
def test_closest_points_are_the_nearest_of_all_triangles(seed):
    v, f = icosphere(3)
    rng = np.random.default_rng(seed)
    v = v * rng.uniform(0.7, 1.3, 3)  # an ellipsoid: no symmetry to lean on
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    cp = distance.ClosestPoints(v, f, n / np.linalg.norm(n, axis=1)[:, None], spacing=0.1)
    p = np.vstack([_near(300, 0.2, seed), rng.uniform(-3, 3, (100, 3))])
    dist, q, face, sign, _ = cp.query(p)
    np.testing.assert_allclose(dist, _brute(p, v, f), rtol=0, atol=1e-12)
    assert np.allclose(np.linalg.norm(p - q, axis=1), dist, rtol=0, atol=1e-12)
    qf, _ = distance.closest_on_triangles(q, *(v[f[face, k]] for k in range(3)))
    assert np.abs(qf - q).max() < 1e-12  # q lies on its face


def _pairs(level, monkeypatch):
    """Point-triangle distances evaluated to build a sphere's surface and answer 2000 queries."""
    count = [0]
    real = distance.closest_on_triangles

    def counted(p, a, b, c):
        count[0] += len(p)
        return real(p, a, b, c)

    monkeypatch.setattr(distance, "closest_on_triangles", counted)
    monkeypatch.setattr(grid, "closest_on_triangles", counted)
    s = ndmesh.Surface(*icosphere(level), resolution=24)
    assert s.volume > 0
    s.distance(_near(2000, 0.1, 0))
    return count[0]


def test_exact_distance_work_grows_slowly_with_the_triangles(monkeypatch):
    # 16 times the triangles of the same sphere on the same grid: the work
    # grows at most as the square root of the triangle count (a per-cell list
    # of the triangles near it grows linearly).
    coarse, fine = _pairs(3, monkeypatch), _pairs(5, monkeypatch)
    assert fine < 4 * coarse, (coarse, fine)


def _band_points(sg, n, seed):
    """Points in band cells: random ones inside and the cells' corners."""
    rng = np.random.default_rng(seed)
    cell = rng.integers(0, len(sg.band_ijk), n)
    inside = sg.lower + sg.dx * (sg.band_ijk[cell] + rng.random((n, 3)))
    corner = sg.lower + sg.dx * (sg.band_ijk[cell[: n // 4]] + rng.integers(0, 2, (n // 4, 3)))
    return np.vstack([inside, corner]), np.r_[cell, cell[: n // 4]]


@pytest.mark.parametrize("seed", [0, 1])
def test_band_cell_search_is_exact(seed):
    # Searched from each cell's start nodes with the centre's face as the
    # first bound, points anywhere in a band cell (its corners too) get the
    # distance of the nearest of all triangles.
    v, f = icosphere(3)
    v = v * np.random.default_rng(seed).uniform(0.7, 1.3, 3)
    s = ndmesh.Surface(v, f, resolution=24)
    assert s.volume > 0
    sg = s._grid
    p, cell = _band_points(sg, 400, seed)
    dist, q, face, _, _ = sg.exact(p, cell)
    np.testing.assert_allclose(dist, _brute(p, v, f), rtol=0, atol=1e-12)
    qf, _ = distance.closest_on_triangles(q, *(v[f[face, k]] for k in range(3)))
    assert np.abs(qf - q).max() < 1e-12


def test_band_cell_search_opens_fewer_boxes_than_from_the_root(monkeypatch):
    s = ndmesh.Surface(*icosphere(3), resolution=24)
    assert s.volume > 0
    sg = s._grid
    p, cell = _band_points(sg, 2000, 0)
    count = [0]
    real = distance.box_gap2

    def counted(box, x):
        count[0] += len(x)
        return real(box, x)

    monkeypatch.setattr(distance, "box_gap2", counted)
    cells = sg.exact(p, cell)[0]
    from_cells, count[0] = count[0], 0
    root = s._exact.query(p)[0]
    np.testing.assert_allclose(cells, root, rtol=0, atol=1e-12)
    assert from_cells < 0.5 * count[0], (from_cells, count[0])
