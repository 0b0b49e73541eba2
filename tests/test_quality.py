"""Per-cell quality metrics: analytic values, invariances, consistency, VTK, round trips."""

import itertools
import json
from math import factorial

import numpy as np
import pytest
from extras import needs
from scipy.spatial import Delaunay

from ndmesh import quality
from ndmesh.errors import NdmeshError
from ndmesh.mesh import Mesh
from ndmesh.simplices import oriented, signed_volumes

DIMS = (2, 3, 4)


def positive(points, cells):
    """Cells reordered to positive orientation."""
    return oriented(points, np.asarray(cells))


def regular_simplex(d):
    """Unit-edge regular d-simplex: the scaled basis of R^(d+1), projected to R^d."""
    e = np.eye(d + 1) / np.sqrt(2)
    e -= e.mean(axis=0)
    basis = np.linalg.svd(e)[2][:d]
    p = e @ basis.T
    return p, positive(p, [list(range(d + 1))])


def corner_simplex(d):
    p = np.vstack([np.zeros(d), np.eye(d)])
    return p, positive(p, [list(range(d + 1))])


def random_simplices(d, m, seed):
    rng = np.random.default_rng(seed)
    p = rng.standard_normal((m * (d + 1), d))
    return p, positive(p, np.arange(m * (d + 1)).reshape(m, d + 1))


def lattice_mesh(d, n=4, seed=0):
    rng = np.random.default_rng(seed)
    g = np.array(list(itertools.product(*[np.linspace(0, 1, n)] * d)))
    p = g + rng.uniform(-0.15, 0.15, g.shape) / n
    return Mesh(p, positive(p, Delaunay(p).simplices), {"h": 1 / (n - 1)})


def single(points):
    p = np.asarray(points, dtype=float)
    return p, positive(p, [list(range(len(p)))])


