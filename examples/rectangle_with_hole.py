"""The rectangle [-1, 1] x [-1, 1] with a circular hole of radius 0.5."""

import ndmesh

domain = ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0, 0], 0.5)
mesh = ndmesh.generate(domain, 0.1)
mesh.write("rectangle_with_hole.vtu")
print(mesh)
