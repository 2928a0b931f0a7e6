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

Results go to stdout, progress and messages to stderr (``-q``: results and errors only,
``-v`` more). The exit status, the same for every command (:data:`EXIT_STATUS_HELP`):
0 it ran to its end (a campaign: its table is complete, whatever its rows found), 1 it was
interrupted or is incomplete, 2 bad input (one line on stderr), 3 the safety supervisor
stopped the run (single runs; a campaign with ``--strict``).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys

from drake_grind.cli.common import (  # noqa: F401  (the command line's public names)
    EXIT_BAD_INPUT,
    EXIT_COMPLETED,
    EXIT_INCOMPLETE,
    EXIT_STATUS_HELP,
    EXIT_STOPPED,
    Progress,
    _install_interrupt_handler,
    _setup_logging,
    log,
)
from drake_grind.cli.parser import build_parser

__all__ = ["main", "build_parser", "Progress", "EXIT_COMPLETED", "EXIT_INCOMPLETE",
           "EXIT_BAD_INPUT", "EXIT_STOPPED"]


def main(argv=None) -> int:
    """Run the command line; returns the exit status (see :data:`EXIT_STATUS_HELP`)."""
    from drake_grind.outputs import OutputWriteError

    previous = signal.getsignal(signal.SIGINT)
    _install_interrupt_handler()
    try:
        parser = build_parser()
    except KeyboardInterrupt:
        log.error("drake-grind: interrupted; nothing was left looking complete")
        return EXIT_INCOMPLETE
    args = parser.parse_args(argv)
    # < 0 quiet, > 0 verbose; -v/-q count before and after the command
    args.verbosity = args.verbose + args.verbose_top - args.quiet - args.quiet_top
    try:
        _setup_logging(args.verbosity)
        return args.func(args)
    except (KeyboardInterrupt, ImportError) as e:
        if isinstance(e, ImportError) and not isinstance(e.__cause__ or e.__context__,
                                                         KeyboardInterrupt):
            raise  # a real ImportError: a broken install, not an interruption
        log.error("drake-grind: interrupted; nothing was left looking complete")
        return EXIT_INCOMPLETE
    except BrokenPipeError:
        # The reader of stdout stopped reading (``drake-grind list | head``): not an error
        # to report on stderr, but what was printed is not all there is (exit 1). Point
        # stdout at /dev/null so that the interpreter's last flush does not raise again.
        with contextlib.suppress(OSError, ValueError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return EXIT_INCOMPLETE
    except OutputWriteError as e:  # the run's outputs could not be written: incomplete
        log.error("drake-grind: error: %s", e.strerror or e)
        return EXIT_INCOMPLETE
    except (ValueError, RuntimeError, OSError, SystemExit) as e:
        # SystemExit: pydrake raises it on some internal assertions; it must not end the
        # process without a line
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        log.error("drake-grind: error: %s", msg)
        return EXIT_BAD_INPUT
    finally:
        # The command line's process ends now: a second Ctrl-C while the interpreter winds
        # down (Meshcat's threads, pydrake's teardown) must not print a traceback over the
        # one line. Called from Python (argv given), the caller's handler comes back.
        with contextlib.suppress(ValueError, TypeError):  # not in the main thread
            signal.signal(signal.SIGINT, signal.SIG_IGN if argv is None else previous)


if __name__ == "__main__":
    sys.exit(main())
