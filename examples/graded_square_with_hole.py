"""A square with a hole and a size function that grows away from the hole."""

import numpy as np

import ndmesh

hole = ndmesh.Ball([0, 0], 0.4)
domain = ndmesh.Box([-1, -1], [1, 1]) - hole


def h(p):
    """Edge length 0.05 at the hole, growing linearly to about 0.2 at the corners."""
    return np.minimum(0.05 + 0.3 * np.maximum(hole(p), 0), 0.2)


mesh = ndmesh.generate(domain, h)
mesh.write("graded_square_with_hole.vtu")
print(mesh)
