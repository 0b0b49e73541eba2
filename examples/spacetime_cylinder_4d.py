"""A space-time domain for a 3-D ball over the time interval [0, 1], by CSG.

The spatial ball becomes an infinite 4-D cylinder (``Implicit``), cut by the
time slab ``0 < t < 1`` (a ``Box``). The two 2-sphere rims where they meet
are creases: ndmesh samples them as fixed points, so the rims stay sharp.
The mesh is then sliced at fixed t into a ParaView time series and a picture
of four slices (see docs/slices.md).
"""

import numpy as np

import ndmesh
from ndmesh.io.pvd import write_slices

T = 1.0
ball_in_space = ndmesh.Implicit(
    lambda p: np.sqrt((p[:, :3] ** 2).sum(axis=1)) - 1.0, [[-1, -1, -1, -0.1], [1, 1, 1, T + 0.1]]
)
slab_in_time = ndmesh.Box([-2, -2, -2, 0], [2, 2, 2, T])
mesh = ndmesh.generate(ball_in_space & slab_in_time, 0.4)
mesh.write("spacetime_cylinder_4d.npz")
print(mesh, "volume:", mesh.volumes().sum(), "(exact", 4 / 3 * np.pi * T, ")")
print(ndmesh.quality.summary(mesh))

# Slices at fixed t: exact 3-D meshes (tetrahedra and wedges), the ball at every t.
# ParaView plays spacetime_cylinder_slices.pvd as an animation.
slices = [mesh.slice(3, t) for t in np.linspace(0, T, 11)]
write_slices("spacetime_cylinder_slices.pvd", slices)
print("slice volumes:", np.round([s.volume() for s in slices], 3), "(exact", 4 / 3 * np.pi, ")")
try:
    from ndmesh.slice_picture import slice_picture

    picture = [mesh.slice(3, t) for t in (0.0, 0.3, 0.6, 1.0)]
    slice_picture(picture, "spacetime_cylinder_slices.png")
except ndmesh.NdmeshError as exc:  # no pyvista: the series is still written
    print("no picture:", exc)
