"""The cube [-1, 1]^3 with a ball of radius 0.5 cut out; the cube's corners stay sharp."""

import ndmesh

domain = ndmesh.Box([-1, -1, -1], [1, 1, 1]) - ndmesh.Ball([0, 0, 0], 0.5)
mesh = ndmesh.generate(domain, 0.2)
mesh.write("box_minus_ball.vtu")
print(mesh)
