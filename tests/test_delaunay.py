"""Delaunay restricted to the domain: which cells are kept."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull, QhullError

import ndmesh
from ndmesh.distmesh import delaunay
from ndmesh.distmesh.delaunay import (
    FLAT,
    delaunay_cells,
    inside_simplices,
    volume_length,
)
from ndmesh.errors import GeometryError
from ndmesh.simplices import signed_volumes

DATA = Path(__file__).parent / "data"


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


def test_degenerate_4d_points_are_triangulated():
    # Points of a 4-D space-time cylinder's loop (with far corners) on which
    # Qhull's default Delaunay failed with a wide-merge topology error: its
    # rims are 2-spheres in parallel hyperplanes, all on one 3-sphere.
    p = np.load(DATA / "qhull_wide_merge_4d.npz")["points"]
    t = delaunay_cells(p)
    assert t.min() >= 0 and t.max() < len(p)
    v = np.abs(signed_volumes(p, t))
    assert np.isclose(v.sum(), ConvexHull(p).volume, rtol=1e-9)  # the cells tile the hull


@pytest.mark.parametrize("d", [2, 3, 4])
def test_far_corners_add_no_flat_cells(d):
    # Points on a sphere, as the boundary points of a ball are. The corners of
    # an exact box are co-spherical and four to a plane: Qhull merged them and
    # left zero-volume cells among them (4-D: 24 here, 3-D: 1).
    x = np.random.default_rng(0).normal(size=(400, d))
    x /= np.sqrt((x**2).sum(axis=1))[:, None]
    corners = delaunay._far_corners(x)
    assert len(corners) == 2**d and (np.abs(corners) > 2.5).all()  # far outside the points
    X = np.vstack([x, corners])
    v = np.abs(signed_volumes(X, delaunay_cells(X)))
    assert v.min() > 1e-12 * v.max()
    assert np.isclose(v.sum(), ConvexHull(X).volume, rtol=1e-9)  # and they tile the hull


def test_zero_volume_filler_cells_leave_no_crack():
    # Final-triangulation input of a 4-D space-time cylinder (h=0.4, seed 1):
    # four rim points lie in one plane, and Qhull fills them with zero-volume
    # cells, one of which has a vertex 0.8 h inside. Dropping it would leave
    # a crack whose facets pass for boundary.
    data = np.load(DATA / "qhull_rim_crack_4d.npz")
    p, on, h = data["points"], data["on_boundary"], float(data["h"])
    ball = ndmesh.Implicit(
        lambda x: np.sqrt((x[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, 1.1]]
    )
    cylinder = ball & ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, 1])
    args = (cylinder.distance, float(data["geps"]), h, 1e-8, on, float(data["flat_geps"]))
    assert delaunay._inside(p, False, *args, cylinder.gradient)[1]  # the default Qhull call cracks
    t = inside_simplices(
        p, cylinder.distance, float(data["geps"]), h=h, on_boundary=on,
        flat_geps=float(data["flat_geps"]), gradient=cylinder.gradient,
    )
    mesh = ndmesh.Mesh(p, t)
    assert (mesh.volumes() > 0).all()
    bf = mesh.boundary_facets()
    assert on[bf].all()  # every boundary facet is made of boundary points
    ridges = np.sort(np.concatenate([np.delete(bf, i, axis=1) for i in range(4)]), axis=1)
    assert (np.unique(ridges, axis=0, return_counts=True)[1] == 2).all()  # and closed


def test_qhull_failure_falls_back_to_joggle_then_says_what_to_fix(monkeypatch):
    real = delaunay.Delaunay
    calls = []

    def failing_default(points, qhull_options=None):
        calls.append(qhull_options)
        if qhull_options is None:
            raise QhullError("QH6271 qhull topology error (simulated)")
        return real(points, qhull_options=qhull_options)

    monkeypatch.setattr(delaunay, "Delaunay", failing_default)
    p = np.random.default_rng(0).random((60, 3))
    t = delaunay_cells(p)
    assert calls == [None, delaunay.JOGGLED]
    assert np.isclose(np.abs(signed_volumes(p, t)).sum(), ConvexHull(p).volume)

    def always_failing(points, qhull_options=None):
        raise QhullError("QH6214 qhull input error: not enough points (simulated)")

    monkeypatch.setattr(delaunay, "Delaunay", always_failing)
    with pytest.raises(GeometryError, match="too small for h.*QH6214"):
        delaunay_cells(p)
