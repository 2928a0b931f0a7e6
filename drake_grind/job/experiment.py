"""The paper's constant-force experiment (Section 5): adaptive vs fixed impedance at
4, 8, 12 and 16 N, beside the paper's figures.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

import numpy as np

from drake_grind.config import JobScenario
from drake_grind.job.run import run_job

__all__ = ["PAPER_EXPERIMENT", "PAPER_EFFICIENCY_CM2_PER_S", "run_experiment", "experiment_table"]


#: The paper's Section 5 results: target force (N) -> max |fluctuation| (N) and percent.
PAPER_EXPERIMENT = {4.0: (1.5, 37.5), 8.0: (1.5, 18.8), 12.0: (2.2, 18.3), 16.0: (2.7, 16.9)}
#: The force limit of the fixed-impedance baseline (its start-up passes the tool's 22 N).
FIXED_FORCE_LIMIT_N = 40.0
#: The paper's grinding efficiency, cm^2/s (600 cm^2 in 11.2 min, 20 passes).
PAPER_EFFICIENCY_CM2_PER_S = 0.89


def run_experiment(scenario: JobScenario, forces=(4.0, 8.0, 12.0, 16.0), *,
                   progress: Callable[[str, float], None] | None = None) -> list[dict]:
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
    rows = []
    identification = None
    for f_d in forces:
        row = {"f_d_N": float(f_d)}
        paper = PAPER_EXPERIMENT.get(float(f_d))
        row["paper_fluctuation_max_N"] = paper[0] if paper else None
        row["paper_fluctuation_pct"] = paper[1] if paper else None
        row["paper_efficiency_cm2_per_s"] = PAPER_EFFICIENCY_CM2_PER_S  # 20 passes, at 16 N
        for label, adaptive in (("adaptive", True), ("fixed", False)):
            sc = copy.deepcopy(scenario)
            sc.controller.f_d = float(f_d)
            sc.controller.adaptation.enabled = adaptive
            sc.controller.x_d = float(f_d) / sc.path.k_nominal
            if not adaptive:
                # Until the first taught point is passed the fixed reference is ~1 mm too
                # deep on the displaced part: the force passes the tool's rating and the
                # supervisor would stop the run. The limit is raised for this baseline
                # (as on a test bench), and how far it went is reported.
                sc.safety.force_limit = max(sc.safety.force_limit, FIXED_FORCE_LIMIT_N)
            cb = None if progress is None else (lambda x, lab=f"{f_d:g} N {label}":
                                                progress(lab, x))
            r = run_job(sc, progress=cb, identification=identification)
            if identification is None:
                identification = r.identification
            m = r.metrics
            for key in ("force_fluctuation_max_N", "force_fluctuation_pct", "force_error_rms_N",
                        "efficiency_cm2_per_s", "efficiency_20_passes_cm2_per_s",
                        "passes_completed", "grinding_time_s", "residual_mark_height_um",
                        "completed", "status", "impact_peak_N"):
                row[f"{label}_{key}"] = m.get(key)
            row[f"{label}_peak_force_N"] = float(np.max(r.force)) if r.t.size else None
            row[f"{label}_above_rating"] = bool(row[f"{label}_peak_force_N"] is not None and
                                                row[f"{label}_peak_force_N"] >
                                                scenario.safety.force_limit)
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
