"""CSG operands whose faces nearly coincide: a cylinder sunk a fraction of h into a box."""

import numpy as np
import pytest

import ndmesh


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_cylinder_sunk_into_a_box_meshes_valid(seed):
    """The union's distance near the cylinder's bottom face (inside the box) is only the
    depth in one operand: a vertex exposed across the concave rim was projected back and
    forth between the two operands' faces and stayed 0.27·h inside, off the surface. It is
    now retriangulated with surface points added instead."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(1.0, 1.6, 3)
    h = 0.14
    sunk = rng.uniform(0.05, 0.3) * h
    r, height = rng.uniform(0.3, 0.45), rng.uniform(0.5, 0.9)
    c = rng.uniform(r, a[:2] - r)
    union = ndmesh.Box([0, 0, 0], a) | ndmesh.Cylinder([*c, a[2] - sunk + height / 2], [0, 0, 1], r, height)
    mesh = ndmesh.generate(union, h, seed=seed)
    assert mesh.info["valid"]
    exact = a.prod() + np.pi * r * r * (height - sunk)
    assert abs(mesh.volumes().sum() / exact - 1) < 0.02  # the rim is sampled, the wall is chords
    assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 20.0
