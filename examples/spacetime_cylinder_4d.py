"""A space-time domain for a 3-D ball over the time interval [0, 1], by CSG.

The spatial ball becomes an infinite 4-D cylinder (``Implicit``), cut by the
time slab ``0 < t < 1`` (a ``Box``). The two 2-sphere rims where they meet
are creases: ndmesh samples them as fixed points, so the rims stay sharp.
"""

import numpy as np

import ndmesh

T = 1.0
ball_in_space = ndmesh.Implicit(
    lambda p: np.sqrt((p[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, T + 0.1]]
)
slab_in_time = ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, T])
mesh = ndmesh.generate(ball_in_space & slab_in_time, 0.4)
mesh.write("spacetime_cylinder_4d.npz")
print(mesh, "volume:", mesh.volumes().sum(), "(exact", 4 / 3 * np.pi * T, ")")
print(ndmesh.quality.summary(mesh))
