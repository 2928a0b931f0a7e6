"""Run an arm scenario through the grinding cell and collect logs and metrics."""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_grind.cell.grinding_cell import (
    CELL_LOGGED_SIGNALS,
    CELL_SUPERVISOR_LOGGED_SIGNALS,
    GrindingCell,
    MakeGrindingCell,
)
from drake_grind.cell.identification import identification_report
from drake_grind.cell.replay import draw_replay_overlay, save_replay
from drake_grind.config import ArmScenario
from drake_grind.metrics import (
    first_contact_index,
    line_metrics,
    program_contact_metrics,
    safety_metrics,
)
from drake_grind.running import (
    END_TIME_SLACK,
    advance_keeping_partial,
    chunk_stops,
    final_supervisor_status,
)

__all__ = ["CellResult", "simulate_cell", "cell_metrics"]


@dc.dataclass
class CellResult:
    """Logged signals of a cell run (SI units), its metrics and how it ended.

    Attributes
    ----------
    t : ndarray (N,)
        Sample times, s (controller period).
    force : ndarray (N,)
        True normal contact force from the environment, N.
    force_measured : ndarray (N,)
        Normal force from the compensated sensor (what the controller sees), N.
    wrench_raw, wrench_compensated : ndarray (N, 6)
        Sensor reading and the compensated reading; ``[F; M]`` in the sensor
        frame S, N and N m. (The exact wrench at the measuring joint is the
        sensor's ``wrench_true`` port; it is not logged, since each evaluation
        after a step costs a plant solve.)
    contact_force_S : ndarray (N, 3)
        True contact force on the tool, in S, N.
    position, command, reference : ndarray (N,)
        Tool-axis position of the TCP from its nominal pose, the controller's
        command and its reference, m.
    k_e_hat, x_e_hat, k_e, x_e : ndarray (N,)
        Estimates and truth, N/m and m.
    sensor_abc : ndarray (N, 3)
        KUKA A, B, C of the sensor frame as the robot reports it, rad.
    metrics : dict
        See :func:`cell_metrics`.
    """

    scenario: ArmScenario
    t: np.ndarray
    force: np.ndarray
    force_measured: np.ndarray
    wrench_raw: np.ndarray
    wrench_compensated: np.ndarray
    contact_force_S: np.ndarray
    position: np.ndarray
    command: np.ndarray
    reference: np.ndarray
    k_e_hat: np.ndarray
    x_e_hat: np.ndarray
    k_e: np.ndarray
    x_e: np.ndarray
    sensor_abc: np.ndarray
    saturated: np.ndarray
    limited_cycles: np.ndarray
    metrics: dict
    completed: bool = True
    error: str | None = None
    status: np.ndarray | None = None  # the safety supervisor's status (N, 6)
    force_filtered: np.ndarray | None = None  # the force the controller used, N
    run_status: str = "completed"
    final_status: tuple | None = None  # (t, status row) after the last update

    def arrays(self) -> dict[str, np.ndarray]:
        """The logged signals by name (for ``np.savez``)."""
        return {f.name: getattr(self, f.name) for f in dc.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}



def cell_metrics(r: CellResult, wall_time_s: float | None) -> dict:
    """Metrics of a cell run: the 1-D keys (on the TRUE contact force) plus the cell's own.

    ``gravity_residual_max_N``: largest ``|compensated force - true contact force|``
    (3-vector, N) in free space, i.e. before first contact; ``compensation_error_rms_N``:
    RMS of the same over the whole run; ``force_error_rms_N``: RMS of ``f_d - f``
    over the last 0.5 s before each step and before the end; ``measured_force_error_N``:
    compensated normal force minus true normal force at the end of the program (the last
    sample at or before ``duration``, not after a retract, where there is no contact);
    ``sensor_saturated_samples``, ``interface_limited_cycles``.
    """
    sc = r.scenario
    prog = r.t <= sc.duration + 0.5 * sc.controller.period
    m = line_metrics(r.t[prog], r.force[prog], r.k_e_hat[prog], r.x_e_hat[prog],
                     f_d=sc.controller.f_d, band=sc.settle_band,
                     step_times=sc.surface.step_times(), wall_time_s=wall_time_s)
    m.update(safety_metrics(r.t, r.force, r.position, r.status, run_status=r.run_status,
                            final=r.final_status))
    m.update(program_contact_metrics(
        r.t, r.force, m, f_d=sc.controller.f_d, force_limit=sc.safety.force_limit,
        duration=sc.duration, max_out_fraction=sc.safety.max_out_of_contact_fraction,
        band=sc.settle_band, t_step=min(sc.surface.step_times(), default=None)))
    err = np.linalg.norm(r.wrench_compensated[:, :3] - r.contact_force_S, axis=1)
    i0 = first_contact_index(r.force)
    free = err[:i0] if i0 is not None else err
    m["gravity_residual_max_N"] = float(free.max()) if free.size else None
    m["compensation_error_rms_N"] = float(np.sqrt(np.mean(err**2))) if err.size else None
    last = int(np.flatnonzero(prog)[-1])
    m["measured_force_error_N"] = float(r.force_measured[last] - r.force[last])
    m["sensor_saturated_samples"] = int(np.count_nonzero(r.saturated > 0.5))
    m["interface_limited_cycles"] = int(r.limited_cycles[-1]) if r.limited_cycles.size else 0
    abc = np.degrees(np.unwrap(r.sensor_abc, axis=0)) if r.sensor_abc.size else None
    m["sensor_abc_span_deg"] = np.ptp(abc, axis=0).round(3).tolist() if abc is not None else None
    return m


