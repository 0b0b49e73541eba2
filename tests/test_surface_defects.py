"""Dirty surfaces: the winding number, self-intersections, holes, soups and sheets."""

import numpy as np
import pytest
from surface_shapes import icosphere

import ndmesh
from ndmesh.errors import GeometryError
from ndmesh.geometry.surface.topology import winding_numbers
from ndmesh.geometry.surface.winding import WindingNumber


def _backends():
    out = ["numpy"]
    try:
        import igl  # noqa: F401
    except ImportError:
        pass
    else:
        out.append("libigl")
    return out


def dented_ball():
    """A ball whose cap near +x is pushed in and through the far side (one shell).

    The dent is a tunnel from x = 0.9 to x = -1.3: inside it (and in its tip
    beyond the far wall) the winding number is 0 or -1, so it is outside.
    """
    v, f = icosphere(3)
    cap = v[:, 0] > 0.9
    t = (v[cap, 0] - 0.9) / 0.1
    v = v.copy()
    v[cap, 0] = 0.9 - 2.2 * t
    return v, f


@pytest.mark.parametrize("backend", _backends())
def test_fast_winding_number_matches_the_exact_sum(backend):
    v, f = dented_ball()
    rng = np.random.default_rng(3)
    p = rng.uniform(-1.5, 1.5, size=(600, 3))
    exact = winding_numbers(p, v, f)
    fast = WindingNumber(v, f, backend=backend)(p)
    assert np.abs(fast - exact).max() < 0.1
    assert np.array_equal(fast >= 0.5, exact >= 0.5)


def test_winding_number_counts_overlapping_and_nested_shells():
    v, f = icosphere(2)
    # Two overlapping balls, and an inside-out one (a cavity) in the first only.
    v2 = np.vstack([v, v + [0.8, 0, 0], 0.2 * v - [0.5, 0, 0]])
    f2 = np.vstack([f, f + len(v), f[:, ::-1] + 2 * len(v)])
    p = np.array([[0.4, 0.5, 0], [-0.85, 0, 0], [-0.5, 0, 0], [3.0, 0, 0]])
    w = WindingNumber(v2, f2, backend="numpy")(p)
    assert np.allclose(w, [2, 1, 0, 0], atol=0.05)


def test_a_self_intersecting_shell_is_meshed_by_winding_number():
    v, f = dented_ball()
    s = ndmesh.Surface(v, f)
    p = np.array([[-0.2, 0, 0], [0, 0.7, 0], [-1.2, 0, 0], [0, 0, 0], [0, 0, -0.8]])
    truth = winding_numbers(p, v, f) >= 0.5
    assert np.array_equal(s(p) < 0, truth)
    assert not truth[0] and truth[1] and not truth[2]
    r = s.report
    assert r["sign"] == "winding number" and r["ambiguous_nodes"] + r["odd_rays"] > 0
    assert "winding number" in r["note"]
    with pytest.raises(GeometryError, match="ambiguous.*winding"):
        ndmesh.Surface(v, f, winding=False)(p)
    mesh = ndmesh.generate(s, 0.3, strict=False)
    assert mesh.info["surface"]["sign"] == "winding number"
    centroids = mesh.points[mesh.cells].mean(axis=1)
    assert (winding_numbers(centroids, v, f) >= 0.5).mean() > 0.95  # the solid, not its dent


def test_clean_surface_keeps_ray_parity_and_says_so():
    s = ndmesh.Surface(*icosphere(2))
    assert s.report["sign"] == "ray parity" and s.report["note"] == "clean closed surface"
    forced = ndmesh.Surface(*icosphere(2), winding=True)
    p = np.random.default_rng(0).uniform(-1.2, 1.2, size=(300, 3))
    assert forced.report["sign"] == "winding number"
    assert np.array_equal(forced(p) < 0, s(p) < 0)


