"""``python -m drake_grind``: the ``drake-grind`` command line."""

import sys

from drake_grind.cli import main

sys.exit(main())
