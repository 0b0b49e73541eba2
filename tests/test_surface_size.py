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


@pytest.mark.parametrize("seed", range(2))
def test_auto_h_puts_two_cells_across_a_thin_slab(seed):
    # a slab 1-1.5·h thick at --h auto's h: no cell reaches from one face to the other
    from surface_shapes import cube

    from ndmesh.cli.generate import AUTO_DIVISOR, _thin_parts

    rng = np.random.default_rng(seed)
    v, f = cube(n=6)
    width = rng.uniform(0.12, 0.18)
    h = np.linalg.norm([1.0, width, 0.05]) * 1.04 / AUTO_DIVISOR  # about the padded diagonal's
    t = h * rng.uniform(1.0, 1.5)
    s = ndmesh.Surface(v * [1.0, width, t], f)
    h = float(np.linalg.norm(np.ptp(s.bbox, axis=0))) / AUTO_DIVISOR
    m = ndmesh.generate(s, _thin_parts(s, h), seed=seed)
    assert m.info["valid"]
    z = m.points[m.cells, 2]
    assert not np.any((z < 1e-9 * t).any(axis=1) & (z > (1 - 1e-9) * t).any(axis=1))
