"""One family member meshed with a given Delaunay code, as ``benchmarks.families --worker`` prints it.

    python -m benchmarks.families_delaunay shull csg3 1     # RESULT {json}
    python -m benchmarks.families_delaunay qhull csg3 1

The member is drawn and checked by :mod:`benchmarks.families`; every
``Settings.for_dim`` the pipeline asks for carries the code as its
``delaunay_backend`` (``qhull``: None, the default; ``shull``: see
:func:`benchmarks.speed.backend`).
"""

import sys

from ndmesh import settings


def main(argv=None):
    code, name, seed = sys.argv[1:] if argv is None else argv
    from benchmarks.speed import backend

    chosen, defaults = backend(code), settings.Settings.for_dim.__func__
    settings.Settings.for_dim = classmethod(lambda cls, d: defaults(cls, d).replace(delaunay_backend=chosen))
    from benchmarks import families

    return families._worker(name, int(seed), False)


if __name__ == "__main__":
    sys.exit(main())