def random_rotation(d, rng):
    q, r = np.linalg.qr(rng.standard_normal((d, d)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


# -- analytic values ---------------------------------------------------------


@pytest.mark.parametrize("d", DIMS)
def test_regular_simplex(d):
    p, c = regular_simplex(d)
    np.testing.assert_allclose(quality.radius_ratio(p, c), 1.0, atol=1e-12)
    np.testing.assert_allclose(quality.mean_ratio(p, c), 1.0, atol=1e-12)
    angles = quality.dihedral_angles(p, c)
    assert angles.shape == (1, d * (d + 1) // 2)
    np.testing.assert_allclose(angles, np.degrees(np.arccos(1 / d)), atol=1e-9)
    np.testing.assert_allclose(quality.edge_ratio(p, c), 1.0, atol=1e-12)
    R = np.sqrt(d / (2 * (d + 1)))
    np.testing.assert_allclose(quality.circumradius(p, c), R, rtol=1e-12)
    np.testing.assert_allclose(
        quality.inradius(p, c), 1 / np.sqrt(2 * d * (d + 1)), rtol=1e-12
    )
    np.testing.assert_allclose(quality.radius_edge_ratio(p, c), R, rtol=1e-12)
    np.testing.assert_allclose(
        quality.signed_volume(p, c), quality.regular_volume(d), rtol=1e-12
    )


@pytest.mark.parametrize("d", DIMS)
def test_right_corner_simplex(d):
    p, c = corner_simplex(d)
    V = 1 / factorial(d)
    facets = d / factorial(d - 1) + quality.regular_volume(d - 1) * np.sqrt(2) ** (
        d - 1
    )
    q = d * (d * V / facets) / (np.sqrt(d) / 2)
    eta = d * (d + 1) / 2 * (V / quality.regular_volume(d)) ** (2 / d) / d**2
    np.testing.assert_allclose(quality.radius_ratio(p, c), q, rtol=1e-12)
    np.testing.assert_allclose(quality.mean_ratio(p, c), eta, rtol=1e-12)
    lo, hi = quality.min_max_dihedral(p, c)
    np.testing.assert_allclose(lo, np.degrees(np.arccos(1 / np.sqrt(d))), rtol=1e-12)
    np.testing.assert_allclose(hi, 90.0, rtol=1e-12)
    # the reference note's table
    table = {2: (0.828427, 0.866025, 45.0), 3: (0.732051, 0.839947, 54.735610),
             4: (0.666667, 0.835925, 60.0)}[d]  # fmt: skip
    np.testing.assert_allclose([q, eta, lo[0]], table, rtol=1e-6)


def test_sliver_vectors():
    e = 0.01
    p, c = single([(1, 0, e), (0, 1, -e), (-1, 0, e), (0, -1, -e)])
    q = 3 * e / (np.sqrt(1 + 4 * e**2) * np.sqrt(1 + e**2))
    eta = 6 * (8 * np.sqrt(2) * e) ** (2 / 3) / (16 * (1 + e**2))
    lo = np.degrees(np.arccos(1 / (1 + 4 * e**2)))
    hi = 180 - np.degrees(2 * np.arctan(2 * e))
    rer = np.sqrt((1 + e**2) / (2 + 4 * e**2))
    m = quality.metrics(p, c)
    np.testing.assert_allclose(m["radius_ratio"], q, rtol=1e-6)
    np.testing.assert_allclose(m["mean_ratio"], eta, rtol=1e-6)
    np.testing.assert_allclose(m["min_dihedral_deg"], lo, rtol=1e-6)
    np.testing.assert_allclose(m["max_dihedral_deg"], hi, rtol=1e-6)
    np.testing.assert_allclose(m["radius_edge_ratio"], rer, rtol=1e-6)
    # the reference note's rounded values, and VTK-style inverses
    np.testing.assert_allclose([q, eta, lo, hi], [0.029993, 0.087712, 1.620299, 177.708474],
                               rtol=2e-5)  # fmt: skip
    np.testing.assert_allclose([1 / q, 3 / eta], [33.3417, 34.2029], rtol=1e-5)


def test_cap_vectors():
    t = 0.05
    s3 = np.sqrt(3)
    p, c = single([(1, 0, 0), (-0.5, s3 / 2, 0), (-0.5, -s3 / 2, 0), (0, 0, t)])
    V = s3 / 4 * t
    area = 3 * s3 / 4 + 3 * s3 / 2 * np.sqrt(0.25 + t**2)
    z = (t**2 - 1) / (2 * t)
    q = 3 * (3 * V / area) / np.sqrt(1 + z**2)
    eta = 6 * (V * 6 * np.sqrt(2)) ** (2 / 3) / (12 + 3 * t**2)
    alpha = np.arctan(2 * t)
    hi = 180 - np.degrees(np.arccos(np.cos(alpha) ** 2 - 0.5 * np.sin(alpha) ** 2))
    m = quality.metrics(p, c)
    np.testing.assert_allclose(m["radius_ratio"], q, rtol=1e-6)
    np.testing.assert_allclose(m["mean_ratio"], eta, rtol=1e-6)
    np.testing.assert_allclose(m["min_dihedral_deg"], np.degrees(alpha), rtol=1e-6)
    np.testing.assert_allclose(m["max_dihedral_deg"], hi, rtol=1e-6)
    np.testing.assert_allclose([q, eta], [0.007463, 0.161482], rtol=1e-4)
    np.testing.assert_allclose([np.degrees(alpha), hi], [5.71, 170.11], atol=0.005)


def reference_tet(P):
    """Independent 3-D route: cross-product normals, Heron-free areas, Cayley–Menger R."""
    faces = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]  # face i omits vertex i
    V = abs(np.dot(P[1] - P[0], np.cross(P[2] - P[0], P[3] - P[0]))) / 6
    normals, areas = [], []
    for i, (a, b, c) in enumerate(faces):
        n = np.cross(P[b] - P[a], P[c] - P[a])
        if np.dot(n, P[i] - P[a]) > 0:  # make it point away from the opposite vertex
            n = -n
        areas.append(np.linalg.norm(n) / 2)
        normals.append(n / np.linalg.norm(n))
    D = np.array([[np.sum((x - y) ** 2) for y in P] for x in P])
    B = np.ones((5, 5))
    B[0, 0], B[1:, 1:] = 0, D
    R = np.sqrt(-0.5 * np.linalg.det(D) / np.linalg.det(B))
    angles = [180 - np.degrees(np.arccos(np.dot(normals[i], normals[j])))
              for i, j in itertools.combinations(range(4), 2)]  # fmt: skip
    q = 3 * (3 * V / sum(areas)) / R
    eta = (
        6 * (V / quality.regular_volume(3)) ** (2 / 3) / D[np.triu_indices(4, 1)].sum()
    )
    return q, eta, np.array(angles)


def test_needle_and_random_tets_match_an_independent_route():
    p, c = single([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0.3, 0.3, 5)])
    q, eta, angles = reference_tet(p[c[0]])
    np.testing.assert_allclose(quality.radius_ratio(p, c), q, rtol=1e-6)
    np.testing.assert_allclose(quality.mean_ratio(p, c), eta, rtol=1e-6)
    np.testing.assert_allclose(quality.dihedral_angles(p, c)[0], angles, rtol=1e-6)
    np.testing.assert_allclose([q, eta, angles.min(), angles.max()],
                               [0.324, 0.275, 45.5, 90.2], rtol=3e-3)  # fmt: skip
    p, c = random_simplices(3, 50, seed=3)
    got = quality.metrics(p, c)
    ref = np.array([reference_tet(p[cell])[:2] for cell in c])
    np.testing.assert_allclose(got["radius_ratio"], ref[:, 0], rtol=1e-9)
    np.testing.assert_allclose(got["mean_ratio"], ref[:, 1], rtol=1e-9)


# -- invariance --------------------------------------------------------------


def all_metrics(p, c):
    m = quality.metrics(p, c)
    m["angles"] = np.sort(quality.dihedral_angles(p, c), axis=1)
    del m["volume"]
    return m


@pytest.mark.parametrize("d", DIMS)
def test_rotation_translation_scaling_permutation_invariance(d):
    rng = np.random.default_rng(d)
    p, c = random_simplices(d, 200, seed=d)
    before = all_metrics(p, c)
    moved = 3.7 * p @ random_rotation(d, rng).T + rng.uniform(-10, 10, d)
    renumber = rng.permutation(len(p))
    inverse = np.argsort(renumber)
    shuffled_points, shuffled_cells = moved[renumber], inverse[c]
    # an even permutation of each cell's vertices keeps its orientation
    even = [s for s in itertools.permutations(range(d + 1))
            if np.linalg.det(np.eye(d + 1)[list(s)]) > 0]  # fmt: skip
    shuffled_cells = shuffled_cells[:, even[rng.integers(len(even))]]
    after = all_metrics(shuffled_points, shuffled_cells)
    for key in before:
        np.testing.assert_allclose(after[key], before[key], rtol=1e-8, err_msg=key)
    vol = quality.signed_volume(shuffled_points, shuffled_cells)
    np.testing.assert_allclose(vol, 3.7**d * quality.signed_volume(p, c), rtol=1e-9)


def test_cell_order_does_not_matter():
    p, c = random_simplices(3, 100, seed=5)
    order = np.random.default_rng(0).permutation(len(c))
    np.testing.assert_array_equal(
        quality.radius_ratio(p, c[order]), quality.radius_ratio(p, c)[order]
    )


@pytest.mark.parametrize("d", DIMS)
def test_odd_permutation_or_reflection_inverts(d):
    p, c = random_simplices(d, 20, seed=d + 10)
    odd = c[:, [1, 0, *range(2, d + 1)]]
    mirrored = p * np.r_[-1.0, np.ones(d - 1)]
    for pts, cells in ((p, odd), (mirrored, c)):
        m = quality.metrics(pts, cells)
        assert (m["volume"] < 0).all()
        np.testing.assert_array_equal(m["radius_ratio"], 0.0)
        np.testing.assert_array_equal(m["mean_ratio"], 0.0)
        np.testing.assert_array_equal(m["min_dihedral_deg"], 0.0)
        np.testing.assert_array_equal(m["max_dihedral_deg"], 180.0)
        np.testing.assert_allclose(quality.radius_ratio(pts, oriented(pts, cells)),
                                   quality.radius_ratio(p, c), rtol=1e-10)  # fmt: skip


# -- internal consistency -----------------------------------------------------


def gram_volume(vectors):
    """k-volume of the simplex spanned by k edge vectors, from the Gram determinant."""
    k = len(vectors)
    return np.sqrt(max(np.linalg.det(vectors @ vectors.T), 0)) / factorial(k)


@pytest.mark.parametrize("d", DIMS)
def test_inradius_two_formulas_and_circumradius_cayley_menger(d):
    p, c = random_simplices(d, 40, seed=20 + d)
    r = quality.inradius(p, c)
    R = quality.circumradius(p, c)
    for k, cell in enumerate(c):
        X = p[cell]
        V = abs(np.linalg.det(X[1:] - X[0])) / factorial(d)
        facets = [gram_volume(np.delete(X, i, 0)[1:] - np.delete(X, i, 0)[0])
                  for i in range(d + 1)]  # fmt: skip
        assert r[k] == pytest.approx(d * V / sum(facets), rel=1e-9)
        D = ((X[:, None] - X[None]) ** 2).sum(-1)
        B = np.ones((d + 2, d + 2))
        B[0, 0], B[1:, 1:] = 0, D
        assert R[k] == pytest.approx(
            np.sqrt(-0.5 * np.linalg.det(D) / np.linalg.det(B)), rel=1e-7
        )
        V_cm = np.sqrt((-1) ** (d + 1) * np.linalg.det(B) / (2**d * factorial(d) ** 2))
        assert V == pytest.approx(V_cm, rel=1e-7)


@pytest.mark.parametrize("d", DIMS)
def test_mean_ratio_is_volume_length_power(d):
    p, c = random_simplices(d, 100, seed=30 + d)
    X = p[c]
    pairs = np.array(list(itertools.combinations(range(d + 1), 2)))
    l2 = ((X[:, pairs[:, 0]] - X[:, pairs[:, 1]]) ** 2).sum(-1)
    V = signed_volumes(p, c)
    VL = V / (quality.regular_volume(d) * np.sqrt(l2.mean(axis=1)) ** d)
    np.testing.assert_allclose(quality.mean_ratio(p, c), VL ** (2 / d), rtol=1e-10)
    # Knupp's form with S = A W^-1 gives the same eta
    W = regular_simplex(d)[0]
    W = (W[1:] - W[0]).T
    A = (X[:, 1:] - X[:, :1]).transpose(0, 2, 1)
    S = A @ np.linalg.inv(W)  # |det S| and |S|_F do not depend on how W is placed
    eta = d * np.abs(np.linalg.det(S)) ** (2 / d) / (S**2).sum(axis=(1, 2))
    np.testing.assert_allclose(quality.mean_ratio(p, c), eta, rtol=1e-9)


def test_triangle_angles_sum_to_180_and_tet_dihedrals_obey_gaddum():
    p, c = random_simplices(2, 500, seed=40)
    np.testing.assert_allclose(
        quality.dihedral_angles(p, c).sum(axis=1), 180.0, rtol=1e-12
    )
    p, c = random_simplices(3, 500, seed=41)
    s = quality.dihedral_angles(p, c).sum(axis=1)
    assert ((s > 360) & (s < 540)).all()


def test_2d_angles_sit_at_the_third_vertex():
    p, c = single([(0, 0), (4, 0), (0, 3)])  # right angle at vertex 0
    angles = dict(
        zip(itertools.combinations(range(3), 2), quality.dihedral_angles(p, c)[0])
    )
    at_vertex = {3 - i - j: a for (i, j), a in angles.items()}
    where = {tuple(p[c[0, k]]): at_vertex[k] for k in range(3)}
    assert where[(0.0, 0.0)] == pytest.approx(90)
    assert where[(4.0, 0.0)] == pytest.approx(np.degrees(np.arctan2(3, 4)))


@pytest.mark.parametrize("d", DIMS)
def test_min_max_match_all_angles(d):
    p, c = random_simplices(d, 100, seed=50 + d)
    a = quality.dihedral_angles(p, c)
    lo, hi = quality.min_max_dihedral(p, c)
    np.testing.assert_allclose(lo, a.min(axis=1), rtol=1e-12)
    np.testing.assert_allclose(hi, a.max(axis=1), rtol=1e-12)


@pytest.mark.parametrize("d", DIMS)
def test_bounds_on_random_simplices(d):
    p, c = random_simplices(d, 300, seed=60 + d)
    m = quality.metrics(p, c)
    for key in ("radius_ratio", "mean_ratio"):
        assert ((m[key] > 0) & (m[key] <= 1)).all()
    assert (m["edge_ratio"] >= 1).all()
    regular_rer = np.sqrt(d / (2 * (d + 1)))
    assert (m["radius_edge_ratio"] >= regular_rer - 1e-12).all()
    assert (m["min_dihedral_deg"] > 0).all() and (m["max_dihedral_deg"] < 180).all()


# -- degenerate cells ---------------------------------------------------------


@pytest.mark.parametrize("d", DIMS)
def test_degenerate_cells_are_finite_zero_and_flat(d):
    rng = np.random.default_rng(70 + d)
    flat = np.c_[
        rng.standard_normal((d + 1, d - 1)), np.zeros(d + 1)
    ]  # in a hyperplane
    repeated = np.vstack([rng.standard_normal((d, d)), np.zeros((1, d))])
    repeated[-1] = repeated[0]
    point = np.zeros((d + 1, d))  # all vertices in one place
    p = np.vstack([flat, repeated, point])
    c = np.arange(3 * (d + 1)).reshape(3, d + 1)
    m = quality.metrics(p, c)
    for key, v in m.items():
        assert np.isfinite(v).all(), key
    np.testing.assert_array_equal(m["radius_ratio"], 0.0)
    np.testing.assert_array_equal(m["mean_ratio"], 0.0)
    np.testing.assert_array_equal(m["min_dihedral_deg"], 0.0)
    np.testing.assert_array_equal(m["max_dihedral_deg"], 180.0)
    assert (m["radius_edge_ratio"] == quality.RATIO_CAP).all()
    angles = quality.dihedral_angles(p, c)
    assert (angles.min(axis=1) == 0).all() and (angles.max(axis=1) == 180).all()
    assert np.isfinite(angles).all()
    np.testing.assert_array_equal(quality.inradius(p, c), 0.0)


def test_nearly_flat_cell_is_small_but_positive():
    for e in (1e-4, 1e-7):
        p, c = single([(1, 0, e), (0, 1, -e), (-1, 0, e), (0, -1, -e)])
        q = quality.radius_ratio(p, c)[0]
        assert q == pytest.approx(3 * e, rel=1e-3)


def test_chunks_give_the_same_result(monkeypatch):
    mesh = lattice_mesh(3, n=5)
    whole = quality.metrics(mesh)
    angles = quality.dihedral_angles(mesh)
    from ndmesh.quality import cellmath

    monkeypatch.setattr(cellmath, "_CHUNK_FLOATS", 16)
    monkeypatch.setattr(cellmath, "_MIN_CHUNK", 100)  # 100-cell chunks
    assert len(mesh.cells) > 300
    chunked = quality.metrics(mesh)
    for key in whole:
        np.testing.assert_array_equal(chunked[key], whole[key], err_msg=key)
    np.testing.assert_array_equal(quality.dihedral_angles(mesh), angles)


def test_empty_cells():
    p = np.zeros((3, 3))
    c = np.zeros((0, 4), dtype=int)
    assert quality.radius_ratio(p, c).shape == (0,)
    assert quality.dihedral_angles(p, c).shape == (0, 6)
    assert all(v.shape == (0,) for v in quality.cell_arrays(p, c).values())
    assert [a.shape for a in quality.min_max_dihedral(p, c)] == [(0,), (0,)]


# -- input handling ------------------------------------------------------------


def test_mesh_or_arrays_and_inputs_unchanged():
    mesh = lattice_mesh(2)
    p, c = np.array(mesh.points), np.array(mesh.cells)
    p0, c0 = p.copy(), c.copy()
    for f in (quality.radius_ratio, quality.mean_ratio, quality.dihedral_angles,
              quality.edge_ratio, quality.radius_edge_ratio, quality.signed_volume):  # fmt: skip
        np.testing.assert_array_equal(f(mesh), f(p, c))
        np.testing.assert_array_equal(f(p.tolist(), c.tolist()), f(p, c))
    quality.summary(mesh)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(c, c0)


@pytest.mark.parametrize(
    "points, cells, match",
    [
        (np.zeros((4, 3)), np.zeros((1, 3), dtype=int), "cells"),
        (np.zeros((4, 1)), np.zeros((1, 2), dtype=int), "d >= 2"),
        (np.zeros((4, 2)), [[0, 1, 7]], "do not exist"),
        (np.zeros((4, 2)), [[0, 1, -1]], "do not exist"),
        (np.zeros((4, 2)), [[0.0, 1.0, 2.0]], "integer"),
        (np.array([[0, 0], [1, 0], [np.nan, 1]]), [[0, 1, 2]], "NaN"),
        ("points", None, "Mesh"),
    ],
)
def test_bad_input_raises(points, cells, match):
    with pytest.raises(NdmeshError, match=match):
        quality.radius_ratio(points, cells)


# -- VTK cross-check -----------------------------------------------------------


def test_cross_check_with_vtk():
    pv = needs("pyvista")
    for d, kind in ((2, pv.CellType.TRIANGLE), (3, pv.CellType.TETRA)):
        mesh = lattice_mesh(d, n=5, seed=d)
        pts = np.c_[mesh.points, np.zeros(len(mesh.points))] if d == 2 else mesh.points
        grid = pv.UnstructuredGrid({kind: np.array(mesh.cells)}, pts)
        vtk = grid.cell_quality(["radius_ratio", "aspect_frobenius", "shape"])
        q, eta = quality.radius_ratio(mesh), quality.mean_ratio(mesh)
        assert q.min() < 0.9  # the lattice is jittered: not all cells alike
        np.testing.assert_allclose(vtk["radius_ratio"], 1 / q, rtol=1e-9)
        np.testing.assert_allclose(vtk["aspect_frobenius"], 1 / eta, rtol=1e-9)
        np.testing.assert_allclose(vtk["shape"], eta, rtol=1e-9)
        if d == 2:  # triangle angles are the 2-D dihedral angles (not so for VTK tets)
            angles = grid.cell_quality(["min_angle", "max_angle"])
            lo, hi = quality.min_max_dihedral(mesh)
            np.testing.assert_allclose(angles["min_angle"], lo, rtol=1e-9)
            np.testing.assert_allclose(angles["max_angle"], hi, rtol=1e-9)


# -- files and summary ----------------------------------------------------------


@pytest.mark.parametrize(
    "d, suffix", [(2, ".vtu"), (3, ".vtu"), (4, ".npz"), (3, ".npz")]
)
def test_quality_arrays_round_trip(tmp_path, d, suffix):
    from ndmesh import io

    mesh = lattice_mesh(d, n=3)
    mesh.write(tmp_path / f"m{suffix}")
    back, data = io.read(tmp_path / f"m{suffix}", with_cell_data=True)
    expected = quality.cell_arrays(mesh)
    assert set(expected) <= set(data)
    for key, value in expected.items():
        assert value.shape == (len(mesh.cells),) and value.dtype == np.float64
        np.testing.assert_allclose(data[key], value, rtol=1e-12, err_msg=key)
        np.testing.assert_allclose(
            quality.cell_arrays(back)[key], value, rtol=1e-9, atol=1e-12
        )


def test_summary_counts_and_statistics():
    mesh = lattice_mesh(3, n=5)
    r = quality.summary(mesh)
    m = quality.metrics(mesh)
    q, lo, hi = m["radius_ratio"], m["min_dihedral_deg"], m["max_dihedral_deg"]
    assert r.n_cells == len(mesh.cells) and r.n_vertices == len(mesh.points)
    assert r.n_boundary_facets == len(mesh.boundary_facets())
    assert r.total_volume == pytest.approx(np.abs(m["volume"]).sum())
    assert (
        r.counts["q < 0.3"] == (q < 0.3).sum()
        and r.counts["q < 0.1"] == (q < 0.1).sum()
    )
    for t in (5, 10, 15):
        assert r.counts[f"dihedral < {t}°"] == (lo < t).sum()
    assert r.counts["dihedral > 165°"] == (hi > 165).sum()
    assert r.metrics["radius_ratio"]["min"] == q.min()
    assert r.metrics["radius_ratio"]["p5"] == pytest.approx(np.percentile(q, 5))
    s = r.metrics["min_dihedral_deg"]
    assert s["min"] <= s["p1"] <= s["p5"] <= s["mean"] <= s["max"]
    assert r.n_inverted == 0 and r.n_zero_volume == 0
    assert r.h == mesh.info["h"]


def test_summary_h_defaults_and_inverted_counts():
    mesh = lattice_mesh(2)
    e = mesh.edges()
    lengths = np.linalg.norm(mesh.points[e[:, 0]] - mesh.points[e[:, 1]], axis=1)
    plain = Mesh(mesh.points, mesh.cells)  # no h in info: the mean edge length
    assert quality.summary(plain).edge_length["mean"] == pytest.approx(1.0)
    assert quality.summary(plain, h=2.0).edge_length["max"] == pytest.approx(
        lengths.max() / 2
    )
    for unusable in ("auto", float("nan"), float("inf"), -1.0, None):
        assert quality.summary(mesh.with_info(h=unusable)).h == pytest.approx(
            lengths.mean()
        )
    c = np.array(mesh.cells)
    c[:3] = c[:3, [1, 0, 2]]  # three inverted cells
    a, b = c[5, 0], c[5, 1]
    p = np.vstack([mesh.points, mesh.points[a]])  # a duplicate of point a
    c = np.vstack([c, [a, b, len(p) - 1]])  # a cell with a zero-length edge
    r = quality.summary(Mesh(p, c))
    assert r.n_inverted == 3 and r.n_zero_volume == 1
    untouched_bad = (quality.radius_ratio(mesh)[3:] < 0.1).sum()
    assert r.counts["q < 0.1"] == untouched_bad + 4


def test_summary_bad_input():
    with pytest.raises(NdmeshError, match="no cells"):
        quality.summary(Mesh(np.zeros((3, 2)), np.zeros((0, 3), dtype=int)))
    for h in (-1.0, 0.0, float("nan"), "0.1"):
        with pytest.raises(NdmeshError, match="positive"):
            quality.summary(lattice_mesh(2), h=h)
    with pytest.raises(NdmeshError, match="Mesh"):
        quality.summary(np.zeros((3, 2)))


def test_report_json_round_trip():
    r = quality.summary(lattice_mesh(4, n=3))
    data = json.loads(r.to_json())
    assert data == r.to_dict()
    assert type(r).from_dict(data) == r
    assert data["dim"] == 4 and data["metrics"]["radius_ratio"]["max"] <= 1


@pytest.mark.parametrize("d", [2, 3, 4])
def test_simplex_coordinates_give_the_same_bits_as_points_and_cells(d):
    rng = np.random.default_rng(d)
    p = rng.random((40, d))
    t = Delaunay(p).simplices
    t = np.vstack([t, t[:3, ::-1], np.zeros((1, d + 1), dtype=t.dtype)])  # inverted and flat too
    X = p[t]
    ref = quality.metrics(p, t)
    got = quality.simplex_metrics(X)
    assert set(got) == set(ref)
    for key in ref:
        np.testing.assert_array_equal(got[key], ref[key])
    some = quality.simplex_metrics(X, ("volume", "max_dihedral_deg"))  # a subset: only those
    assert set(some) == {"volume", "max_dihedral_deg"}
    for key in some:
        np.testing.assert_array_equal(some[key], ref[key])
    even = 2 * (len(X) // 2)
    lo, hi = quality.simplex_min_max_dihedral(X[:even].reshape(2, -1, d + 1, d))
    ref_lo, ref_hi = quality.min_max_dihedral(p, t[:even])
    assert lo.shape == (2, even // 2)
    np.testing.assert_array_equal(lo.ravel(), ref_lo)
    np.testing.assert_array_equal(hi.ravel(), ref_hi)


def test_simplex_coordinates_are_checked():
    with pytest.raises(NdmeshError, match="d \\+ 1, d"):
        quality.simplex_metrics(np.zeros((5, 3, 3)))
    with pytest.raises(NdmeshError, match="NaN"):
        quality.simplex_metrics(np.full((1, 4, 3), np.nan))
