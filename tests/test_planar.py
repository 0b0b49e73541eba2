"""2-D at every size and corner: the loop's stop, sizes inside the domain, sharp tips."""

import numpy as np

import ndmesh
from ndmesh.improve.polish2d import min_angles


def test_loop_waits_for_the_boundary_points():
    # The lattice's interior starts near equilibrium: without the boundary
    # test and without a warm-up the loop stopped after 5 iterations here.
    s = ndmesh.Settings.for_dim(2).replace(warmup=0)
    m = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.012, settings=s, slivers=False)
    assert m.info["converged"]
    assert m.info["iterations"] > 30
    assert min_angles(m.points, m.cells).min() > 15
