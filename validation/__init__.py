"""Side-by-side validation of ndmesh against TetGen, pytetwild, gmsh and Triangle.

``python -m validation`` (or ``ndmesh compare``) meshes the same cases with
every installed tool, at comparable cell counts, measures every mesh with the
same code (:mod:`ndmesh.quality`), and writes ``REPORT.md``, ``results.json``
and one histogram PNG per case into this folder.

Licences: TetGen is AGPL-3.0 and is imported only here, by
``validation/tools/tetgen_tool.py`` in a worker subprocess — never by
``ndmesh``. pytetwild is MPL-2.0. Neither is a dependency of ``ndmesh``.
"""

from .cli import main

__all__ = ["main"]
