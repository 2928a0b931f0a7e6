"""Shared pieces of the command line: progress, messages, summaries, exit codes."""

from __future__ import annotations

import logging
import math
import re
import sys
import time
from pathlib import Path

log = logging.getLogger("drake_grind")

#: The paper's requirement (Section 3.4): back at F_d within 0.5 s after a change.
REQUIREMENT_S = 0.5
PAPER_SCENARIOS = ("position-step", "stiffness-step")

#: Exit codes: it ran to its end; it was interrupted, failed or is incomplete (its outputs
#: in ``<out>.incomplete``); a bad input (one error line); the safety supervisor stopped it.
EXIT_COMPLETED, EXIT_INCOMPLETE, EXIT_BAD_INPUT, EXIT_STOPPED = 0, 1, 2, 3

#: The exit-status contract, as ``--help`` prints it.
EXIT_STATUS_HELP = (
    "exit status (every command): 0 ran to its end (a campaign - faults, compare, sweep, "
    "experiment, paper - its table is complete, whatever its rows found); 1 interrupted, "
    "failed or incomplete (outputs in <out>.incomplete); 2 bad input (one line on stderr); "
    "3 stopped by the safety supervisor (single runs: run, simulate). Campaigns with "
    "--strict: 1 if a row failed, 3 if the supervisor stopped a row.")

#: Rough real-time factors on a 2-core machine (simulated s per wall s), for the estimate
#: a long run prints before it starts.
_TYPICAL_RTF = {"line": 15.0, "arm": 1.2, "job": 0.9}


# ----------------------------------------------------------------------------------
# Progress and messages.
# ----------------------------------------------------------------------------------

