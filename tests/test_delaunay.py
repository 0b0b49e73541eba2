"""Delaunay restricted to the domain: which cells are kept."""

import numpy as np

import ndmesh
from ndmesh.delaunay import FLAT, inside_simplices, volume_length


def _one_cell(points, domain, h):
    on = np.abs(domain.distance(points)) <= 1e-12
    return inside_simplices(points, domain.distance, 1e-3 * h, h=h, on_boundary=on, flat_geps=0.1 * h)


def test_flat_cap_on_a_sphere_is_dropped():
    h = 0.1  # four points on the unit sphere around the pole: a flat sliver
    pts = np.array([[np.sin(a) * np.cos(t), np.sin(a) * np.sin(t), np.cos(a)]
                    for a, t in ((0.05, 0.0), (0.08, 1.6), (0.05, 3.1), (0.08, 4.7))])
    assert volume_length(pts, np.array([[0, 1, 2, 3]]))[0] < FLAT
    assert len(_one_cell(pts, ndmesh.Ball([0, 0, 0], 1.0), h)) == 0


def test_shallow_well_shaped_cell_between_boundary_points_is_kept():
    h = 0.1  # two faces of a box meet at an edge; a good cell spans them, centroid shallow
    pts = np.array([[0, 0, 0], [h, 0, 0], [h / 2, 0, 0.8 * h], [h / 2, 0.3 * h, 0]]) + [0.5, 0, 0]
    box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    assert -0.1 * h < box.distance(pts.mean(axis=0, keepdims=True))[0] < 0
    assert volume_length(pts, np.array([[0, 1, 2, 3]]))[0] > FLAT
    cells = _one_cell(pts, box, h)
    assert len(cells) == 1 and ndmesh.Mesh(pts, cells).volumes()[0] > 0


def test_regular_simplex_has_volume_length_one():
    tri = np.array([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]])
    tet = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1.0]])
    for p in (tri, tet):
        assert np.isclose(volume_length(p, np.arange(len(p))[None]), 1.0)
