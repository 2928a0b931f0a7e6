"""Every force controller on the same scenarios and disturbances (``drake-grind compare``).

Each ``controller.kind`` (:data:`~drake_grind.config.CONTROLLER_KINDS`) runs each benchmark
scenario (:data:`COMPARE_SCENARIOS`), changed only in its controller:

- ``position-step``, ``stiffness-step``: the paper's Section 3.4 cases (1-D, Figs. 14, 15),
  the controller making its own approach, as in the paper;
- ``k_e-x10``, ``k_e-div10``: the position step on a surface ten times stiffer and ten
  times softer than the 15000 N/m every law was tuned for. The x10 step is 0.1 mm (the
  paper's 15 N force jump; the paper's 1 mm would be 150 N, past any tool's rating), and
  both approach under the supervisor (guarded, 10 mm/s): the laws' own approach hits a
  stiff surface above the 22 N limit before the step;
- ``arm-position-step``: the position step through the KR 16 arm and the wrist sensor;
- ``blade-patch``: one pass of the blade job (marks, noise, the displaced part). The fixed
  reference is ``F_d / k_nominal`` from the taught point (as ``drake-grind experiment``),
  and the force limit 40 N for every controller, so that each is measured to the end
  (a peak above 22 N would stop a real tool; the peak is in the table).

Each row (:func:`comparison_row`) holds the run's force metrics; the estimates where the
law makes them; and, for the 1-D rows, the stiffness range over which the controller's
linearised loop at rest is stable (:func:`~drake_grind.analysis.linear.stable_k_e_range`).
:func:`controller_analysis` gives each controller's linearised offset-to-force response
(Bode) on the 1-D loop, with the milling-mark frequency of the job.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Callable

import numpy as np

from drake_grind.config import CONTROLLER_KINDS, ArmScenario, JobScenario, Step

__all__ = ["COMPARE_SCENARIOS", "comparison_scenario", "comparison_row", "ComparisonTrace",
           "ControllerAnalysis", "controller_analysis", "run_comparison", "comparison_table",
           "analysis_table", "plot_comparison_force", "plot_comparison_bode"]

#: The benchmark scenarios, in table order.
COMPARE_SCENARIOS = ("position-step", "stiffness-step", "k_e-x10", "k_e-div10",
                     "arm-position-step", "blade-patch")
#: The force limit of the job rows (see the module docstring), N.
JOB_FORCE_LIMIT_N = 40.0
#: Frequencies of the Bode plots, rad/s.
BODE_OMEGA = np.geomspace(0.1, 3000.0, 400)


def comparison_scenario(name: str, kind: str):
    """The benchmark scenario ``name`` (:data:`COMPARE_SCENARIOS`) with ``controller.kind``
    ``kind``."""
    from drake_grind.scenarios import load_scenario

    if name not in COMPARE_SCENARIOS:
        raise ValueError(f"unknown comparison scenario {name!r}; known: "
                         f"{', '.join(COMPARE_SCENARIOS)}")
    if kind not in CONTROLLER_KINDS:
        raise ValueError(f"unknown controller {kind!r}; known: {', '.join(CONTROLLER_KINDS)}")
    if name.startswith("k_e-"):
        sc = load_scenario("position-step")
        factor = 10.0 if name == "k_e-x10" else 0.1
        env = sc.environment
        step = env.x_e_steps[0]
        drop = (env.x_e - step.value) * min(1.0, 1.0 / factor)  # the same 15 N jump at x10
        env.k_e *= factor
        env.x_e_steps = [Step(time=step.time, value=env.x_e - drop)]
        sc.approach.mode = "guarded"
        sc.description = (f"position step on k_e = {env.k_e:g} N/m (x{factor:g} the tuning "
                          f"value): x_e {env.x_e:g} -> {env.x_e - drop:g} m at {step.time:g} s, "
                          "guarded approach")
    else:
        sc = load_scenario(name)
    if isinstance(sc, JobScenario):
        sc.controller.x_d = sc.controller.f_d / sc.path.k_nominal
        sc.safety.force_limit = max(sc.safety.force_limit, JOB_FORCE_LIMIT_N)
    sc.controller.kind = kind
    sc.controller.adaptation.enabled = None
    sc.name = f"{name}-{kind}"
    sc.validate()
    return sc


@dc.dataclass
class ComparisonTrace:
    """What the force plot draws of a run: time (s), true force (N), the step time (s, or
    None) and, for a job, when the motion starts (s)."""

    t: np.ndarray
    force: np.ndarray
    t_step: float | None = None
    motion_start_s: float | None = None


def _kind_of(sc) -> str:
    if isinstance(sc, JobScenario):
        return "job"
    return "arm" if isinstance(sc, ArmScenario) else "line"


def comparison_row(kind: str, name: str, sc, result, stable_range=None) -> dict:
    """One row of ``compare.json`` from a run of :func:`comparison_scenario`.

    Keys: ``controller``, ``scenario``, ``status``; ``peak_force_N`` (the largest true
    force of the run); ``impact_peak_N``; ``settling_time_step_s``, ``steady_state_error_N``
    (1-D and arm); ``force_min_after_step_N`` (1-D and arm: the undershoot; near 0 the
    contact is nearly lost); ``force_error_rms_N`` (1-D and arm: over the 0.5 s before the step and
    before the end; job: along the path); ``force_fluctuation_max_N`` (job: largest
    ``|f - F_d|`` while moving) and ``force_ripple_at_marks_N`` (job: amplitude of the
    force between 0.85 and 1.1 times the mark frequency, while moving;
    :func:`~drake_grind.analysis.frequency.band_amplitude`); ``k_e_hat_final_N_per_m``,
    ``x_e_hat_final_m`` (the laws that estimate them: paper-adaptive, rls) beside
    ``k_e_true_N_per_m``, ``x_e_true_m``; ``k_e_stable_min_N_per_m``,
    ``k_e_stable_max_N_per_m`` (1-D rows; null: stable to the end of the scan, 1e2 to 1e9
    N/m).
    """
    m = result.metrics
    kind_sc = _kind_of(sc)
    force = np.asarray(result.force)
    estimates = sc.controller.estimates_environment
    row = {"controller": kind, "scenario": name, "status": m.get("status"),
           "peak_force_N": float(force.max()) if force.size else None,
           "impact_peak_N": m.get("impact_peak_N"),
           "settling_time_step_s": m.get("settling_time_step_s"),
           "force_min_after_step_N": None,
           "steady_state_error_N": m.get("steady_state_error_N"),
           "force_error_rms_N": m.get("force_error_rms_N"),
           "force_fluctuation_max_N": m.get("force_fluctuation_max_N"),
           "force_ripple_at_marks_N": None,
           "k_e_hat_final_N_per_m": None, "x_e_hat_final_m": None,
           "k_e_true_N_per_m": None, "x_e_true_m": None,
           "k_e_stable_min_N_per_m": None, "k_e_stable_max_N_per_m": None}
    if kind_sc == "job":
        from drake_grind.analysis.frequency import band_amplitude, mark_frequency

        row["k_e_true_N_per_m"] = sc.workpiece.k_e
        w_m = mark_frequency(sc.path.feed_speed, 1e-3 * sc.disturbances.mark_width_mm)
        moving = (result.t >= result.motion_start_s + 0.5) & (result.progress < 1.0 - 1e-9)
        if np.count_nonzero(moving) > 100:
            row["force_ripple_at_marks_N"] = band_amplitude(
                result.t[moving], force[moving], 0.85 * w_m, 1.1 * w_m)
        if estimates and np.any(moving):
            # at the end of the path, before the retract (where x^_e follows the tool); x^_e
            # is along the tool axis from the last taught point
            last = int(np.flatnonzero(moving)[-1])
            row["k_e_hat_final_N_per_m"] = float(result.k_e_hat[last])
            row["x_e_hat_final_m"] = float(result.x_e_hat[last])
    else:
        env = sc.environment if kind_sc == "line" else sc.surface
        steps = env.step_times()
        after = np.asarray(result.t) >= min(steps) if steps else None
        if after is not None and np.any(after):
            row["force_min_after_step_N"] = float(force[after].min())
        row["k_e_true_N_per_m"] = float(result.k_e[-1]) if result.k_e.size else None
        row["x_e_true_m"] = float(result.x_e[-1]) if result.x_e.size else None
        if estimates:
            row["k_e_hat_final_N_per_m"] = m.get("k_e_hat_final_N_per_m")
            row["x_e_hat_final_m"] = m.get("x_e_hat_final_m")
    if stable_range is not None:
        row["k_e_stable_min_N_per_m"], row["k_e_stable_max_N_per_m"] = stable_range
    return row


def _identification(name: str):
    """The tool identification the runs of an arm or job scenario share (None in 1-D)."""
    sc = comparison_scenario(name, CONTROLLER_KINDS[1])
    kind = _kind_of(sc)
    if kind == "line" or sc.compensation.mode != "identified":
        return None
    if kind == "arm":
        from drake_grind.cell.grinding_cell import MakeGrindingCell

        return MakeGrindingCell(sc, logging=False).identification
    from drake_grind.job.experiment import identify_once

    return identify_once(sc)


def _run_one(task):
    """One run (in a worker process or here): its row and its trace."""
    kind, name, identification, stability = task
    sc = comparison_scenario(name, kind)
    k = _kind_of(sc)
    stable = None
    if k == "line":
        from drake_grind.analysis.linear import stable_k_e_range
        from drake_grind.line.simulation import simulate_line

        result = simulate_line(sc)
        stable = stable_k_e_range(sc) if stability else None
        steps = sc.environment.step_times()
    elif k == "arm":
        from drake_grind.cell.grinding_cell import MakeGrindingCell
        from drake_grind.cell.simulation import simulate_cell

        result = simulate_cell(sc, cell=MakeGrindingCell(sc, identification=identification))
        steps = sc.surface.step_times()
    else:
        from drake_grind.job.run import run_job

        result = run_job(sc, identification=identification)
        steps = []
    row = comparison_row(kind, name, sc, result, stable)
    trace = ComparisonTrace(np.array(result.t), np.array(result.force),
                            min(steps) if steps else None,
                            getattr(result, "motion_start_s", None))
    return row, trace


@dc.dataclass
class ControllerAnalysis:
    """A controller's linearised 1-D loop (``position-step`` at rest before its step):
    ``poles`` (z), the offset-to-force response ``magnitude_N_per_m`` and ``phase_deg`` at
    ``omega`` (rad/s), its value at the mark frequency, the loop's crossover and phase
    margin (None: the loop gain stays below 1), and the marks' fundamental depth (m): the
    ripple the Bode predicts at the marks is their product."""

    kind: str
    poles: np.ndarray
    omega: np.ndarray
    magnitude_N_per_m: np.ndarray
    phase_deg: np.ndarray
    mark_frequency_rad_per_s: float
    at_mark_N_per_m: float
    crossover_hz: float | None
    phase_margin_deg: float | None
    mark_fundamental_m: float = float("nan")

    def row(self) -> dict:
        return {"controller": self.kind,
                "max_abs_pole": float(np.abs(self.poles).max()),
                "offset_to_force_dc_N_per_m": float(self.magnitude_N_per_m[0]),
                "offset_to_force_at_mark_N_per_m": self.at_mark_N_per_m,
                "mark_frequency_rad_per_s": self.mark_frequency_rad_per_s,
                "mark_fundamental_m": self.mark_fundamental_m,
                "predicted_ripple_at_marks_N": self.at_mark_N_per_m * self.mark_fundamental_m,
                "crossover_hz": self.crossover_hz, "phase_margin_deg": self.phase_margin_deg}


def controller_analysis(kind: str, omega=BODE_OMEGA) -> ControllerAnalysis:
    """Linearise ``kind``'s 1-D loop (the position step, before the step) and its loop gain;
    the mark frequency is the blade job's (``path.feed_speed`` over
    ``disturbances.mark_width_mm``)."""
    from drake_grind.analysis.frequency import (
        loop_margins,
        mark_frequency,
        mark_fundamental,
        offset_to_force_response,
    )
    from drake_grind.analysis.linear import linearize_line_loop, loop_poles

    sc = comparison_scenario("position-step", kind)
    job = comparison_scenario("blade-patch", kind)
    d = job.disturbances
    w_m = mark_frequency(job.path.feed_speed, 1e-3 * d.mark_width_mm)
    depth = mark_fundamental(1e-6 * d.mark_height_um, 1e-3 * d.mark_width_mm)
    lin = linearize_line_loop(sc)
    omega = np.asarray(omega, dtype=float)
    mag, phase = offset_to_force_response(lin, omega)
    at_mark = float(offset_to_force_response(lin, [w_m])[0][0])
    margins = loop_margins(sc)
    return ControllerAnalysis(kind, loop_poles(lin), omega, mag, phase, w_m, at_mark,
                              margins["crossover_hz"], margins["phase_margin_deg"], depth)


def _task(task):
    """A task of :func:`run_comparison`; a run that raises becomes a row that says so (the
    other runs go on)."""
    if task[0] == "analysis":
        return controller_analysis(task[1])
    try:
        return _run_one(task[1:])
    except (ValueError, RuntimeError) as e:
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        return {"controller": task[1], "scenario": task[2], "status": f"failed: {msg}"}, None


def run_comparison(controllers=CONTROLLER_KINDS, scenarios=COMPARE_SCENARIOS, *,
                   jobs: int | None = None, stability: bool = True,
                   progress: Callable[[str, float], None] | None = None) -> dict:
    """Run every controller on every scenario, and analyse each controller's loop.

    ``jobs`` processes (:func:`drake_grind.parallel.run_tasks`; None or 0: every core); the
    rows equal a serial run's. The tool is identified once per arm or job scenario and
    shared. ``stability``: the 1-D rows' stable k_e range (a scan of linearisations, about
    a second a row). ``progress(label, fraction)`` is called as each run ends.

    Returns
    -------
    dict
        ``rows`` (:func:`comparison_row`, controllers x scenarios, in order; a run that
        did not finish is missing), ``analysis`` (kind -> :class:`ControllerAnalysis`),
        ``traces`` ((kind, scenario) -> :class:`ComparisonTrace`), ``interrupted``.
    """
    from drake_grind.parallel import run_tasks

    controllers, scenarios = list(controllers), list(scenarios)
    for k in controllers:
        if k not in CONTROLLER_KINDS:
            raise ValueError(f"--controllers: unknown controller {k!r}; known: "
                             f"{', '.join(CONTROLLER_KINDS)}")
    for s in scenarios:
        if s not in COMPARE_SCENARIOS:
            raise ValueError(f"--scenarios: unknown scenario {s!r}; known: "
                             f"{', '.join(COMPARE_SCENARIOS)}")
    ident = {s: _identification(s) for s in scenarios}
    tasks = [("analysis", k) for k in controllers]
    tasks += [("run", k, s, ident[s], stability) for k in controllers for s in scenarios]
    labels = [f"analysis {t[1]}" if t[0] == "analysis" else f"{t[1]} on {t[2]}" for t in tasks]

    def done(i, _):
        if progress is not None:
            progress(labels[i], 1.0)

    def interrupted(res) -> bool:
        return isinstance(res, tuple) and str(res[0]["status"]).startswith("interrupted")

    results, was_interrupted = run_tasks(_task, tasks, jobs=jobs, on_done=done,
                                         interrupted_by=interrupted)
    out = {"rows": [], "analysis": {}, "traces": {}, "interrupted": was_interrupted}
    for t, res in zip(tasks, results, strict=True):
        if res is None:
            continue
        if t[0] == "analysis":
            out["analysis"][t[1]] = res
        else:
            row, trace = res
            out["rows"].append(row)
            if trace is not None:
                out["traces"][(t[1], t[2])] = trace
    return out


def _fmt(v, spec):
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) \
        else format(v, spec)


def comparison_table(rows: list[dict]) -> str:
    """The rows as a Markdown table (x_e in mm; ``-``: not applicable or not settled)."""
    head = ("| controller | scenario | status | impact (N) | peak (N) | min after step (N) | "
            "settling after step (s) | e_ss (N) | RMS error (N) | max fluctuation (N) | "
            "ripple at the marks (N) | k^_e (N/m) | x^_e (mm) | true k_e (N/m), x_e (mm) | "
            "stable k_e up to (N/m) |")
    lines = [head, "|" + "---|" * 15]
    for r in rows:
        x_true = r.get("x_e_true_m")
        true = (f"{_fmt(r.get('k_e_true_N_per_m'), '.4g')}, "
                f"{_fmt(None if x_true is None else 1e3 * x_true, '.4g')}")
        x_hat = r.get("x_e_hat_final_m")
        status = ": ".join(str(r.get("status")).split(": ")[:2])  # without the reading
        lines.append(
            f"| {r['controller']} | {r['scenario']} | {status} | "
            f"{_fmt(r.get('impact_peak_N'), '.3g')} | "
            f"{_fmt(r.get('peak_force_N'), '.3g')} | "
            f"{_fmt(r.get('force_min_after_step_N'), '.3g')} | "
            f"{_fmt(r.get('settling_time_step_s'), '.3f')}"
            f" | {_fmt(r.get('steady_state_error_N'), '.2g')} | "
            f"{_fmt(r.get('force_error_rms_N'), '.2g')} | "
            f"{_fmt(r.get('force_fluctuation_max_N'), '.3g')} | "
            f"{_fmt(r.get('force_ripple_at_marks_N'), '.2g')} | "
            f"{_fmt(r.get('k_e_hat_final_N_per_m'), '.5g')} | "
            f"{_fmt(None if x_hat is None else 1e3 * x_hat, '.5g')} | {true} | "
            f"{_fmt(r.get('k_e_stable_max_N_per_m'), '.3g')} |")
    return "\n".join(lines)


def analysis_table(analysis_rows: list[dict]) -> str:
    """Each controller's linearised loop (:meth:`ControllerAnalysis.row`) as a Markdown
    table, with the mark frequency and the ripple the Bode predicts there."""
    head = ("| controller | max abs pole | offset to force at DC (N/m) | at the marks (N/m) | "
            "predicted ripple at the marks (N) | crossover (Hz) | phase margin (deg) |")
    lines = [head, "|" + "---|" * 7]
    for a in analysis_rows:
        lines.append(f"| {a['controller']} | {_fmt(a.get('max_abs_pole'), '.6f')} | "
                     f"{_fmt(a.get('offset_to_force_dc_N_per_m'), '.3g')} | "
                     f"{_fmt(a.get('offset_to_force_at_mark_N_per_m'), '.4g')} | "
                     f"{_fmt(a.get('predicted_ripple_at_marks_N'), '.3g')} | "
                     f"{_fmt(a.get('crossover_hz'), '.3g')} | "
                     f"{_fmt(a.get('phase_margin_deg'), '.3g')} |")
    if analysis_rows:
        a = analysis_rows[0]
        lines.append("")
        lines.append(f"milling marks at {a['mark_frequency_rad_per_s']:.0f} rad/s (2 pi feed "
                     f"speed / mark pitch of blade-patch); their profile's fundamental is "
                     f"{1e6 * a['mark_fundamental_m']:.1f} um: predicted ripple = |F/D| at the "
                     "marks x that (the 1-D loop; through the arm it is slower still)")
    return "\n".join(lines)


def plot_comparison_force(traces: dict, scenarios=None, *, window=(-0.1, 0.8)):
    """The true force of every controller through each scenario's step (1-D and arm: from
    ``window[0]`` to ``window[1]`` s around the step) or along the job (one second from the
    middle of the motion)."""
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(s for _, s in traces)) if scenarios is None else list(scenarios)
    kinds = list(dict.fromkeys(k for k, _ in traces))
    ncol = 2
    nrow = math.ceil(len(names) / ncol)
    fig = Figure(figsize=(12, 3.0 * nrow), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    for ax, name in zip(axes, names, strict=False):
        for i, kind in enumerate(kinds):
            tr = traces.get((kind, name))
            if tr is None or not tr.t.size:
                continue
            if tr.t_step is not None:
                t0, t1 = tr.t_step + window[0], tr.t_step + window[1]
            else:
                mid = 0.5 * ((tr.motion_start_s or 0.0) + tr.t[-1])
                t0, t1 = mid - 0.5, mid + 0.5
            sel = (tr.t >= t0) & (tr.t <= t1)
            ax.plot(tr.t[sel], tr.force[sel], color=f"C{i}", lw=1.0, label=kind)
        ax.set_title(name)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("true normal force (N)")
        ax.grid(True, alpha=0.3)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    axes[0].legend(fontsize=8)
    return fig


def plot_comparison_bode(analysis: dict):
    """Offset-to-force magnitude (N/m) and phase (deg) of each controller's linearised 1-D
    loop, with the blade job's milling-mark frequency."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    w_m = None
    for i, (kind, a) in enumerate(analysis.items()):
        ax_m.loglog(a.omega, a.magnitude_N_per_m, color=f"C{i}", label=kind)
        ax_p.semilogx(a.omega, a.phase_deg, color=f"C{i}")
        w_m = a.mark_frequency_rad_per_s
    if w_m is not None:
        for ax in (ax_m, ax_p):
            ax.axvline(w_m, color="k", ls="--", lw=0.9)
        ax_m.annotate(f"milling marks\n{w_m:.0f} rad/s", (w_m, ax_m.get_ylim()[0]),
                      xytext=(4, 8), textcoords="offset points", fontsize=8)
    ax_m.set_ylabel("|force / surface offset| (N/m)")
    ax_m.set_title("Surface offset to contact force, 1-D loop linearised at rest "
                   "(k_e = 15000 N/m)")
    ax_m.legend(fontsize=8)
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_xlabel("angular frequency (rad/s)")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    return fig

