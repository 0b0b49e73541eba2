"""The 3-D unit ball, written for ParaView with per-cell quality arrays."""

import ndmesh
from ndmesh.quality import summary

mesh = ndmesh.generate(ndmesh.Ball([0, 0, 0], 1.0), 0.15)
mesh.write("ball.vtu")
print(summary(mesh))
