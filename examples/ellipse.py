"""The ellipse x²/4 + y² < 1 (an approximate distance function is enough)."""

import ndmesh

mesh = ndmesh.generate(ndmesh.Ellipsoid([0, 0], [2, 1]), 0.2)
mesh.write("ellipse.vtu")
print(mesh)
