"""Run a 1-D scenario in Drake and collect its logs and metrics."""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_grind.config import LineScenario
from drake_grind.line.loop import LOGGED_SIGNALS, MakeLineLoop
from drake_grind.metrics import line_metrics
from drake_grind.running import END_TIME_SLACK, advance_keeping_partial, chunk_stops

__all__ = ["LineResult", "simulate_line"]


@dc.dataclass
class LineResult:
    """Logged signals of a 1-D run (SI units), its metrics and how it ended.

    Attributes
    ----------
    t : ndarray
        Sample times, s (one per controller period).
    force : ndarray
        Contact force, N (the value the controller measures at ``t``).
    position, command, reference : ndarray
        Tool position, commanded position and reference ``x^_d``, m.
    k_e_hat, x_e_hat : ndarray
        Estimates, N/m and m.
    k_e, x_e : ndarray
        True environment stiffness (N/m) and position (m).
    metrics : dict
        See :func:`drake_grind.metrics.line_metrics`.
    completed : bool
        False if the run was interrupted or failed; the arrays then hold what
        had been computed, and ``error`` says why.
    """

    scenario: LineScenario
    t: np.ndarray
    force: np.ndarray
    position: np.ndarray
    command: np.ndarray
    reference: np.ndarray
    k_e_hat: np.ndarray
    x_e_hat: np.ndarray
    k_e: np.ndarray
    x_e: np.ndarray
    metrics: dict
    completed: bool = True
    error: str | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged signals by name (for ``np.savez`` or CSV)."""
        return {f.name: getattr(self, f.name) for f in dc.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}

    def save_csv(self, path) -> None:
        """Write the signals as CSV with a header naming each column and its unit."""
        units = {"t": "s", "force": "N", "position": "m", "command": "m", "reference": "m",
                 "k_e_hat": "N_per_m", "x_e_hat": "m", "k_e": "N_per_m", "x_e": "m"}
        cols = self.arrays()
        header = ",".join(f"{k}_{units.get(k, '')}".rstrip("_") for k in cols)
        np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",",
                   header=header, comments="", fmt="%.10g")


def simulate_line(scenario: LineScenario, *, progress: Callable[[float], None] | None = None,
                  chunk_s: float = 0.25) -> LineResult:
    """Simulate a 1-D scenario with Drake's ``Simulator``.

    Parameters
    ----------
    scenario : LineScenario
        What to run (validated).
    progress : callable, optional
        Called with the fraction done (0 to 1) after each chunk.
    chunk_s : float
        Simulated time between progress reports, s.

    Returns
    -------
    LineResult
        If the run is interrupted (KeyboardInterrupt) or fails, the result
        holds the samples computed so far with ``completed=False``.
    """
    diagram = MakeLineLoop(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    t_final = scenario.duration + END_TIME_SLACK * scenario.controller.period
    outcome = advance_keeping_partial(
        simulator, chunk_stops(t_final, chunk_s),
        on_stop=None if progress is None else (lambda t: progress(min(t / scenario.duration,
                                                                      1.0))))
    completed, error, wall = outcome.completed, outcome.error, outcome.wall_time_s

    logs = {name: diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
            for name in LOGGED_SIGNALS}
    t_log = logs["force"].sample_times().copy()
    n = t_log.size
    data = {name: log.data()[:, :n] for name, log in logs.items()}
    est = data["estimates"]
    surf = data["surface"]
    cfg = scenario.controller
    metrics = line_metrics(
        t_log, data["force"][0], est[0], est[1], f_d=cfg.f_d, band=scenario.settle_band,
        step_times=scenario.environment.step_times(), wall_time_s=wall) if n else {}
    metrics["completed"] = completed
    return LineResult(
        scenario=scenario, t=t_log, force=data["force"][0].copy(),
        position=data["position"][0].copy(), command=data["command"][0].copy(),
        reference=data["reference"][0].copy(), k_e_hat=est[0].copy(), x_e_hat=est[1].copy(),
        k_e=surf[0].copy(), x_e=surf[1].copy(), metrics=metrics, completed=completed,
        error=error)
