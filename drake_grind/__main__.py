"""``python -m drake_grind``: the ``drake-grind`` command line."""

import sys

if __name__ == "__main__":  # not in the worker processes of parallel runs (spawn)
    try:
        from drake_grind.cli import main
    except KeyboardInterrupt:  # Ctrl-C while the command line loads: one line, exit 1
        print("drake-grind: interrupted; nothing was left looking complete", file=sys.stderr)
        sys.exit(1)
    sys.exit(main())
