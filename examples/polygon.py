"""A polygon; its vertices are fixed mesh points."""

import ndmesh

vertices = [(-0.4, -0.5), (0.4, -0.2), (0.4, -0.7), (1.5, -0.4), (0.9, 0.1),
            (1.6, 0.8), (0.5, 0.5), (0.2, 1.0), (0.1, 0.4), (-0.7, 0.7), (-0.4, -0.5)]
mesh = ndmesh.generate(ndmesh.Polygon(vertices[:-1]), 0.1)
mesh.write("polygon.vtu")
print(mesh)