class Progress:
    """A progress bar with elapsed time and ETA: tqdm on a terminal; otherwise (a log
    file, CI) one line every ``report_s`` seconds. Call it with the fraction done."""

    def __init__(self, label: str, *, enabled: bool = True, report_s: float = 30.0):
        self.label, self.enabled, self.report_s = label, enabled, report_s
        self._bar = None
        self._ended = False
        self._t0 = time.perf_counter()
        self._last_report = self._t0
        self._tty = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()

    def __call__(self, fraction: float) -> None:
        if not self.enabled or self._ended:
            return
        fraction = min(max(float(fraction), 0.0), 1.0)
        if fraction >= 1.0:  # the step ended: its bar closes now, not when the run ends
            self._ended = True
        if self._tty and self._bar is None:  # shown from its first report
            from tqdm import tqdm

            self._bar = tqdm(total=100, desc=self.label, file=sys.stderr, leave=True,
                             bar_format="{desc} {bar} {percentage:3.0f}% "
                                        "[{elapsed}<{remaining}]")
        if self._bar is not None:
            if self._bar.desc != self.label:  # a caller may update the label (counts)
                self._bar.set_description_str(self.label, refresh=False)
            self._bar.n = round(100 * fraction, 1)
            self._bar.refresh()
            if self._ended:
                self.close()
            return
        now = time.perf_counter()
        if now - self._last_report >= self.report_s or fraction >= 1.0:
            self._last_report = now
            elapsed = now - self._t0
            eta = elapsed * (1 - fraction) / fraction if fraction > 0 else math.nan
            log.info("%s: %3.0f %% after %s, about %s to go", self.label, 100 * fraction,
                     _hms(elapsed), _hms(eta))

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _hms(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}" if m < 60 else f"{m // 60}:{m % 60:02d}:{s:02d}"


def _setup_logging(verbosity: int) -> None:
    level = logging.WARNING if verbosity < 0 else logging.DEBUG if verbosity > 0 else \
        logging.INFO
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    root = logging.getLogger()
    for h in list(root.handlers):
        root.removeHandler(h)
    root.addHandler(handler)
    root.setLevel(logging.WARNING)
    log.setLevel(level)
    # Drake's own INFO lines ("Meshcat listening ...") only with -v. Importing pydrake
    # resets Drake's C++ log level to INFO: set it after the import (which syncs it).
    import pydrake.common  # noqa: F401

    logging.getLogger("drake").setLevel(logging.INFO if verbosity > 0 else logging.WARNING)


#: Source files of numba's compiler and llvmlite: a Ctrl-C there waits for them.
_COMPILING = re.compile(r"[/\\](numba|llvmlite)[/\\]")


def _install_interrupt_handler() -> None:
    """Ctrl-C as KeyboardInterrupt, but never in the middle of an import or of numba's
    compilation: pydrake's C++ modules turn an interruption of their initialisation into
    ``ImportError: initialization failed`` and print a 30-line trace, and an interrupt
    inside llvmlite's ctypes callbacks prints "Exception ignored ..." traces. There the
    signal is deferred (sent again 50 ms later) until the import or the compilation has
    finished. A SIGINT the parent ignores stays ignored."""
    import os
    import signal
    import threading

    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return

    def handler(signum, frame):
        f = frame
        while f is not None:
            name = f.f_code.co_filename
            if name.startswith("<frozen importlib") or _COMPILING.search(name):
                threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()
                return
            f = f.f_back
        raise KeyboardInterrupt

    try:
        signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread (main() called from a thread): leave it
        pass


def _fmt(x, unit="", digits=3):
    if x is None:
        return "not settled" if unit == "s" else "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"


def _exit_code(m: dict) -> int:
    status = m.get("status", "completed" if m.get("completed", True) else "failed")
    if status == "completed":
        return EXIT_COMPLETED
    return EXIT_STOPPED if status.startswith("stopped") else EXIT_INCOMPLETE


def _safety_line(m: dict) -> str:
    events = m.get("safety_event_log") or []
    shown = "; ".join(f"{e['t_s']:.3f} s {e['message']}" for e in events[:3])
    more = f"; ... ({len(events) - 3} more)" if len(events) > 3 else ""
    return (f"  approach speed max {_fmt(m.get('approach_speed_max_mm_per_s'), 'mm/s')}; "
            f"safety events {m.get('safety_events', 0)}" + (f": {shown}{more}" if events else ""))


def _summary(name: str, m: dict) -> str:
    has_step = m.get("peak_force_after_step_N") is not None
    lines = [
        f"{name}: {m.get('status', 'completed' if m.get('completed', True) else 'INCOMPLETE')}",
        f"  first contact at {_fmt(m.get('t_first_contact_s'), 's')}, "
        f"impact peak {_fmt(m.get('impact_peak_N', m.get('peak_force_N')), 'N')}",
        f"  settling (±band of F_d) after contact {_fmt(m.get('settling_time_contact_s'), 's')}, "
        f"after step "
        f"{_fmt(m.get('settling_time_step_s'), 's') if has_step else 'n/a (no step)'}",
        f"  steady-state error {_fmt(m.get('steady_state_error_N'), 'N')}, "
        f"k^_e = {_fmt(m.get('k_e_hat_final_N_per_m'), 'N/m', 6)}, "
        f"x^_e = {_fmt(m.get('x_e_hat_final_m'), 'm', 5)}, "
        f"contact lost: {_fmt(m.get('contact_lost'))}",
        _safety_line(m),
        f"  real-time factor {_fmt(m.get('real_time_factor'), 'x')}",
    ]
    if "gravity_residual_max_N" in m:
        lines.insert(-1, "  gravity residual in free space "
                         f"{_fmt(m['gravity_residual_max_N'], 'N')}, force error RMS "
                         f"{_fmt(m.get('force_error_rms_N'), 'N')}, "
                         f"sensor A/B/C span {m.get('sensor_abc_span_deg')} deg")
    if "identification_weight_error_N" in m:
        lines.insert(-1, f"  identification errors: weight "
                         f"{_fmt(m['identification_weight_error_N'], 'N')}, centre of mass "
                         f"{_fmt(m['identification_com_error_mm'], 'mm')}, force bias "
                         f"{_fmt(m['identification_force_bias_error_N'], 'N')}")
    return "\n".join(lines)


def _job_summary(m: dict) -> str:
    from drake_grind.job.experiment import PAPER_EFFICIENCY_CM2_PER_S

    def f(key, unit="", digits=3):
        return _fmt(m.get(key), unit, digits)

    return "\n".join([
        f"  first contact at {f('t_first_contact_s', 's')}, impact peak "
        f"{f('impact_peak_N', 'N')}",
        _safety_line(m),
        f"  path {f('path_length_m', 'm')} over {m.get('taught_points')} taught points "
        f"(coverage {f('path_coverage')}), {m.get('passes_completed')} of "
        f"{m.get('passes')} pass(es), grinding time {f('grinding_time_s', 's')}",
        f"  force: mean {f('force_mean_N', 'N')}, max fluctuation "
        f"{f('force_fluctuation_max_N', 'N')} ({f('force_fluctuation_pct', '%')}), "
        f"RMS error {f('force_error_rms_N', 'N')}",
        f"  removal: mean depth {f('removal_depth_mean_um', 'µm')} "
        f"(std {f('removal_depth_std_um', 'µm')}), residual marks "
        f"{f('initial_mark_height_um', 'µm')} -> {f('residual_mark_height_um', 'µm')}, "
        f"efficiency {f('efficiency_cm2_per_s', 'cm²/s')} "
        f"({f('efficiency_20_passes_cm2_per_s', 'cm²/s')} over 20 passes; the paper "
        f"{PAPER_EFFICIENCY_CM2_PER_S:g})",
        f"  real-time factor {f('real_time_factor', 'x')}",
    ])


def _warn_incomplete(result) -> None:
    if not result.completed:
        t = getattr(result, "t", None)
        t_end = t[-1] if t is not None and t.size else 0.0
        log.error("drake-grind: %s; the outputs hold the run up to t = %.3f s",
                  result.error, t_end)


def _warnings(scenario) -> None:
    from drake_grind.scenarios import scenario_warnings

    for w in scenario_warnings(scenario):
        log.warning("drake-grind: warning: %s", w)


def _wall_time_note(scenario, simulated_s: float) -> None:
    from drake_grind.scenarios import scenario_kind

    est = simulated_s / _TYPICAL_RTF[scenario_kind(scenario)]
    if est > 60.0:
        log.info("%s: %.0f s to simulate, expected wall time about %s on a 2-core machine",
                 scenario.name, simulated_s, _hms(est))


def _check_html(path) -> Path | None:
    """A --meshcat-html destination: its folder must exist and be writable."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"--meshcat-html {p}: is a folder; give a file name (replay.html)")
    import os

    try:  # the folder, never the file: a run that does not end leaves no empty replay
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"--meshcat-html {p}: cannot be written ({e.strerror})") from None
    if not os.access(p.parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ValueError(f"--meshcat-html {p}: cannot be written (permission denied)")
    return p


class _SetProgress:
    """Progress of a set of runs: in one process a bar per run; in several, one bar of the
    whole set (each run's fraction as its worker reports it; the fault campaign's runs
    report only their end)."""

    def __init__(self, label: str, n_runs: int, n_proc: int, enabled: bool):
        self.label, self.n_runs, self.n_proc, self.enabled = label, n_runs, n_proc, enabled
        self._bars = {}
        self._fractions: dict = {}
        self._total = (Progress(f"{label} in {n_proc} processes", enabled=enabled)
                       if n_proc > 1 else None)

    def __call__(self, label: str, fraction: float = 1.0) -> None:
        if self._total is not None:
            if fraction >= 1.0:
                log.debug("  %s: done", label)
            self._fractions[label] = min(max(float(fraction), 0.0), 1.0)
            self._total(sum(self._fractions.values()) / self.n_runs)
            return
        if label not in self._bars:
            for b in self._bars.values():
                b.close()
            self._bars[label] = Progress(label, enabled=self.enabled)
        self._bars[label](fraction)

    def close(self) -> None:
        for b in [*self._bars.values(), self._total]:
            if b is not None:
                b.close()


def _set_progress(label, n_runs, n_proc, args) -> _SetProgress:
    return _SetProgress(label, n_runs, n_proc, args.verbosity >= 0)


def _unfinished(s: str) -> bool:
    """A row that did not run to its end (the campaign was interrupted, or it never ran).
    A row ``incomplete: <why>`` ran to its end and found that the work was not done (out
    of contact, never touched): a finding, like ``stopped`` or ``failed``."""
    return s.startswith(("not run", "interrupted"))


def _table_status(statuses, complete: bool) -> str:
    """The status of a campaign's folder: ``completed`` once its table holds every row,
    whatever the rows found; ``incomplete: ...`` otherwise."""
    statuses = [s or "not run" for s in statuses]
    missing = sum(_unfinished(s) for s in statuses)
    if complete and not missing:
        return "completed"
    return f"incomplete: {missing} row(s) interrupted or not run" if missing else \
        "incomplete: the table is missing rows"


def _campaign_exit(statuses, *, complete: bool, strict: bool = False) -> int:
    """Exit status of a campaign (faults, compare, experiment, paper): 1 if its table is
    incomplete (interrupted, a row not run); else 0 whatever the rows found. With
    ``strict``: 1 if a row failed or its run was incomplete, else 3 if the supervisor
    stopped a row."""
    statuses = [s or "not run" for s in statuses]
    if not complete or any(_unfinished(s) for s in statuses):
        return EXIT_INCOMPLETE
    if strict:
        if any(not (s == "completed" or s.startswith("stopped")) for s in statuses):
            return EXIT_INCOMPLETE
        if any(s.startswith("stopped") for s in statuses):
            return EXIT_STOPPED
    return EXIT_COMPLETED
