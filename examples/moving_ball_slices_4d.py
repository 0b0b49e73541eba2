"""A ball that travels along a curved path and grows, as one 4-D space-time domain.

The moving ball ``|x - c(t)| < r(t)`` for ``0 < t < 1`` is one ``Implicit``
in (x, y, z, t), cut by the time slab. The mesh is sliced at fixed t: each
slice is an exact 3-D mesh of tetrahedra and wedges, written as a ParaView
time series (``moving_ball_slices.pvd``, play it as an animation), and four
slices are rendered off-screen to ``moving_ball_slices.png``.
"""

import numpy as np

import ndmesh
from ndmesh.io.pvd import write_slices


def centre(t):
    return np.column_stack([1.2 * t - 0.6, 0.3 * np.sin(np.pi * t), 0 * t])


def radius(t):
    return 0.35 + 0.25 * t


moving_ball = ndmesh.Implicit(
    lambda p: np.linalg.norm(p[:, :3] - centre(p[:, 3]), axis=1) - radius(p[:, 3]),
    [[-1.3, -0.7, -0.7, -0.1], [1.3, 1.0, 0.7, 1.1]],
)
domain = moving_ball & ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, 1])
mesh = ndmesh.generate(domain, 0.25)
mesh.write("moving_ball_4d.npz")

times = np.linspace(0, 1, 21)
slices = [mesh.slice(3, t) for t in times]
write_slices("moving_ball_slices.pvd", slices)
exact = 4 / 3 * np.pi * radius(times) ** 3
print(mesh, "4-D volume:", mesh.volumes().sum())
print("slice volume / exact ball volume:", np.round([s.volume() for s in slices] / exact, 3))

try:
    from ndmesh.slice_picture import slice_picture

    slice_picture([mesh.slice(3, t) for t in (0.05, 0.35, 0.65, 0.95)], "moving_ball_slices.png")
except ndmesh.NdmeshError as exc:  # no pyvista: the series is still written
    print("no picture:", exc)
