"""The 4-D unit ball: a space-time mesh of 4-simplices, stored in ndmesh's .npz format."""

import ndmesh

mesh = ndmesh.generate(ndmesh.Ball([0, 0, 0, 0], 1.0), 0.4)
mesh.write("ball_4d.npz")
print(mesh, "volume:", mesh.volumes().sum())
