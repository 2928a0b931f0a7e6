"""The ``drake-grind`` command line (also ``python -m drake_grind``).

::

    drake-grind run [SCENARIO] [--passes N]   # main job: the blade-patch grinding job
    drake-grind experiment                    # constant force at 4/8/12/16 N, adaptive vs fixed
    drake-grind paper                         # the paper's Section 3.4 simulations vs 0.5 s
    drake-grind pressure [--out DIR]          # Fig. 7b: hydroelastic pressure vs the sector
    drake-grind simulate SCENARIO [--out DIR] [--set key=value ...] [--meshcat-html FILE]
    drake-grind faults [SCENARIO] [--out DIR] # each fault class, supervisor on and off
    drake-grind sweep SCENARIO --vary key=start:stop:num [--vary ...]   # parameter sweep
    drake-grind compare [--controllers ...] [--scenarios ...]   # every force law, one benchmark
    drake-grind show SCENARIO [--set ...]     # the fully resolved YAML: every key you can --set
    drake-grind list                          # shipped scenarios

Results go to stdout, progress and messages to stderr (``-q`` fewer, ``-v`` more). A bad
input is one line on stderr (exit status 2); a run the safety supervisor stopped exits 3,
one that failed or was interrupted 1, both with their outputs written.
"""

from __future__ import annotations

import sys

from drake_grind.cli.common import (  # noqa: F401  (the command line's public names)
    EXIT_BAD_INPUT,
    EXIT_COMPLETED,
    EXIT_INCOMPLETE,
    EXIT_STOPPED,
    Progress,
    _setup_logging,
    log,
)
from drake_grind.cli.parser import build_parser

__all__ = ["main", "build_parser", "Progress", "EXIT_COMPLETED", "EXIT_INCOMPLETE",
           "EXIT_BAD_INPUT", "EXIT_STOPPED"]


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    # < 0 quiet, > 0 verbose; -v/-q count before and after the command
    args.verbosity = args.verbose + args.verbose_top - args.quiet - args.quiet_top
    _setup_logging(args.verbosity)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        log.error("drake-grind: interrupted")
        return 130
    except (ValueError, RuntimeError, OSError, SystemExit) as e:
        # SystemExit: pydrake raises it on some internal assertions; it must not end the
        # process without a line
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        log.error("drake-grind: error: %s", msg)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
