"""Sharp edges of a surface file stay close to the mesh's edges where they bend (issue 20, 22)."""

import numpy as np
import pytest
from surface_shapes import rounded_prism

import ndmesh
from benchmarks import surface_fidelity as sf
from ndmesh.geometry import features
from ndmesh.simplices import boundary_facets

H = 0.25
TARGET = 0.05  # times h: how far a sharp edge of the input may be from the mesh's edges


def _prism(seed):
    """A rounded prism whose rims bend with a radius of 0.3–1.5·h at its corners."""
    rng = np.random.default_rng(seed)
    r = H * rng.uniform(0.3, 1.5)
    w, d = 2 * r + rng.uniform(0, 1.5), 2 * r + rng.uniform(0, 1.0)
    return ndmesh.Surface(*rounded_prism(w, d, r, rng.uniform(0.6, 1.2), n_arc=8))


def _chord_gap(curve, points, h):
    """How far the curve's fine samples are from the chords between ``points`` in its order."""
    fine = curve.at(np.linspace(0, 1, 2001)[:-1] if curve.closed else np.linspace(0, 1, 2001))
    on = [np.linalg.norm(fine - x, axis=1).argmin() for x in points]
    order = np.argsort(on)
    ring = points[order]
    chords = np.c_[np.arange(len(ring)), (np.arange(len(ring)) + 1) % len(ring)]
    if not curve.closed:
        chords = chords[:-1]
    return float(sf._to_segments(fine, ring, chords, h / 64).max())


@pytest.mark.parametrize("seed", range(4))
def test_the_samples_of_a_bending_rim_keep_their_chords_near_it(seed):
    s = _prism(seed)
    pts = s.feature_points(H)
    curves = s.sharp_curves(H)
    assert len(curves) == 2
    for c in curves:
        mine = pts[np.abs(pts[:, 2] - c.at(np.zeros(1))[0, 2]) < 1e-9 * H]  # the rim's plane
        assert _chord_gap(c, mine, H) <= TARGET * H


def test_a_circle_sampled_for_its_bends_sags_by_about_sag():
    for radius in (0.2, 0.5, 1.0, 3.0):  # times h
        def circle(t, r=radius):
            a = 2 * np.pi * np.asarray(t)
            return np.c_[r * np.cos(a), r * np.sin(a)]

        x = features.sample_curve(circle, 2 * np.pi * radius, 1.0, closed=True, bends=True)
        chord = np.linalg.norm(x - np.roll(x, 1, axis=0), axis=1)
        sag = radius - np.sqrt(radius**2 - chord**2 / 4)
        assert sag.max() <= 1.1 * features.SAG
        assert chord.max() <= 1.0 + 1e-9


@pytest.mark.parametrize("seed", range(2))
def test_every_sharp_edge_of_the_input_lies_along_mesh_edges(seed):
    s = _prism(seed)
    m = ndmesh.generate(s, H, seed=seed)
    assert m.info["valid"]
    p, c = sf.turned(m.points, m.cells)
    features = sf.feature_hausdorff(p, boundary_facets(c), s, spacing=H / 8)
    assert features["input_to_edges"] <= TARGET * H
    assert features["input_to_mesh"] <= TARGET * H


def test_the_curvature_radius_of_a_sphere_is_about_its_radius():
    from surface_shapes import icosphere

    s = ndmesh.Surface(*icosphere(3, radius=2.0))
    r = sf.face_radii(s, 0.5)
    assert np.all((r > 0.85 * 2.0) & (r <= 2.0))  # chords over angles: a little short of R


def test_the_smooth_distance_leaves_out_tight_bends():
    # a sphere's own triangles: zero apart where smooth or not; a shrunk copy: the shrink
    from surface_shapes import icosphere

    v, f = icosphere(3, radius=2.0)
    s = ndmesh.Surface(v, f)
    smooth = sf.face_radii(s, 0.5) >= 1.5
    assert smooth.all()
    d = sf.hausdorff(0.99 * v, f, s, spacing=0.05, smooth=smooth)
    assert abs(d["smooth"] - d["hausdorff"]) < 1e-9 and d["smooth_area"] == 1.0
    d = sf.hausdorff(0.99 * v, f, s, spacing=0.05, smooth=np.zeros(len(f), bool))
    assert d["smooth"] == 0 and d["smooth_area"] == 0


def test_the_creases_of_an_exact_cube_are_not_false():
    from surface_shapes import cube

    s = ndmesh.Surface(*cube(n=3))
    features = sf.feature_hausdorff(s.vertices, s.faces, s, spacing=0.05)
    assert features["sharp_edges"] > 0 and features["false_creases"] == 0


@pytest.mark.parametrize("seed", range(3))
def test_the_input_is_not_smooth_within_h_of_a_crease(seed):
    # a cube's flat faces: smooth (flat) beyond h of its edges, not within h/2 of them
    from surface_shapes import cube

    rng = np.random.default_rng(seed)
    side, h = rng.uniform(1.0, 2.0), rng.uniform(0.1, 0.2)
    s = ndmesh.Surface(*cube(n=12, side=side))
    c = s.vertices[s.solid_faces].mean(axis=1)
    to_edge = np.sort(np.minimum(c, side - c), axis=1)[:, 1]  # the second-nearest face plane
    r = sf.face_radii(s, h)
    assert np.all(r[to_edge < h / 2] < sf.SMOOTH * h)
    assert np.all(r[to_edge > 1.01 * h] >= sf.SMOOTH * h)


def test_the_smooth_distance_leaves_out_facets_over_a_crease():
    # a cube whose corner is cut off by a mesh facet: that facet's corners lie on faces near
    # the crease, so its gap does not count where smooth, though its samples' faces are smooth
    from surface_shapes import cube

    s = ndmesh.Surface(*cube(n=12, side=1.0))
    h = 0.1
    smooth = sf.face_radii(s, h) >= sf.SMOOTH * h
    assert smooth.any() and not smooth.all()
    v, f = s.vertices.copy(), s.solid_faces
    corner = np.all(v > 1 - 1e-9, axis=1)
    v[corner] -= 0.5  # the corner pulled in: the facets round it cut across three creases
    d = sf.hausdorff(v, f, s, spacing=h / 8, smooth=smooth)
    assert d["hausdorff"] > 0.1 and d["smooth"] < 1e-9
