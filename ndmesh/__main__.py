"""``python -m ndmesh``: the same as the ``ndmesh`` command."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
