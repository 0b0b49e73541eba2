"""``python -m ndmesh.cli``: the same as the ``ndmesh`` command."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
