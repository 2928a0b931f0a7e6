"""The paper's constant-force experiment (Section 5): adaptive vs fixed impedance at
4, 8, 12 and 16 N, beside the paper's figures.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from functools import partial

import numpy as np

from drake_grind.config import JobScenario
from drake_grind.job.run import run_job

__all__ = ["PAPER_EXPERIMENT", "PAPER_EFFICIENCY_CM2_PER_S", "experiment_scenario",
           "identify_once", "run_experiment", "experiment_table"]


#: The paper's Section 5 results: target force (N) -> max |fluctuation| (N) and percent.
PAPER_EXPERIMENT = {4.0: (1.5, 37.5), 8.0: (1.5, 18.8), 12.0: (2.2, 18.3), 16.0: (2.7, 16.9)}
#: The force limit of the fixed-impedance baseline (its start-up passes the tool's 22 N).
FIXED_FORCE_LIMIT_N = 40.0
#: The paper's grinding efficiency, cm^2/s (600 cm^2 in 11.2 min, 20 passes).
PAPER_EFFICIENCY_CM2_PER_S = 0.89


#: The metrics of each run kept in the experiment's rows (prefixed ``adaptive_``/``fixed_``).
_ROW_KEYS = ("force_fluctuation_max_N", "force_fluctuation_pct", "force_error_rms_N",
             "efficiency_cm2_per_s", "efficiency_20_passes_cm2_per_s", "passes_completed",
             "grinding_time_s", "residual_mark_height_um", "completed", "status",
             "impact_peak_N")


def experiment_scenario(scenario: JobScenario, f_d: float, adaptive: bool) -> JobScenario:
    """The job of one experiment run: ``f_d`` with the adaptive or the fixed impedance."""
    sc = copy.deepcopy(scenario)
    sc.controller.f_d = float(f_d)
    sc.controller.kind = "paper-adaptive" if adaptive else "fixed"
    sc.controller.adaptation.enabled = None  # the kind selects the law
    sc.controller.x_d = float(f_d) / sc.path.k_nominal
    if not adaptive:
        # Until the first taught point is passed the fixed reference is ~1 mm too deep on
        # the displaced part: the force passes the tool's rating and the supervisor would
        # stop the run. The limit is raised for this baseline (as on a test bench), and
        # how far it went is reported.
        sc.safety.force_limit = max(sc.safety.force_limit, FIXED_FORCE_LIMIT_N)
    return sc


def _experiment_run(task, progress=None) -> dict:
    """One run of the experiment (in a worker process or here): its row's metrics."""
    sc, identification, callback = task
    r = run_job(sc, progress=progress or callback, identification=identification)
    m = {key: r.metrics.get(key) for key in _ROW_KEYS}
    m["peak_force_N"] = float(np.max(r.force)) if r.t.size else None
    return m


def _was_interrupted(m: dict) -> bool:
    return str(m.get("status", "")).startswith("interrupted")


def identify_once(scenario: JobScenario):
    """The tool identification the job's runs share (None unless ``compensation.mode`` is
    ``identified``): identified once, from the scenario's start pose, and passed to every
    run so that serial and parallel runs use the same one."""
    if scenario.compensation.mode != "identified":
        return None
    from drake_grind.job.grinding_job import MakeGrindingJob

    cell, _ = MakeGrindingJob(scenario, logging=False)
    return cell.identification


