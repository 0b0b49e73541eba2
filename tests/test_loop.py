"""ndmesh.distmesh.loop: the bar forces and the loop on inputs the fuzz suite found."""

import warnings

import numpy as np

import ndmesh
from ndmesh.checks import validity
from ndmesh.distmesh.loop import bar_forces
from ndmesh.errors import ConvergenceWarning


def test_a_zero_length_bar_pushes_nothing_and_the_others_still_push():
    """Two points on top of each other: the bar between them has no direction."""
    p = np.array([[0.0, 0.0], [0.0, 0.0], [0.3, 0.0], [0.0, 0.3]])
    bars = np.array([[0, 1], [0, 2], [1, 3], [2, 3]])
    F = bar_forces(p, bars, None, 0.5, True)
    assert np.isfinite(F).all()
    assert F[2, 0] > 0 and F[3, 1] > 0  # pushed away from the pair at the origin
    np.testing.assert_allclose(F.sum(axis=0), 0, atol=1e-15)  # bars push both ends equally


def test_a_free_point_projected_onto_a_fixed_concave_corner_gives_a_mesh():
    """A box minus a box (2-D random CSG tree of the fuzz suite): a free point was projected
    exactly onto the fixed concave corner (0, 0.3) between two retriangulations; the bar
    joining them had length 0, the forces became NaN (a RuntimeWarning, then 'points
    contain NaN' from a valid input)."""
    a = ndmesh.Box([-0.9273818478584206, -0.40589211724509966],
                   [0.25428586527635627, 0.5553299561367436])
    shape = a - ndmesh.Box([0.0, 0.0], [1.1816677131347768, 0.3])
    h = 0.284200583477988
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mesh = ndmesh.generate(shape, h, seed=181541738, time_limit=30)
    assert validity(mesh.points, mesh.cells, shape, h=h).valid
    assert np.isclose(mesh.volumes().sum(), 1.18166 * 0.96122 - 0.25428586527635627 * 0.3,
                      rtol=0.02)
