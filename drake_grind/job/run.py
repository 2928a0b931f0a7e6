"""Running a grinding job pass by pass; the result keeps what was computed if it stops.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_grind.config import JobScenario
from drake_grind.job.grinding_job import MakeGrindingJob
from drake_grind.job.metrics import job_metrics
from drake_grind.job.planning import JobPlan
from drake_grind.running import (
    advance_keeping_partial,
    chunk_stops,
    final_supervisor_status,
    save_meshcat_recording,
)

__all__ = ["JobResult", "run_job"]


@dc.dataclass
class JobResult:
    """A grinding job's logs (SI), its removal map and history, and its metrics.

    Attributes
    ----------
    t, force, force_measured, position, command : ndarray (N,)
        Time (s), true and compensated normal force (N), tool-axis position and
        command relative to the nominal path (m).
    index, progress : ndarray (N,)
        Current segment of the taught path and the fraction of path travelled.
    compensation : ndarray (N, 2)
        Compensation of the current and the next taught point, m.
    tcp_position : ndarray (N, 3)
        Measured TCP position in the robot base, m.
    taught_W : ndarray (M, 3)
        Taught TCP positions of all passes, m.
    removal_map : RemovalMap or None
        The patch's height map at the end.
    residual_history_um : list of float
        Residual milling-mark height before the job and after each pass, um.
    pass_end_times : list of float
        When each pass ends (the TCP passes its last taught point), s.
    status : ndarray (N, 6) or None
        The safety supervisor's status (None without a supervisor).
    motion_start_s : float
        When the TCP started along the path (after the approach and the dwell), s.
    metrics : dict
        See :func:`job_metrics`.
    """

    scenario: JobScenario
    plan: JobPlan
    t: np.ndarray
    force: np.ndarray
    force_measured: np.ndarray
    position: np.ndarray
    command: np.ndarray
    k_e_hat: np.ndarray
    x_e_hat: np.ndarray
    index: np.ndarray
    progress: np.ndarray
    compensation: np.ndarray
    tcp_position: np.ndarray
    taught_W: np.ndarray
    removal_map: object
    residual_history_um: list
    pass_end_times: list
    metrics: dict
    completed: bool = True
    error: str | None = None
    identification: object = None  # the tool identification used (to reuse it)
    status: np.ndarray | None = None
    motion_start_s: float = 0.0
    run_status: str = "completed"
    final_status: tuple | None = None  # (t, status row) after the last update

    def arrays(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in dc.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}


def _removal_of(cell, context):
    try:
        sys = cell.subsystem("removal")
    except RuntimeError:
        return None
    return sys.GetMyContextFromRoot(context).get_abstract_state(0).get_value()


def run_job(scenario: JobScenario, *, progress: Callable[[float], None] | None = None,
            meshcat_html: str | Path | None = None, chunk_s: float = 0.5,
            identification=None, identification_progress=None) -> JobResult:
    """Run a grinding job (all passes) and collect its logs, removal map and metrics.

    Interrupting it (KeyboardInterrupt) or a failure keeps what was computed:
    the result has ``completed=False`` and ``error`` says where it stopped.
    """
    meshcat = None
    if meshcat_html is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    cell, plan = MakeGrindingJob(scenario, meshcat=meshcat, identification=identification,
                                 identification_progress=identification_progress)
    target = cell.subsystem("target")
    t_end = target.timing.end_time + 0.2
    ap = scenario.approach
    if scenario.safety.enabled and ap.retract:
        t_end += ap.retract_distance / ap.retract_speed
    t0 = target.timing.start_time
    # Pass k ends at its last taught point, (k + 1) (n - 1), when the trajectory manager
    # passes it (timed along the taught TCP positions in 3-D, longer than the planar path).
    n_pass = plan.path.n_points
    pass_ends = [float(target.timing.breaks[(k + 1) * (n_pass - 1)])
                 for k in range(scenario.passes)]
    sim = Simulator(cell.diagram)
    ctx = sim.get_mutable_context()
    cell.set_initial_state(ctx)
    if cell.visualizer is not None:
        cell.visualizer.StartRecording(set_transforms_while_recording=False)
    history = []
    state = {"has_marks": False}

    def start():
        rm0 = _removal_of(cell, ctx)
        state["has_marks"] = rm0 is not None and rm0.marks is not None
        if state["has_marks"]:
            history.append(1e6 * rm0.residual_mark_height())

    def stop(t):
        if state["has_marks"] and any(abs(t - pe) < 1e-9 for pe in pass_ends):
            history.append(1e6 * _removal_of(cell, ctx).residual_mark_height())
        if progress is not None:
            progress(min(t / t_end, 1.0))

    outcome = advance_keeping_partial(sim, chunk_stops(t_end, chunk_s, pass_ends),
                                      on_start=start, on_stop=stop)
    completed, error, wall = outcome.completed, outcome.error, outcome.wall_time_s
    if cell.visualizer is not None:
        save_meshcat_recording(cell.visualizer, meshcat, meshcat_html)

    names = ["force", "force_measured", "position", "command", "estimates", "index",
             "progress", "compensation", "tcp_position", "status"]
    names = [n for n in names if cell.diagram.HasSubsystemNamed(f"log_{n}")]
    logs = {n: cell.subsystem(f"log_{n}").FindLog(ctx) for n in names}
    n = min(log.sample_times().size for log in logs.values())
    d = {k: log.data()[:, :n] for k, log in logs.items()}
    rm = _removal_of(cell, ctx)
    rm = rm.copy() if rm is not None else None
    result = JobResult(
        scenario=scenario, plan=plan, t=logs["force"].sample_times()[:n].copy(),
        force=d["force"][0].copy(), force_measured=d["force_measured"][0].copy(),
        position=d["position"][0].copy(), command=d["command"][0].copy(),
        k_e_hat=d["estimates"][0].copy(), x_e_hat=d["estimates"][1].copy(),
        index=d["index"][0].copy(), progress=d["progress"][0].copy(),
        compensation=d["compensation"].T.copy(), tcp_position=d["tcp_position"].T.copy(),
        taught_W=np.array([X.translation() for X in plan.X_WT_all]), removal_map=rm,
        residual_history_um=history, pass_end_times=pass_ends, metrics={},
        completed=completed, error=error,
        status=d["status"].T.copy() if "status" in d else None, motion_start_s=t0,
        run_status=outcome.status, final_status=final_supervisor_status(cell.diagram, ctx))
    result.metrics = job_metrics(result, wall)
    result.metrics["completed"] = completed
    if cell.identification is not None:
        from drake_grind.cell.identification import identification_report

        result.metrics.update(identification_report(cell))
    result.identification = cell.identification
    return result
