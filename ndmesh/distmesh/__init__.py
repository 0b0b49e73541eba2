"""The paper: Persson & Strang, "A Simple Mesh Generator in MATLAB" (SIAM Review 2004).

- :mod:`.lattice`: steps 1-2, the starting points (a lattice thinned by the size function);
- :mod:`.loop`: steps 3-8, the truss of springs, retriangulation and projection;
- :mod:`.delaunay`: the Delaunay triangulation (Qhull) and the cells kept inside;
- :mod:`.flips2d`: 2-D retriangulation by edge flips, cheaper than Qhull after small moves;
- :mod:`.final`: the final triangulation of the loop's points, boundary vertices exactly on it.
"""
