"""Running a grinding job pass by pass; the result keeps what was computed if it stops.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_grind.cell.replay import draw_replay_overlay, save_replay
from drake_grind.config import JobScenario
from drake_grind.job.grinding_job import MakeGrindingJob, job_log_signals
from drake_grind.job.metrics import job_metrics
from drake_grind.job.planning import JobPlan
from drake_grind.running import (
    advance_keeping_partial,
    chunk_stops,
    final_supervisor_status,
)
from drake_grind.signal_spool import SignalSpool

__all__ = ["JobResult", "run_job", "run_jobs"]


@dc.dataclass
class JobResult:
    """A grinding job's logs (SI), its removal map and history, and its metrics.

    Attributes
    ----------
    t, force, force_measured, position, command : ndarray (N,)
        Time (s), true and compensated normal force (N), tool-axis position and
        command relative to the nominal path (m).
    index, progress : ndarray (N,)
        Current segment of the taught path and the fraction of path travelled (the
        trajectory manager's clock at each sample time).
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
    t_detail : ndarray (M,)
        Sample times of the sensor chain's detail (``log.detail_period``), s.
    detail : dict of ndarray
        The detail signals (``JOB_DETAIL_SIGNALS``; empty with ``log.detail_period: null``):
        ``wrench_raw`` and ``wrench_compensated`` (M, 6) ``[F; tau]`` in the sensor frame,
        ``saturated`` (M,), ``sensor_abc`` (M, 3) rad, ``contact_force_S`` (M, 3) N,
        ``reference`` (M,) m, ``limited_cycles`` (M,), ``force_filtered`` (M,) N.

    The signals are read-only arrays mapped from the files the run spooled them to as it
    went (:class:`~drake_grind.signal_spool.SignalSpool`), so a long job's memory does not
    grow with its passes.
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
    t_detail: np.ndarray | None = None
    detail: dict = dc.field(default_factory=dict)
    timing: object = None  # the timed path (systems.trajectory_manager.PathTiming)
    spool: object = dc.field(default=None, repr=False)  # holds the files of the signals

    def arrays(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in dc.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}


def _removal_of(cell, context):
    try:
        sys = cell.subsystem("removal")
    except RuntimeError:
        return None
    return sys.removal_map(sys.GetMyContextFromRoot(context))


def run_job(scenario: JobScenario, *, progress: Callable[[float], None] | None = None,
            meshcat_html: str | Path | None = None, chunk_s: float = 0.5,
            identification=None, identification_progress=None,
            signals_dir: str | Path | None = None, controller=None,
            engine: str = "arm") -> JobResult:
    """Run a grinding job (all passes) and collect its logs, removal map and metrics.

    Interrupting it (KeyboardInterrupt) or a failure keeps what was computed:
    the result has ``completed=False`` and ``error`` says where it stopped. Every
    ``chunk_s`` of simulated time the loggers are emptied into files (in ``signals_dir``,
    default a temporary folder): the run's memory stays flat in its length. ``controller``
    replaces the scenario's own (:func:`MakeGrindingJob`). ``engine`` is
    :func:`MakeGrindingJob`'s: ``"arm"`` (the reference) or ``"reduced"`` (the TCP exactly
    on its commanded path, no arm dynamics: for many passes and job sweeps; its metrics
    say ``engine``).
    """
    meshcat = None
    if meshcat_html is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    cell, plan = MakeGrindingJob(scenario, controller, meshcat=meshcat,
                                 identification=identification,
                                 identification_progress=identification_progress,
                                 engine=engine)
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
    main, detail = job_log_signals(scenario)
    detail_names = list(detail)
    groups = {"t": {n: cell.subsystem(f"log_{n}") for n in main}}
    if detail:
        groups["t_detail"] = {n: cell.subsystem(f"log_{n}") for n in detail}
    timing = target.timing
    spool = SignalSpool(groups, signals_dir,
                        derived={"index": ("t", timing.index_at),
                                 "progress": ("t", timing.progress_at)})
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
        spool.drain(ctx)
        if state["has_marks"] and any(abs(t - pe) < 1e-9 for pe in pass_ends):
            history.append(1e6 * _removal_of(cell, ctx).residual_mark_height())
        if progress is not None:
            progress(min(t / t_end, 1.0))

    outcome = advance_keeping_partial(sim, chunk_stops(t_end, chunk_s, pass_ends),
                                      on_start=start, on_stop=stop)
    completed, error, wall = outcome.completed, outcome.error, outcome.wall_time_s

    spool.drain(ctx)  # what the last (perhaps interrupted) chunk logged
    a = spool.arrays()
    rm = _removal_of(cell, ctx)
    rm = rm.copy() if rm is not None else None
    result = JobResult(
        scenario=scenario, plan=plan, t=a["t"], force=a["force"],
        force_measured=a["force_measured"], position=a["position"], command=a["command"],
        k_e_hat=a["estimates"][:, 0], x_e_hat=a["estimates"][:, 1], index=a["index"],
        progress=a["progress"], compensation=a["compensation"],
        tcp_position=a["tcp_position"],
        taught_W=np.array([X.translation() for X in plan.X_WT_all]), removal_map=rm,
        residual_history_um=history, pass_end_times=pass_ends, metrics={},
        completed=completed, error=error, status=a.get("status"), motion_start_s=t0,
        run_status=outcome.status, final_status=final_supervisor_status(cell.diagram, ctx),
        t_detail=a.get("t_detail"), detail={n: a[n] for n in detail_names}, timing=timing,
        spool=spool)
    result.metrics = job_metrics(result, wall)
    result.metrics["completed"] = completed
    result.metrics["engine"] = engine
    if cell.identification is not None:
        from drake_grind.cell.identification import identification_report

        result.metrics.update(identification_report(cell))
    result.identification = cell.identification
    if cell.visualizer is not None:
        save_replay(cell.visualizer, meshcat, meshcat_html, overlay=lambda mc: (
            draw_replay_overlay(mc, t=result.t, force=result.force, position=result.position,
                                pose_at=timing.pose, f_d=scenario.controller.f_d,
                                path_poses=plan.X_WT_all)))
    return result


def _in_memory(result: JobResult) -> JobResult:
    """The result with its signals copied out of the spool's files (to send it to another
    process, or to keep it after the files are gone)."""
    def load(v):
        return np.array(v) if isinstance(v, np.ndarray) else v

    fields = {f.name: load(getattr(result, f.name)) for f in dc.fields(result)
              if f.name not in ("detail", "spool")}
    return JobResult(**fields, detail={k: load(v) for k, v in result.detail.items()},
                     spool=None)


def _run_job_task(task, progress=None) -> JobResult:
    scenario, identification, engine = task
    return _in_memory(run_job(scenario, identification=identification, progress=progress,
                              engine=engine))


def run_jobs(scenarios, *, jobs: int | None = None, identification=None,
             progress: Callable[[int, float], None] | None = None,
             engine: str = "arm") -> list[JobResult]:
    """Run independent jobs, in up to ``jobs`` processes (:func:`drake_grind.parallel.run_tasks`).

    Parameters
    ----------
    scenarios : sequence of JobScenario
        One job each; each is seeded by its own scenario, so the results equal a serial
        run's.
    jobs : int, optional
        Processes (None or 0: every core; 1: one after the other, here).
    identification : IdentificationResult, optional
        The tool identification every run uses; by default, when a scenario identifies
        its tool (``compensation.mode: identified``), it is identified once, from the
        first such scenario, and shared.
    progress : callable, optional
        ``progress(i, fraction)`` as job ``i`` goes (relayed from its worker; e.g.
        ``ProgressBar.part``).
    engine : {"arm", "reduced"}
        :func:`run_job`'s, for every job.

    Returns
    -------
    list of JobResult
        In the order of ``scenarios``, signals in memory (no spool files); None for a job
        a Ctrl-C kept from finishing.
    """
    from drake_grind.job.experiment import identify_once
    from drake_grind.parallel import run_tasks

    scenarios = list(scenarios)
    if identification is None:
        first = next((s for s in scenarios if s.compensation.mode == "identified"), None)
        identification = identify_once(first) if first is not None else None
    results, _ = run_tasks(_run_job_task, [(s, identification, engine) for s in scenarios],
                           jobs=jobs, on_progress=progress,
                           interrupted_by=lambda r: not r.completed and
                           str(r.run_status).startswith("interrupted"))
    return results
