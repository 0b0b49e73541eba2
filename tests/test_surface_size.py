"""Sizes graded from a surface: fidelity where curved, cells across thin parts (issue 22)."""

import numpy as np
import pytest
from surface_shapes import icosphere

import ndmesh
from benchmarks import surface_fidelity as sf
from ndmesh.simplices import boundary_facets
from ndmesh.sizing import surface_size

TOLERANCE = 0.05  # surface_size's default, times h


@pytest.mark.parametrize("seed", range(2))
def test_a_graded_sphere_keeps_within_the_tolerance(seed):
    # a sphere whose curvature asks for less than h: the boundary within tolerance·h of it
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.8, 1.2)
    h = radius * rng.uniform(0.45, 0.6)
    s = ndmesh.Surface(*icosphere(5, radius=radius))
    size = surface_size(s, h, tolerance=TOLERANCE)
    assert size(s.vertices).max() < h
    m = ndmesh.generate(s, size, seed=seed)
    assert m.info["valid"]
    p, c = sf.turned(m.points, m.cells)
    assert sf.hausdorff(p, boundary_facets(c), s, spacing=h / 8)["hausdorff"] <= TOLERANCE * h