def test_a_small_hole_is_named_and_closed_by_repair():
    v, f = icosphere(3)
    gone = np.flatnonzero(v[f].mean(axis=1)[:, 2] > 0.97)  # a cap of faces at the top
    open_f = np.delete(f, gone, axis=0)
    with pytest.raises(GeometryError, match=r"open: \d+ boundary edges in 1 hole .*repair=True"):
        ndmesh.Surface(v, open_f)
    s = ndmesh.Surface(v, open_f, repair=True)
    assert s.report["holes_closed"] == 1 and "closed 1 hole" in s.report["note"]
    whole = ndmesh.Surface(v, f)
    assert np.isclose(s.volume, whole.volume, rtol=1e-2)
    d = s(np.array([[0, 0, 0.9], [0, 0, 1.2]]))
    assert d[0] < 0 < d[1]


def test_unmerged_vertices_are_named_and_merged_by_repair():
    v, f = icosphere(2)
    rng = np.random.default_rng(5)
    soup = v[f].reshape(-1, 3) + rng.uniform(-1e-9, 1e-9, size=(3 * len(f), 3))
    faces = np.arange(len(soup)).reshape(-1, 3)
    with pytest.raises(GeometryError, match="unmerged vertices.*repair=True"):
        ndmesh.Surface(soup, faces)
    s = ndmesh.Surface(soup, faces, repair=True)
    assert s.report["vertices_merged"] > 0 and s.report["holes_closed"] == 0
    assert np.isclose(s.volume, ndmesh.Surface(v, f).volume, rtol=1e-6)


def test_a_triangle_soup_is_refused_with_counts_and_places():
    rng = np.random.default_rng(2)
    v = rng.uniform(size=(60, 3))
    f = np.arange(60).reshape(-1, 3)
    for repair in (False, True):
        with pytest.raises(GeometryError, match=r"encloses no volume.*triangle soup.*60 boundary "
                                                r"edges in 20 open loops.*around \("):
            ndmesh.Surface(v, f, repair=repair)


def test_an_open_sheet_is_refused_even_with_repair():
    v, f = icosphere(2)
    half = f[v[f].mean(axis=1)[:, 2] > 0]  # a hemisphere
    for repair in (False, True):
        with pytest.raises(GeometryError, match="encloses no volume.*open sheet.*1 open loop"):
            ndmesh.Surface(v, half, repair=repair)


def test_a_doubled_surface_is_one_solid():
    v, f = icosphere(2)
    s = ndmesh.Surface(np.vstack([v, v]), np.vstack([f, f + len(v)]))
    d = s(np.array([[0, 0, 0], [0, 0, 1.5]]))
    assert d[0] < 0 < d[1]
    assert np.isclose(s.volume, ndmesh.Surface(v, f).volume, rtol=1e-6)


def test_a_plate_thinner_than_the_default_grid_is_not_empty():
    from surface_shapes import cube

    v, f = cube(2)
    v = v * [1.0, 1.0, 0.004]  # 1 x 1 x 0.004: thinner than 1/160 of its size
    s = ndmesh.Surface(v, f)
    assert s.spacing < 0.004 / 1.5
    d = s(np.array([[0.5, 0.5, 0.002], [0.3, 0.7, 0.001], [0.5, 0.5, 0.01]]))
    assert d[0] < 0 and d[1] < 0 and d[2] > 0
    coarse = ndmesh.Surface(v, f, resolution=64)  # the old default: no node inside
    with pytest.raises(GeometryError, match="no negative sample"):
        coarse(np.array([[0.5, 0.5, 0.002]]))


def test_solid_faces_leave_out_the_faces_inside_the_solid():
    v, f = icosphere(2)
    clean = ndmesh.Surface(v, f)
    assert np.array_equal(np.sort(clean.solid_faces, axis=1), np.sort(clean.faces, axis=1))
    two = ndmesh.Surface(np.vstack([v, v + [1.0, 0, 0]]), np.vstack([f, f + len(v)]))
    kept = two.solid_faces
    assert len(kept) == len(two.faces) - two.report["interior_faces"] > 0
    assert np.array_equal(two.vertices[: len(v)], v)  # the first shell's vertices come first
    other = np.where(kept[:, :1] < len(v), [1.0, 0, 0], [0.0, 0, 0])
    inside = np.linalg.norm(two.vertices[kept].mean(axis=1) - other, axis=1) < 0.95
    assert not inside.any()  # no kept face lies inside the other ball
