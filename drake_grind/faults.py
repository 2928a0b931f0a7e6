"""The fault campaign: each fault class alone, with the safety supervisor on and off.

:func:`run_fault_campaign` takes a scenario (1-D, arm or job), removes its own steps
and faults, injects one fault class at a time at ``t_fault`` and runs it twice (with
and without the supervisor); :func:`fault_row` reads each run into one row of
``faults.json``: the true force's peak and time above the limit, NaN, the outcome, the
recovery time, and for a stiffness step the force that physics alone allows.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import math
from collections.abc import Callable

import numpy as np

from drake_grind.config import ArmScenario, FaultConfig, JobScenario, LineScenario, SafetyConfig
from drake_grind.metrics import first_contact_index, settling_time

__all__ = ["FAULT_CLASSES", "FaultTrace", "fault_scenario", "default_fault_time", "fault_row",
           "run_fault_campaign", "fault_table", "plot_fault_campaign"]

#: A noise fault lasts the whole run (its end is past any run's).
NOISE_DURATION_S = 1.0e4

#: The campaign's fault classes: name -> the fault (its ``start`` is set by the campaign).
FAULT_CLASSES: dict[str, dict] = {
    "spike": dict(kind="spike", duration=0.005, force_N=1000.0),
    "small_spike": dict(kind="spike", duration=0.003, force_N=4.0),  # below the limit
    "dropout": dict(kind="dropout", duration=0.3),
    "stale": dict(kind="stale", duration=0.3),
    "saturation": dict(kind="saturation", duration=0.3),  # range: 0.6 F_d
    "bias_drift": dict(kind="bias_drift", duration=0.5, rate_N_per_s=10.0),
    "contact_loss": dict(kind="contact_loss", duration=0.3, distance=0.002, speed=0.01),
    "stiffness_step": dict(kind="stiffness_step", duration=0.0, factor=1000.0),
    "estimator_gains": dict(kind="estimator", start=0.0, duration=0.0, factor=1.0e5),
    "estimator_k_e_hat0": dict(kind="estimator", start=0.0, duration=0.0, factor=1.0,
                               k_e_hat0=1.0),
    # the second round: noise through the approach, the surface going and coming back
    # towards the tool, a dead (zero) and a NaN channel, one-sample glitches both ways
    "noise": dict(kind="noise", start=0.0, duration=NOISE_DURATION_S, force_N=0.5),
    "surface_return": dict(kind="contact_loss", duration=0.7, distance=0.04, speed=0.0),
    "zeros": dict(kind="zeros", duration=0.3),
    "nan_sample": dict(kind="nan", duration=0.001),  # one sample at 1 kHz
    "nan": dict(kind="nan", duration=0.3),
    "glitch_up": dict(kind="spike", duration=0.001, force_N=1000.0),
    "glitch_down": dict(kind="spike", duration=0.001, force_N=-1000.0),
}


def _kind(scenario) -> str:
    if isinstance(scenario, JobScenario):
        return "job"
    if isinstance(scenario, ArmScenario):
        return "arm"
    if isinstance(scenario, LineScenario):
        return "line"
    raise ValueError(f"not a scenario: {type(scenario).__name__}")


def default_fault_time(scenario) -> float:
    """When the campaign injects its faults, s: once contact has settled (1-D 1.0 s, the
    arm 2.0 s, after its two-stage guarded approach has handed over at about 1.76 s, a
    job 1.0 s into the motion)."""
    kind = _kind(scenario)
    if kind == "job":
        from drake_grind.job.grinding_job import motion_start_time

        return motion_start_time(scenario) + 1.0
    return 1.0 if kind == "line" else 2.0


def fault_scenario(scenario, name: str, *, supervisor: bool, t_fault: float,
                   settle_s: float = 1.5):
    """The scenario with fault class ``name`` alone (its own steps and faults removed),
    the supervisor on or off (off: the controller makes its own approach), and long
    enough to see the recovery (``settle_s`` after the fault ends, for 1-D and arm
    scenarios)."""
    if name not in FAULT_CLASSES:
        raise ValueError(f"unknown fault class {name!r}; known: {', '.join(FAULT_CLASSES)}")
    sc = copy.deepcopy(scenario)
    spec = dict(FAULT_CLASSES[name])
    spec.setdefault("start", t_fault)
    if spec["kind"] == "saturation":
        spec.setdefault("range_N", 0.6 * scenario.controller.f_d)
    fault = FaultConfig(**spec)
    sc.faults = [fault]
    sc.name = f"{scenario.name}-{name}-{'on' if supervisor else 'off'}"
    sc.safety.enabled = supervisor
    if not supervisor:
        sc.approach.mode = "controller"  # nobody else moves the tool
    kind = _kind(sc)
    env = sc.environment if kind == "line" else sc.surface if kind == "arm" else None
    if env is not None and (env.k_e_steps or env.x_e_steps):
        # the scenario's own steps go, and with them any widening of the spike filter
        # they needed (the paper's 1 mm surface step is a 15 N jump in one sample)
        env.k_e_steps, env.x_e_steps = [], []
        sc.safety.spike_step = min(sc.safety.spike_step, SafetyConfig().spike_step)
    if kind != "job":
        end = (fault.effect_end if math.isfinite(fault.end) and fault.kind != "noise"
               else fault.start)
        sc.duration = max(sc.duration, max(end, t_fault) + settle_s)
    sc.validate()
    return sc


def _run(sc, identification=None):
    kind = _kind(sc)
    if kind == "line":
        from drake_grind.line.simulation import simulate_line

        return simulate_line(sc), None
    if kind == "arm":
        from drake_grind.cell.grinding_cell import MakeGrindingCell
        from drake_grind.cell.simulation import simulate_cell

        cell = MakeGrindingCell(sc, identification=identification)
        return simulate_cell(sc, cell=cell), cell.identification
    from drake_grind.job.run import run_job

    r = run_job(sc, identification=identification)
    return r, r.identification


def _stiffness(sc) -> float:
    kind = _kind(sc)
    return (sc.environment.k_e if kind == "line" else
            sc.surface.k_e if kind == "arm" else sc.workpiece.k_e)


def fault_row(name: str, sc, result) -> dict:
    """One row of the campaign table from a run of :func:`fault_scenario`.

    Keys: ``fault``, ``supervisor``, ``peak_true_force_N`` (from the fault's start on),
    ``time_above_limit_s`` (true force above ``safety.force_limit``), ``nan`` (any
    non-finite logged force or position), ``outcome`` (the run's status), ``reason``
    (what follows ``stopped: `` or ``incomplete: `` in it; empty for a completed run),
    ``recovery_time_s`` (from the fault's end (a contact loss: the surface back in
    place), or for an estimator fault from first
    contact, until the true force stays within ``settle_band`` of F_d; None if it does
    not, or the run stopped or failed), ``force_limit_N``,
    and for a stiffness step ``bound_N``: what physics allows whatever the controller
    does, the factor times the force at the step (a step in contact).
    """
    fault = sc.faults[0]
    f_d = sc.controller.f_d
    limit = sc.safety.force_limit
    t, force = np.asarray(result.t), np.asarray(result.force)
    position = np.asarray(result.position)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    after = t >= fault.start
    finite = np.isfinite(force) & np.isfinite(position)
    status = result.metrics.get("status") or ("completed" if result.completed else
                                              (result.error or "incomplete"))
    row = {
        "fault": name, "supervisor": bool(sc.safety.enabled),
        "peak_true_force_N": float(np.nanmax(force[after])) if after.any() else None,
        "time_above_limit_s": float(np.count_nonzero(force[after] > limit) * dt),
        "nan": bool(not finite.all()),
        "outcome": status,
        "reason": status.split(": ", 1)[1] if ": " in status else "",
        "recovery_time_s": None,
        "force_limit_N": limit,
        "bound_N": None,
    }
    if status == "completed" or status.startswith("incomplete"):  # it ran to its end
        if fault.kind == "estimator":  # from the start: measured from first contact
            i0 = first_contact_index(force)
            end = None if i0 is None else float(t[i0])
        elif fault.kind == "noise":  # for the whole run: nothing to recover from
            end = None
        else:
            end = fault.effect_end if math.isfinite(fault.end) else None
        if end is not None:
            row["recovery_time_s"] = settling_time(t, force, f_d, sc.settle_band, end)
    if fault.kind == "stiffness_step":
        before = (t < fault.start) & (t >= fault.start - 0.01)
        f_step = float(np.mean(force[before])) if before.any() else f_d
        row["bound_N"] = fault.factor * f_step if f_step > 0 else \
            sc.approach.speed * fault.factor * _stiffness(sc) * sc.controller.period
    return row


@dc.dataclass
class FaultTrace:
    """What :func:`plot_fault_campaign` draws of a run: its time (s) and true force (N)."""

    t: np.ndarray
    force: np.ndarray


def _identify_once(scenario):
    """The tool identification the campaign's runs share (arm and job scenarios with
    ``compensation.mode: identified``; None otherwise), from the fault-free scenario."""
    kind = _kind(scenario)
    if kind == "line" or scenario.compensation.mode != "identified":
        return None
    clean = copy.deepcopy(scenario)
    clean.faults = []
    if kind == "arm":
        from drake_grind.cell.grinding_cell import MakeGrindingCell

        return MakeGrindingCell(clean, logging=False).identification
    from drake_grind.job.experiment import identify_once

    return identify_once(clean)


def _campaign_run(task):
    """One run of the campaign (in a worker process or here): its row and its trace."""
    name, sc, identification = task
    result, _ = _run(sc, identification)
    return fault_row(name, sc, result), FaultTrace(np.array(result.t), np.array(result.force))


def run_fault_campaign(scenario, classes=None, *, t_fault: float | None = None,
                       progress: Callable[[str], None] | None = None,
                       jobs: int | None = 1) -> tuple[list, dict]:
    """Run each fault class alone with the supervisor on and off.

    Returns ``(rows, runs)``: the table rows (:func:`fault_row`) and, by ``(class,
    supervisor)``, the scenario and the :class:`FaultTrace` of each run, for plotting. The
    tool is identified once (arm and job) and shared. ``jobs`` runs that many in parallel
    processes (:func:`drake_grind.parallel.run_tasks`; None or 0: every core), with the
    same rows as a serial campaign; ``progress(label)`` is called as each run starts (in
    one process) or ends (in several).
    """
    from drake_grind.parallel import resolve_jobs, run_tasks

    classes = list(FAULT_CLASSES) if classes is None else list(classes)
    t_fault = default_fault_time(scenario) if t_fault is None else float(t_fault)
    ident = _identify_once(scenario)
    keys = [(name, on) for name in classes for on in (True, False)]
    scenarios = [fault_scenario(scenario, name, supervisor=on, t_fault=t_fault)
                 for name, on in keys]
    labels = [f"{name} (supervisor {'on' if on else 'off'})" for name, on in keys]
    serial = resolve_jobs(jobs) == 1 or len(keys) == 1
    tasks = [(name, sc, ident) for (name, _), sc in zip(keys, scenarios, strict=True)]

    def interrupted(res) -> bool:  # a Ctrl-C cut this run short: start no other
        return str(res[0]["outcome"]).startswith("interrupted")

    if serial:
        results = [None] * len(tasks)
        for i, task in enumerate(tasks):
            if progress is not None:
                progress(labels[i])
            results[i] = _campaign_run(task)
            if interrupted(results[i]):
                break
    else:
        def done(i, _):
            if progress is not None:
                progress(labels[i])

        results, _ = run_tasks(_campaign_run, tasks, jobs=jobs, on_done=done,
                               interrupted_by=interrupted)
    rows, runs = [], {}
    for key, sc, res in zip(keys, scenarios, results, strict=True):
        if res is None:
            continue
        row, trace = res
        rows.append(row)
        runs[key] = (sc, trace)
    return rows, runs


def fault_table(rows: list[dict]) -> str:
    """The campaign's rows as a Markdown table."""
    head = ("| fault | supervisor | peak true force (N) | bound (N) | time > limit (s) | NaN | "
            "outcome | reason | recovery (s) |")
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        def f(k, spec=".3g", r=r):
            v = r.get(k)
            return "-" if v is None else format(v, spec)

        lines.append(f"| {r['fault']} | {'on' if r['supervisor'] else 'off'} | "
                     f"{f('peak_true_force_N')} | {f('bound_N')} | "
                     f"{f('time_above_limit_s')} | {'yes' if r['nan'] else 'no'} | "
                     f"{str(r['outcome']).split(':', 1)[0]} | {r.get('reason') or '-'} | "
                     f"{f('recovery_time_s')} |")
    return "\n".join(lines)


