"""The unit disk at uniform size h = 0.1 (the paper's first example)."""

import ndmesh

mesh = ndmesh.generate(ndmesh.Ball([0, 0], 1.0), 0.1)
mesh.write("disk.vtu")
print(mesh, "converged:", mesh.info["converged"])
