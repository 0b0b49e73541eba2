"""Features closer than h get a finer size there (ndmesh.resolution)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import ndmesh
from ndmesh import resolution
from ndmesh.resolution import ConeSize

SETTINGS = ndmesh.Settings.for_dim(3)


def test_cone_size_is_the_minimum_of_its_cones():
    rng = np.random.default_rng(0)
    src, sizes = rng.random((40, 3)), rng.uniform(0.01, 0.2, 40)
    size = ConeSize(src, sizes, 0.3, 0.25)
    x = rng.uniform(-0.5, 1.5, (3000, 3))
    brute = np.minimum(0.3, (sizes + 0.25 * np.linalg.norm(x[:, None] - src[None], axis=-1)).min(1))
    assert np.allclose(size(x), brute, rtol=0, atol=1e-15)
    assert (size(src) <= sizes + 1e-15).all()
    y = x + rng.normal(scale=0.05, size=x.shape)
    assert (np.abs(size(x) - size(y)) <= 0.25 * np.linalg.norm(x - y, axis=1) + 1e-15).all()
    # the lattice spacing: the smallest size rounded down to h_max / 2**k
    k = np.log2(0.3 / size.h_min)
    assert size.h_min <= sizes.min() < 2 * size.h_min and k == round(k)


def _step(h, frac):
    """A unit box and a second box on it whose top is ``frac`` · h above the box's."""
    return ndmesh.Box([0, 0, 0], [1, 1, 1]) | ndmesh.Box([0.45, 0.3, 0.35], [1.4, 0.8, 1 + frac * h])


@pytest.mark.parametrize("shape", [ndmesh.Ball([0, 0, 0], 1), ndmesh.Box([0, 0, 0], [1, 2, 1]),
                                   ndmesh.Box([0, 0, 0], [1, 1, 1]) - ndmesh.Ball([1, 1, 1], 0.5)])
def test_features_h_apart_keep_the_uniform_size(shape):
    assert resolution.resolved(shape, 0.2, SETTINGS) is None


def test_a_surface_merges_its_own_close_features(tmp_path):
    mesh = ndmesh.generate(_step(0.2, 0.3), 0.2, slivers=False)
    mesh.write(tmp_path / "step.stl")
    surface = ndmesh.Surface.from_file(tmp_path / "step.stl")
    assert surface.merges_close_features and (surface - ndmesh.Ball([0, 0, 0], 0.1)).merges_close_features
    assert resolution.resolved(surface, 0.2, SETTINGS) is None


@pytest.mark.parametrize("frac", [0.3, 0.4])
def test_the_fixed_points_end_apart_in_units_of_the_size(frac):
    """Each fixed point sampled at the resolved size is at least ratio times the size from
    the next one, or the size there is at the floor (the rounds converge on a step)."""
    h = 0.2
    step = _step(h, frac).translated([0.1, -0.2, 0.3])
    size = resolution.resolved(step, h, SETTINGS)
    assert size is not None
    pf = resolution.fixed_points(step, size)
    near = cKDTree(pf).query(pf, k=2)[0][:, 1]
    s = size(pf)
    ok = (near >= SETTINGS.resolve_ratio * s * (1 - resolution.ROUND_GAIN) - 1e-12) | (
        s <= SETTINGS.resolve_floor * h * (1 + 1e-9))
    assert ok.all()
    assert size(pf).min() < h and np.isclose(size(step.bbox[1][None] + 10)[0], h)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_step_of_a_third_of_h_meshes_without_slivers(seed):
    """Two creases 0.3·h apart (a union step): sampled at h, their fixed points were
    near-duplicates and the cells between them slivers (23.1° and 19.4° at seeds 0 and 1
    with ``resolve_ratio=None``); resolved, the size there follows their separation."""
    h = 0.2
    mesh = ndmesh.generate(_step(h, 0.3), h, seed=seed)
    assert mesh.info["valid"] and mesh.info["resolution"]["h_min"] < h
    assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 25.0
    # the concave crease under the step is kept (2.3e-3 and 2.2e-3 unresolved, where its
    # samples were dropped beside the step's edge)
    exact = 1 + 0.95 * 0.5 * (0.65 + 0.3 * h) - 0.55 * 0.5 * 0.65
    assert abs(mesh.volumes().sum() / exact - 1) < 1e-3


def test_merged_features_are_the_points_a_finer_size_keeps():
    """A step 0.2·h high: its cut points and the crease under it are merged at h, on the
    boundary, with the size below which each is kept; at a finer size fewer are merged,
    and a scaled copy reports the same, scaled."""
    h = 0.2
    step = _step(h, 0.2)
    merged, below = step.merged_features(h)
    assert len(merged) > 0 and (below < h).all() and (below > 0).all()
    assert np.abs(step.distance(merged)).max() < 1e-9  # on the boundary
    assert len(step.merged_features(0.99 * below.min())[0]) < len(merged)  # finer: fewer merged
    big = step.scaled(2.0)
    m2, b2 = big.merged_features(2 * h)
    assert len(m2) == len(merged) and np.allclose(np.sort(b2), np.sort(2 * below))
    assert len(ndmesh.Box([0, 0, 0], [1, 1, 1]).merged_features(h)[0]) == 0


def test_a_resolved_size_that_fails_the_gate_falls_back_to_the_uniform_h(caplog):
    """An astroid prism (cusp edges, an Implicit) at h = 0.15: the size resolving the found
    corners near the cusps pinches the boundary at a cusp tip; the mesh is made again at
    the uniform h, which passes, and the log says so."""
    f = lambda p: np.maximum(np.abs(p[:, 0]) ** (2 / 3) + np.abs(p[:, 1]) ** (2 / 3) - 1,
                             np.abs(p[:, 2]) - 0.5)
    prism = ndmesh.Implicit(f, [[-1.05, -1.05, -0.55], [1.05, 1.05, 0.55]])
    assert resolution.resolved(prism, 0.15, SETTINGS) is not None
    with caplog.at_level("WARNING", logger="ndmesh.pipeline"):
        mesh = ndmesh.generate(prism, 0.15)
    assert mesh.info["valid"] and "resolution" not in mesh.info
    assert any("meshing again at the uniform h" in r.getMessage() for r in caplog.records)
