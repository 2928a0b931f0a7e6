"""Running a Drake simulation in steps that report progress and keep what was computed.

Shared by the 1-D loop, the cell and the job: a run that is interrupted (Ctrl-C)
or fails stops where it is, and the caller still reads its loggers.
"""

from __future__ import annotations

import dataclasses as dc
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

__all__ = ["END_TIME_SLACK", "RunOutcome", "chunk_stops", "advance_keeping_partial",
           "save_meshcat_recording", "final_supervisor_status", "ProgressBar"]

#: Fraction of a period added to a run's end time, so that the periodic event at
#: ``N * T`` is reached although ``N * T`` may round to just above the duration
#: in floating point (``700 * 0.001 = 0.7000000000000001``).
END_TIME_SLACK = 1e-6


@dc.dataclass
class RunOutcome:
    """How a run ended.

    ``status`` is ``"completed"``, ``"stopped: <reason>"`` (the safety supervisor ended
    it), ``"interrupted at t = ... s"`` (Ctrl-C) or ``"failed at t = ... s: <error>"``;
    ``completed`` is True for the first only, and ``error`` is the status otherwise.
    """

    completed: bool
    error: str | None
    wall_time_s: float
    status: str = "completed"
    t_end: float | None = None  # simulated time reached, s

    @property
    def stopped(self) -> bool:
        """True if the safety supervisor stopped the run."""
        return self.status.startswith("stopped")


def chunk_stops(t_final: float, chunk_s: float, extra: Iterable[float] = ()) -> list[float]:
    """Times ``chunk_s, 2 chunk_s, ...`` up to ``t_final`` (included), merged with ``extra``."""
    return sorted({*np.arange(chunk_s, t_final, chunk_s).tolist(), *extra, t_final})


def advance_keeping_partial(simulator, stops: Iterable[float], *,
                            on_start: Callable[[], None] | None = None,
                            on_stop: Callable[[float], None] | None = None) -> RunOutcome:
    """``Initialize`` then ``AdvanceTo`` each stop; an interruption, a termination
    requested by a system (the safety supervisor's stop or its completed retract) or an
    error ends the run early without raising: the loggers keep the samples computed so
    far, and the outcome says why it ended.

    Drake's failures inside a run (``RuntimeError``, and the ``SystemExit`` pydrake
    raises on some internal assertions) become ``failed at t = ...: <message>``.

    Parameters
    ----------
    simulator : pydrake.systems.analysis.Simulator
    stops : iterable of float
        Increasing times to advance to, s.
    on_start : callable, optional
        Called once after ``Initialize``.
    on_stop : callable, optional
        Called with each stop time after reaching it (progress, snapshots).
    """
    from pydrake.systems.analysis import SimulatorStatus

    context = simulator.get_context()
    status = "completed"
    wall0 = time.perf_counter()
    try:
        simulator.Initialize()
        if on_start is not None:
            on_start()
        for t in stops:
            result = simulator.AdvanceTo(float(t))
            if result.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
                status = result.message() or "stopped"
                if on_stop is not None:
                    on_stop(float(context.get_time()))
                break
            if on_stop is not None:
                on_stop(float(t))
    except KeyboardInterrupt:
        status = f"interrupted at t = {context.get_time():.3f} s"
    except (Exception, SystemExit) as e:  # keep what was computed, report why it stopped
        msg = str(e).strip() or type(e).__name__
        status = f"failed at t = {context.get_time():.3f} s: {msg}"
    completed = status == "completed"
    return RunOutcome(completed, None if completed else status,
                      time.perf_counter() - wall0, status, float(context.get_time()))


def save_meshcat_recording(visualizer, meshcat, path, *,
                           before_publish: Callable | None = None) -> None:
    """Stop a MeshcatVisualizer recording, publish it, and save one standalone HTML file.

    ``before_publish(meshcat)``, if given, is called between the two: what it adds to the
    scene or to ``meshcat.get_mutable_recording()`` is in the file.
    """
    visualizer.StopRecording()
    if before_publish is not None:
        before_publish(meshcat)
    visualizer.PublishRecording()
    from drake_grind.outputs import atomic_write_text

    atomic_write_text(Path(path), meshcat.StaticHtml())  # never a truncated replay


def final_supervisor_status(diagram, context):
    """``(t, status row)`` of the diagram's ``supervisor`` after the last update, or None
    without one (a run ended by a termination logs no sample after its last update)."""
    if not diagram.HasSubsystemNamed("supervisor"):
        return None
    sup = diagram.GetSubsystemByName("supervisor")
    row = sup.get_status_output_port().Eval(sup.GetMyContextFromRoot(context)).copy()
    return float(context.get_time()), row


class ProgressBar:
    """A progress bar with elapsed time and ETA for long runs in a notebook or a script
    (``tqdm.auto``: a widget in Jupyter, text elsewhere), fed the way the runs report.

    - ``bar(fraction)``: one run's fraction done (``progress=`` of ``simulate_line``,
      ``simulate_cell``, ``run_job``);
    - ``bar.part(key, fraction)``: the fraction of one of ``parts`` runs (``progress=`` of
      ``run_experiment``, which reports ``(label, fraction)``);
    - ``bar.step(label)``: one of ``parts`` runs finished (``progress=`` of
      ``run_fault_campaign`` in parallel).

    Use it as a context manager (or call ``close()``) so that it ends at its last value.

    Examples
    --------
    >>> with ProgressBar("demo", disable=True) as bar:
    ...     bar(0.5)
    >>> bar.fraction
    0.5
    """

    def __init__(self, label: str, *, parts: int = 1, disable: bool = False):
        from tqdm.auto import tqdm

        self.label, self.parts = label, max(int(parts), 1)
        self._lock = threading.Lock()  # parallel runs report from a relay thread
        self._done: dict = {}
        self.fraction = 0.0
        self._bar = tqdm(total=100, desc=label, disable=disable, leave=True,
                         bar_format="{desc} {bar} {percentage:3.0f}% [{elapsed}<{remaining}]")

    def _show(self, fraction: float) -> None:
        self.fraction = min(max(float(fraction), 0.0), 1.0)
        self._bar.n = round(100 * self.fraction, 1)
        self._bar.refresh()

    def __call__(self, fraction: float) -> None:
        with self._lock:
            self._show(fraction)

    def part(self, key, fraction: float) -> None:
        with self._lock:
            self._done[key] = min(max(float(fraction), 0.0), 1.0)
            self._show(sum(self._done.values()) / self.parts)

    def step(self, label=None) -> None:
        self.part(len(self._done) if label is None else label, 1.0)
        if label is not None:
            self._bar.set_postfix_str(str(label), refresh=True)

    def close(self) -> None:
        self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
