"""ndmesh.improve.slivers.stars: vertex stars and independent sets, on inputs the fuzz suite found."""

import warnings

import numpy as np
import pytest

import ndmesh
from ndmesh.checks import validity
from ndmesh.errors import ConvergenceWarning
from ndmesh.improve.slivers.stars import Stars, independent


def test_a_vertex_in_no_cell_is_never_chosen():
    """Peeling removed the last cell of vertex 4: it has no star to improve."""
    cells = np.array([[0, 1, 2, 3]])
    stars = Stars(cells, 5)
    for seed in range(20):
        sel = independent(np.array([3, 4]), stars, cells, np.random.default_rng(seed))
        assert sel.tolist() == [3]
    assert independent(np.array([4]), stars, cells, np.random.default_rng(0)).size == 0


B = ndmesh.Ball
SLAB = ndmesh.Box([-0.6772139897593065, -0.481, -0.4583926863668065],
                  [0.6772139897593065, 0.519, 0.4583926863668065])


@pytest.mark.parametrize("inner", [[0.0, 0.0, 0.0], [0.0, 0.044840017710092606, 0.4082373218692069]])
def test_a_shell_cut_by_a_ball_and_joined_to_a_box_gives_a_mesh(inner):
    """Two 3-D random CSG trees of the long fuzz profile: sliver removal peeled the last
    cells of two boundary vertices, then slid them anyway; their empty stars crashed
    numpy (an IndexError and a ValueError from np.add.reduceat)."""
    shell = B([0.0, 0.0, 0.0], 0.7) - B(inner, 0.6388515928990971)
    shape = (shell - B([-0.06418223105506826, 0.0, 0.5171719957731601], 0.7128380563325647)) | SLAB
    h = 0.4250727415066778
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mesh = ndmesh.generate(shape, h, seed=0, time_limit=30)
    assert validity(mesh.points, mesh.cells, shape, h=h).valid
    assert (mesh.volumes() > 0).all()