def plot_fault_campaign(runs: dict, *, window_s: float = 1.5):
    """The true force through each fault, supervisor on and off, with the limit."""
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(k[0] for k in runs))
    ncol = 2
    nrow = math.ceil(len(names) / ncol)
    fig = Figure(figsize=(12, 2.6 * nrow), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    for ax, name in zip(axes, names, strict=False):
        for on, style in ((False, dict(color="C3", lw=1.0, label="supervisor off")),
                          (True, dict(color="C0", lw=1.4, label="supervisor on"))):
            if (name, on) not in runs:
                continue
            sc, r = runs[(name, on)]
            f = sc.faults[0]
            t0 = max(f.start - 0.2, 0.0)
            # a fault for the whole run (noise): the whole run, the approach included
            t1 = float(r.t[-1]) if f.kind == "noise" else f.start + window_s
            sel = (r.t >= t0) & (r.t <= t1)
            ax.plot(r.t[sel], np.clip(r.force[sel], -5, 5 * sc.safety.force_limit), **style)
        ax.axhline(sc.safety.force_limit, color="k", ls="--", lw=0.8, label="force limit")
        ax.axhspan(sc.controller.f_d * (1 - sc.settle_band),
                   sc.controller.f_d * (1 + sc.settle_band), color="0.85", zorder=0)
        ax.axvspan(f.start, min(f.start + (f.duration or 0.002), t1), color="C1", alpha=0.15)
        ax.set_title(name)
        ax.set_ylabel("true force (N)")
        ax.set_ylim(-1, 2.0 * sc.safety.force_limit)
        ax.grid(True, alpha=0.3)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7, loc="upper right")
    for ax in axes[-ncol:]:
        ax.set_xlabel("time (s)")
    return fig

