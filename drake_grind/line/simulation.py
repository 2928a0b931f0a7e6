"""Run a 1-D scenario in Drake and collect its logs and metrics."""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from drake_grind.config import LineScenario
from drake_grind.line.loop import MakeLineLoop
from drake_grind.metrics import line_metrics, program_contact_metrics, safety_metrics
from drake_grind.running import (
    END_TIME_SLACK,
    advance_keeping_partial,
    chunk_stops,
    final_supervisor_status,
)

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
    force_measured : ndarray
        The force the controller uses (after the sensor and the supervisor), N.
    status : ndarray (N, 6) or None
        The safety supervisor's status (None without a supervisor).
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
    force_measured: np.ndarray | None = None
    status: np.ndarray | None = None

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged signals by name (for ``np.savez`` or CSV)."""
        return {f.name: getattr(self, f.name) for f in dc.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}



def simulate_line(scenario: LineScenario, *, progress: Callable[[float], None] | None = None,
                  chunk_s: float = 0.25, controller=None) -> LineResult:
    """Simulate a 1-D scenario with Drake's ``Simulator``.

    Parameters
    ----------
    scenario : LineScenario
        What to run (validated).
    progress : callable, optional
        Called with the fraction done (0 to 1) after each chunk.
    chunk_s : float
        Simulated time between progress reports, s.
    controller : System, optional
        A force controller of the user's in place of the scenario's own (the contract of
        :mod:`drake_grind.systems.force_controller`; see :func:`MakeLineLoop`).

    Returns
    -------
    LineResult
        If the run is interrupted (KeyboardInterrupt) or fails, the result
        holds the samples computed so far with ``completed=False``.
    """
    diagram = MakeLineLoop(scenario, controller)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    if diagram.HasSubsystemNamed("sensor_noise"):
        noise = diagram.GetSubsystemByName("sensor_noise")
        noise.SetRandomContext(noise.GetMyMutableContextFromRoot(context),
                               RandomGenerator(scenario.sensor.seed))
    t_final = scenario.duration + END_TIME_SLACK * scenario.controller.period
    if scenario.safety.enabled and scenario.approach.retract:
        ap = scenario.approach
        t_final += ap.retract_distance / ap.retract_speed + 0.1
    outcome = advance_keeping_partial(
        simulator, chunk_stops(t_final, chunk_s),
        on_stop=None if progress is None else (lambda t: progress(min(t / t_final, 1.0))))
    completed, error, wall = outcome.completed, outcome.error, outcome.wall_time_s

    names = [n for n in ("force", "position", "command", "estimates", "reference",
                         "surface", "force_measured", "status")
             if diagram.HasSubsystemNamed(f"log_{n}")]
    logs = {name: diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
            for name in names}
    n = min(log.sample_times().size for log in logs.values())
    t_log = logs["force"].sample_times()[:n].copy()
    data = {name: log.data()[:, :n] for name, log in logs.items()}
    est = data["estimates"]
    surf = data["surface"]
    cfg = scenario.controller
    force = data["force"][0].copy()
    force_measured = data["force_measured"][0].copy() if "force_measured" in data else force
    status = data["status"].T.copy() if "status" in data else None
    in_program = t_log <= scenario.duration + 0.5 * cfg.period
    metrics = line_metrics(
        t_log[in_program], force[in_program], est[0][in_program], est[1][in_program],
        f_d=cfg.f_d, band=scenario.settle_band,
        step_times=scenario.environment.step_times(), wall_time_s=wall) if n else {}
    metrics.update(safety_metrics(t_log, force, data["position"][0], status,
                                  run_status=outcome.status,
                                  final=final_supervisor_status(diagram, context)))
    metrics.update(program_contact_metrics(
        t_log, force, metrics, f_d=cfg.f_d, force_limit=scenario.safety.force_limit,
        duration=scenario.duration,
        max_out_fraction=scenario.safety.max_out_of_contact_fraction))
    metrics["completed"] = completed
    return LineResult(
        scenario=scenario, t=t_log, force=force,
        position=data["position"][0].copy(), command=data["command"][0].copy(),
        reference=data["reference"][0].copy(), k_e_hat=est[0].copy(), x_e_hat=est[1].copy(),
        k_e=surf[0].copy(), x_e=surf[1].copy(), metrics=metrics, completed=completed,
        error=error, force_measured=force_measured, status=status)