def simulate_cell(scenario: ArmScenario, *, progress: Callable[[float], None] | None = None,
                  chunk_s: float = 0.25, meshcat_html: str | Path | None = None,
                  cell: GrindingCell | None = None) -> CellResult:
    """Simulate an arm scenario in the grinding cell.

    Parameters
    ----------
    scenario : ArmScenario
        What to run.
    progress : callable, optional
        Called with the fraction done (0 to 1) after each chunk.
    chunk_s : float
        Simulated time between progress reports, s.
    meshcat_html : path, optional
        Record the run in Meshcat and save it as one standalone HTML file
        (opens offline in a browser).
    cell : GrindingCell, optional
        A cell already built for this scenario (e.g. to reuse an identification).

    Returns
    -------
    CellResult
        With ``completed=False`` and ``error`` set, the samples computed before
        an interruption or failure.
    """
    meshcat = None
    if meshcat_html is not None and cell is None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    if cell is None:
        cell = MakeGrindingCell(scenario, meshcat=meshcat)
    diagram = cell.diagram
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    cell.set_initial_state(context)
    if cell.visualizer is not None and meshcat_html is not None:
        cell.visualizer.StartRecording(set_transforms_while_recording=False)
    t_final = scenario.duration + END_TIME_SLACK * scenario.controller.period
    if scenario.safety.enabled and scenario.approach.retract:
        ap = scenario.approach
        t_final += ap.retract_distance / ap.retract_speed + 0.1
    outcome = advance_keeping_partial(
        simulator, chunk_stops(t_final, chunk_s),
        on_stop=None if progress is None else (lambda t: progress(min(t / t_final, 1.0))))
    completed, error, wall = outcome.completed, outcome.error, outcome.wall_time_s

    names = list(CELL_LOGGED_SIGNALS) + [n for n in CELL_SUPERVISOR_LOGGED_SIGNALS
                                         if n not in CELL_LOGGED_SIGNALS]
    logs = {name: diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
            for name in names if diagram.HasSubsystemNamed(f"log_{name}")}
    n = min(log.sample_times().size for log in logs.values())
    d = {name: log.data()[:, :n] for name, log in logs.items()}
    t_log = logs["force"].sample_times()[:n].copy()
    result = CellResult(
        scenario=scenario, t=t_log, force=d["force"][0].copy(),
        force_measured=d["force_measured"][0].copy(), wrench_raw=d["wrench_raw"].T.copy(),
        wrench_compensated=d["wrench_compensated"].T.copy(),
        contact_force_S=d["contact_force_S"].T.copy(), position=d["position"][0].copy(),
        command=d["command"][0].copy(), reference=d["reference"][0].copy(),
        k_e_hat=d["estimates"][0].copy(), x_e_hat=d["estimates"][1].copy(),
        k_e=d["surface"][0].copy(), x_e=d["surface"][1].copy(),
        sensor_abc=d["sensor_abc"].T.copy(), saturated=d["saturated"][0].copy(),
        limited_cycles=d["limited_cycles"][0].copy(), metrics={}, completed=completed,
        error=error, status=d["status"].T.copy() if "status" in d else None,
        force_filtered=d["force_filtered"][0].copy() if "force_filtered" in d else None,
        run_status=outcome.status, final_status=final_supervisor_status(diagram, context))
    result.metrics = cell_metrics(result, wall) if n else {}
    result.metrics["completed"] = completed
    if cell.identification is not None:
        result.metrics.update(identification_report(cell))
    if cell.visualizer is not None and meshcat_html is not None:
        target = cell.subsystem("target")
        save_replay(cell.visualizer, cell.meshcat, meshcat_html, overlay=lambda mc: (
            draw_replay_overlay(mc, t=result.t, force=result.force, position=result.position,
                                pose_at=target.nominal_pose, f_d=scenario.controller.f_d)))
    return result
