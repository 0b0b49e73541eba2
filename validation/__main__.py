"""``python -m validation [--quick] [--cases ...] [--out FOLDER]``."""

import sys

from .cli import main

sys.exit(main())
