"""Running a Drake simulation in steps that report progress and keep what was computed.

Shared by the 1-D loop, the cell and the job: a run that is interrupted (Ctrl-C)
or fails stops where it is, and the caller still reads its loggers.
"""

from __future__ import annotations

import dataclasses as dc
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

__all__ = ["END_TIME_SLACK", "RunOutcome", "chunk_stops", "advance_keeping_partial",
           "save_meshcat_recording"]

#: Fraction of a period added to a run's end time, so that the periodic event at
#: ``N * T`` is reached although ``N * T`` may round to just above the duration
#: in floating point (``700 * 0.001 = 0.7000000000000001``).
END_TIME_SLACK = 1e-6


@dc.dataclass
class RunOutcome:
    """How a run ended: ``completed``, else ``error`` says where and why; wall time, s."""

    completed: bool
    error: str | None
    wall_time_s: float


def chunk_stops(t_final: float, chunk_s: float, extra: Iterable[float] = ()) -> list[float]:
    """Times ``chunk_s, 2 chunk_s, ...`` up to ``t_final`` (included), merged with ``extra``."""
    return sorted({*np.arange(chunk_s, t_final, chunk_s).tolist(), *extra, t_final})


def advance_keeping_partial(simulator, stops: Iterable[float], *,
                            on_start: Callable[[], None] | None = None,
                            on_stop: Callable[[float], None] | None = None) -> RunOutcome:
    """``Initialize`` then ``AdvanceTo`` each stop; a KeyboardInterrupt or an error ends
    the run early without raising (the loggers keep the samples computed so far).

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
    context = simulator.get_context()
    completed, error = True, None
    wall0 = time.perf_counter()
    try:
        simulator.Initialize()
        if on_start is not None:
            on_start()
        for t in stops:
            simulator.AdvanceTo(float(t))
            if on_stop is not None:
                on_stop(float(t))
    except KeyboardInterrupt:
        completed, error = False, f"interrupted at t = {context.get_time():.3f} s"
    except Exception as e:  # keep what was computed, report why it stopped
        completed, error = False, f"failed at t = {context.get_time():.3f} s: {e}"
    return RunOutcome(completed, error, time.perf_counter() - wall0)


def save_meshcat_recording(visualizer, meshcat, path) -> None:
    """Stop a MeshcatVisualizer recording, publish it, and save one standalone HTML file."""
    visualizer.StopRecording()
    visualizer.PublishRecording()
    Path(path).write_text(meshcat.StaticHtml())
