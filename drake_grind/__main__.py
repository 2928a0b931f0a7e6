"""``python -m drake_grind``: the ``drake-grind`` command line."""

import sys

from drake_grind.cli import main

if __name__ == "__main__":  # not in the worker processes of parallel runs (spawn)
    sys.exit(main())
