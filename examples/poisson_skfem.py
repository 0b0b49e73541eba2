"""Poisson's equation in scikit-fem on an ndmesh mesh, with boundary conditions by group name.

A unit square with a round hole. ``Geometry.named`` names the square's four
faces "outer" and the hole "hole"; the .msh file carries these names as
physical groups, and scikit-fem reads them as ``mesh.boundaries``. Solved with
linear (P1) elements:

    -Δu = f  in the domain,
       u = g  on "outer" (Dirichlet),
   ∂u/∂n = k  on "hole"  (Neumann, n the outward normal: into the hole),

where f, g and k come from the exact solution u = cos(πx) e^y, so the error
can be measured (tests/test_examples.py checks that it falls like h²).

Needs scikit-fem (``pip install ndmesh[test]``). Writes poisson.msh, the mesh
scikit-fem reads, and poisson.vtu, the mesh with the solution per cell.
"""

import numpy as np

import ndmesh

DOMAIN = ndmesh.Box([0, 0], [1, 1]).named("outer") - ndmesh.Ball([0.5, 0.5], 0.25).named("hole")


def exact(x):
    """The exact solution at ``x (2, ...)``."""
    return np.cos(np.pi * x[0]) * np.exp(x[1])


def exact_gradient(x):
    """Its gradient ``(2, ...)``."""
    return np.array([-np.pi * np.sin(np.pi * x[0]) * np.exp(x[1]), exact(x)])


def source(x):
    """``f = -Δu = (π² - 1) u``."""
    return (np.pi**2 - 1) * exact(x)


def solve(h, path="poisson.msh"):
    """Mesh at size ``h``, solve with P1 elements, measure the error.

    Returns
    -------
    dict
        ``mesh`` (the ndmesh Mesh), ``u`` (the solution at its vertices,
        ``(n,)``), ``h`` (the mean edge length), ``l2`` and ``h1`` (the
        L² error and the H¹ seminorm error).
    """
    import skfem
    from skfem.helpers import dot, grad

    mesh = ndmesh.generate(DOMAIN, h)
    mesh.write(path)
    m = skfem.MeshTri.load(path)  # m.boundaries: {"outer": ..., "hole": ...}
    basis = skfem.Basis(m, skfem.ElementTriP1(), intorder=4)
    hole = skfem.FacetBasis(m, basis.elem, facets=m.boundaries["hole"], intorder=4)

    @skfem.BilinearForm
    def laplace(u, v, w):
        return dot(grad(u), grad(v))

    @skfem.LinearForm
    def load(v, w):
        return source(w.x) * v

    @skfem.LinearForm
    def flux(v, w):
        return dot(exact_gradient(w.x), w.n) * v

    A = laplace.assemble(basis)
    b = load.assemble(basis) + flux.assemble(hole)
    outer = basis.get_dofs("outer")
    u = skfem.solve(*skfem.condense(A, b, x=exact(basis.doflocs), D=outer))

    @skfem.Functional
    def l2(w):
        return (w["uh"] - exact(w.x)) ** 2

    @skfem.Functional
    def h1(w):
        e = grad(w["uh"]) - exact_gradient(w.x)
        return dot(e, e)

    uh = basis.interpolate(u)
    edges = mesh.points[mesh.edges()]
    return {
        "mesh": mesh,
        "u": u,
        "h": float(np.linalg.norm(edges[:, 1] - edges[:, 0], axis=1).mean()),
        "l2": float(np.sqrt(l2.assemble(basis, uh=uh))),
        "h1": float(np.sqrt(h1.assemble(basis, uh=uh))),
    }


if __name__ == "__main__":
    run = solve(0.05)
    mesh = run["mesh"]
    print(mesh, {name: len(idx) for name, idx in mesh.boundary_groups.items()})
    print(f"mean edge {run['h']:.4f}: L2 error {run['l2']:.2e}, H1 error {run['h1']:.2e}")
    # The vertices of poisson.msh are the mesh's, in order: u is per vertex.
    mesh.write("poisson.vtu", cell_data={"u": run["u"][mesh.cells].mean(axis=1)})