def run_experiment(scenario: JobScenario, forces=(4.0, 8.0, 12.0, 16.0), *,
                   progress: Callable[[str, float], None] | None = None,
                   jobs: int | None = 1) -> list[dict]:
    """The constant-force experiment: each force with the adaptive and the fixed impedance.

    The same disturbances (part offset and tilt, sensor noise and seed, marks)
    for every run; the fixed-impedance controller uses the reference
    ``x_d = F_d / k_nominal`` along the tool axis from the taught point, plus
    the trajectory manager's compensation of the next point. (That reference is
    not zero-error even on the nominal part: the wheel is tilted by theta_min,
    so its rim reaches deeper than the TCP; the compensation learns this with
    the part's offset. Nothing is learnt before the first taught point is
    passed, so the fixed controller's maximum fluctuation is its start-up.)
    The tool is identified once and reused.

    ``jobs`` runs that many in parallel processes (:func:`drake_grind.parallel.run_tasks`;
    None or 0: every core); the rows are the same as a serial run's. ``progress(label,
    fraction)`` follows each run (in parallel, relayed from its worker, from a thread of
    this process). A Ctrl-C keeps the rows of the runs that finished (a run cut short is in
    its row with its status).

    Returns
    -------
    list of dict
        One row per force: the paper's figures (``paper_*``) and both controllers'
        metrics (``adaptive_*``, ``fixed_*``). The efficiency of the passes run
        (``*_efficiency_cm2_per_s``, with ``*_passes_completed`` and
        ``*_grinding_time_s``) and the same measure for the paper's 20 passes of the
        path (``*_efficiency_20_passes_cm2_per_s``), which compares with
        ``paper_efficiency_cm2_per_s``.
    """
    from drake_grind.parallel import resolve_jobs, run_tasks

    identification = identify_once(scenario)
    runs = [(float(f_d), label, adaptive) for f_d in forces
            for label, adaptive in (("adaptive", True), ("fixed", False))]
    labels = [f"{f_d:g} N {label}" for f_d, label, _ in runs]
    serial = resolve_jobs(jobs) == 1 or len(runs) == 1
    tasks = []
    for (f_d, _, adaptive), lab in zip(runs, labels, strict=True):
        cb = (partial(progress, lab) if serial and progress is not None else None)
        tasks.append((experiment_scenario(scenario, f_d, adaptive), identification, cb))

    def done(i, _):
        if not serial and progress is not None:
            progress(labels[i], 1.0)

    relay = (None if serial or progress is None
             else (lambda i, fraction: progress(labels[i], fraction)))
    results, _ = run_tasks(_experiment_run, tasks, jobs=1 if serial else jobs, on_done=done,
                           interrupted_by=_was_interrupted, on_progress=relay)
    rows = []
    for f_d in forces:
        row = {"f_d_N": float(f_d)}
        paper = PAPER_EXPERIMENT.get(float(f_d))
        row["paper_fluctuation_max_N"] = paper[0] if paper else None
        row["paper_fluctuation_pct"] = paper[1] if paper else None
        row["paper_efficiency_cm2_per_s"] = PAPER_EFFICIENCY_CM2_PER_S  # 20 passes, at 16 N
        for (f, label, _), m in zip(runs, results, strict=True):
            if f != float(f_d):
                continue
            m = m or {"status": "not run (interrupted)"}
            for key in _ROW_KEYS:
                row[f"{label}_{key}"] = m.get(key)
            peak = m.get("peak_force_N")
            row[f"{label}_peak_force_N"] = peak
            row[f"{label}_above_rating"] = bool(peak is not None and
                                                peak > scenario.safety.force_limit)
        rows.append(row)
    return rows


def experiment_table(rows: list[dict]) -> str:
    """The experiment's rows (:func:`run_experiment`) as a text table beside the paper's.

    Columns: ``F_d``; the paper's max fluctuation (N, %); the adaptive and the fixed
    impedance's max fluctuation (N, % of F_d) and RMS error (N); the adaptive run's
    residual mark height (um); its efficiency for the paper's 20 passes of the path
    (cm^2/s, :func:`~drake_grind.job.metrics.job_metrics`'s
    ``efficiency_20_passes_cm2_per_s``) beside the paper's 0.89 for its 20 passes. A
    missing value prints ``n/a``.
    """
    head = (f"{'F_d':>5s} | {'paper max':>9s} {'paper %':>7s} | {'adaptive max':>12s} "
            f"{'%':>6s} {'RMS':>6s} | {'fixed max':>9s} {'%':>6s} {'RMS':>6s} | "
            f"{'marks um':>8s} | {'eff. 20 passes':>14s} {'paper':>5s}")
    lines = [head, "-" * len(head)]
    for r in rows:
        def g(k, fmt="{:.2f}", r=r):
            v = r.get(k)
            return "n/a" if v is None else fmt.format(v)

        lines.append(
            f"{r['f_d_N']:5.0f} | {g('paper_fluctuation_max_N'):>9s} "
            f"{g('paper_fluctuation_pct', '{:.1f}'):>7s} | "
            f"{g('adaptive_force_fluctuation_max_N'):>12s} "
            f"{g('adaptive_force_fluctuation_pct', '{:.1f}'):>6s} "
            f"{g('adaptive_force_error_rms_N'):>6s} | {g('fixed_force_fluctuation_max_N'):>9s} "
            f"{g('fixed_force_fluctuation_pct', '{:.1f}'):>6s} "
            f"{g('fixed_force_error_rms_N'):>6s} | "
            f"{g('adaptive_residual_mark_height_um'):>8s} | "
            f"{g('adaptive_efficiency_20_passes_cm2_per_s'):>14s} "
            f"{g('paper_efficiency_cm2_per_s'):>5s}")
    lines.append("eff. 20 passes = patch area covered / grinding time of 20 passes of the path; "
                 f"paper efficiency: {PAPER_EFFICIENCY_CM2_PER_S} cm2/s (600 cm2, 20 passes, "
                 "11.2 min)")
    lines.append("fluctuation = max |f - F_d| while moving along the path")
    return "\n".join(lines)
