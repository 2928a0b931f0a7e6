"""The ``drake-grind`` command line (also ``python -m drake_grind``).

::

    drake-grind run [SCENARIO] [--passes N]   # main job: the blade-patch grinding job
    drake-grind experiment                    # constant force at 4/8/12/16 N, adaptive vs fixed
    drake-grind paper                         # the paper's Section 3.4 simulations vs 0.5 s
    drake-grind pressure [--out DIR]          # Fig. 7b: hydroelastic pressure vs the sector
    drake-grind simulate SCENARIO [--out DIR] [--set key=value ...] [--meshcat-html FILE]
    drake-grind faults [SCENARIO] [--out DIR] # each fault class, supervisor on and off
    drake-grind sweep SCENARIO --vary key=start:stop:num [--vary ...]   # parameter sweep
    drake-grind compare [--controllers ...] [--scenarios ...]   # every force law, one benchmark
    drake-grind show SCENARIO [--set ...]     # the fully resolved YAML: every key you can --set
    drake-grind list                          # shipped scenarios

Results go to stdout, progress and messages to stderr (``-q`` fewer, ``-v`` more). A bad
input is one line on stderr (exit status 2); a run the safety supervisor stopped exits 3,
one that failed or was interrupted 1, both with their outputs written.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
import time
from pathlib import Path

log = logging.getLogger("drake_grind")

#: The paper's requirement (Section 3.4): back at F_d within 0.5 s after a change.
REQUIREMENT_S = 0.5
PAPER_SCENARIOS = ("position-step", "stiffness-step")

#: Exit codes: the run completed; it was interrupted or failed (partial outputs written);
#: a bad input (one error line); the safety supervisor stopped it (outputs written).
EXIT_COMPLETED, EXIT_INCOMPLETE, EXIT_BAD_INPUT, EXIT_STOPPED = 0, 1, 2, 3

#: Rough real-time factors on a 2-core machine (simulated s per wall s), for the estimate
#: a long run prints before it starts.
_TYPICAL_RTF = {"line": 15.0, "arm": 1.2, "job": 0.9}


# ----------------------------------------------------------------------------------
# Progress and messages.
# ----------------------------------------------------------------------------------

class Progress:
    """A progress bar with elapsed time and ETA: tqdm on a terminal; otherwise (a log
    file, CI) one line every ``report_s`` seconds. Call it with the fraction done."""

    def __init__(self, label: str, *, enabled: bool = True, report_s: float = 30.0):
        self.label, self.enabled, self.report_s = label, enabled, report_s
        self._bar = None
        self._t0 = time.perf_counter()
        self._last_report = self._t0
        self._tty = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        fraction = min(max(float(fraction), 0.0), 1.0)
        if self._tty and self._bar is None:  # shown from its first report
            from tqdm import tqdm

            self._bar = tqdm(total=100, desc=self.label, file=sys.stderr, leave=True,
                             bar_format="{desc} {bar} {percentage:3.0f}% "
                                        "[{elapsed}<{remaining}]")
        if self._bar is not None:
            if self._bar.desc != self.label:  # a caller may update the label (counts)
                self._bar.set_description_str(self.label, refresh=False)
            self._bar.n = round(100 * fraction, 1)
            self._bar.refresh()
            return
        now = time.perf_counter()
        if now - self._last_report >= self.report_s or fraction >= 1.0:
            self._last_report = now
            elapsed = now - self._t0
            eta = elapsed * (1 - fraction) / fraction if fraction > 0 else math.nan
            log.info("%s: %3.0f %% after %s, about %s to go", self.label, 100 * fraction,
                     _hms(elapsed), _hms(eta))

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _hms(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}" if m < 60 else f"{m // 60}:{m % 60:02d}:{s:02d}"


def _setup_logging(verbosity: int) -> None:
    level = logging.WARNING if verbosity < 0 else logging.DEBUG if verbosity > 0 else \
        logging.INFO
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    root = logging.getLogger()
    for h in list(root.handlers):
        root.removeHandler(h)
    root.addHandler(handler)
    root.setLevel(logging.WARNING)
    log.setLevel(level)
    # Drake's own INFO lines ("Meshcat listening ...") only with -v.
    logging.getLogger("drake").setLevel(logging.INFO if verbosity > 0 else logging.WARNING)


def _fmt(x, unit="", digits=3):
    if x is None:
        return "not settled" if unit == "s" else "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"


def _exit_code(m: dict) -> int:
    status = m.get("status", "completed" if m.get("completed", True) else "failed")
    if status == "completed":
        return EXIT_COMPLETED
    return EXIT_STOPPED if status.startswith("stopped") else EXIT_INCOMPLETE


def _safety_line(m: dict) -> str:
    events = m.get("safety_event_log") or []
    shown = "; ".join(f"{e['t_s']:.3f} s {e['message']}" for e in events[:3])
    more = f"; ... ({len(events) - 3} more)" if len(events) > 3 else ""
    return (f"  approach speed max {_fmt(m.get('approach_speed_max_mm_per_s'), 'mm/s')}; "
            f"safety events {m.get('safety_events', 0)}" + (f": {shown}{more}" if events else ""))


def _summary(name: str, m: dict) -> str:
    has_step = m.get("peak_force_after_step_N") is not None
    lines = [
        f"{name}: {m.get('status', 'completed' if m.get('completed', True) else 'INCOMPLETE')}",
        f"  first contact at {_fmt(m.get('t_first_contact_s'), 's')}, "
        f"impact peak {_fmt(m.get('impact_peak_N', m.get('peak_force_N')), 'N')}",
        f"  settling (±band of F_d) after contact {_fmt(m.get('settling_time_contact_s'), 's')}, "
        f"after step "
        f"{_fmt(m.get('settling_time_step_s'), 's') if has_step else 'n/a (no step)'}",
        f"  steady-state error {_fmt(m.get('steady_state_error_N'), 'N')}, "
        f"k^_e = {_fmt(m.get('k_e_hat_final_N_per_m'), 'N/m', 6)}, "
        f"x^_e = {_fmt(m.get('x_e_hat_final_m'), 'm', 5)}, "
        f"contact lost: {_fmt(m.get('contact_lost'))}",
        _safety_line(m),
        f"  real-time factor {_fmt(m.get('real_time_factor'), 'x')}",
    ]
    if "gravity_residual_max_N" in m:
        lines.insert(-1, "  gravity residual in free space "
                         f"{_fmt(m['gravity_residual_max_N'], 'N')}, force error RMS "
                         f"{_fmt(m.get('force_error_rms_N'), 'N')}, "
                         f"sensor A/B/C span {m.get('sensor_abc_span_deg')} deg")
    if "identification_weight_error_N" in m:
        lines.insert(-1, f"  identification errors: weight "
                         f"{_fmt(m['identification_weight_error_N'], 'N')}, centre of mass "
                         f"{_fmt(m['identification_com_error_mm'], 'mm')}, force bias "
                         f"{_fmt(m['identification_force_bias_error_N'], 'N')}")
    return "\n".join(lines)


def _job_summary(m: dict) -> str:
    from drake_grind.job.experiment import PAPER_EFFICIENCY_CM2_PER_S

    def f(key, unit="", digits=3):
        return _fmt(m.get(key), unit, digits)

    return "\n".join([
        f"  first contact at {f('t_first_contact_s', 's')}, impact peak "
        f"{f('impact_peak_N', 'N')}",
        _safety_line(m),
        f"  path {f('path_length_m', 'm')} over {m.get('taught_points')} taught points "
        f"(coverage {f('path_coverage')}), {m.get('passes_completed')} of "
        f"{m.get('passes')} pass(es), grinding time {f('grinding_time_s', 's')}",
        f"  force: mean {f('force_mean_N', 'N')}, max fluctuation "
        f"{f('force_fluctuation_max_N', 'N')} ({f('force_fluctuation_pct', '%')}), "
        f"RMS error {f('force_error_rms_N', 'N')}",
        f"  removal: mean depth {f('removal_depth_mean_um', 'µm')} "
        f"(std {f('removal_depth_std_um', 'µm')}), residual marks "
        f"{f('initial_mark_height_um', 'µm')} -> {f('residual_mark_height_um', 'µm')}, "
        f"efficiency {f('efficiency_cm2_per_s', 'cm²/s')} "
        f"({f('efficiency_20_passes_cm2_per_s', 'cm²/s')} over 20 passes; the paper "
        f"{PAPER_EFFICIENCY_CM2_PER_S:g})",
        f"  real-time factor {f('real_time_factor', 'x')}",
    ])


def _warn_incomplete(result) -> None:
    if not result.completed:
        t = getattr(result, "t", None)
        t_end = t[-1] if t is not None and t.size else 0.0
        log.error("drake-grind: %s; the outputs hold the run up to t = %.3f s",
                  result.error, t_end)


def _warnings(scenario) -> None:
    from drake_grind.scenarios import scenario_warnings

    for w in scenario_warnings(scenario):
        log.warning("drake-grind: warning: %s", w)


def _wall_time_note(scenario, simulated_s: float) -> None:
    from drake_grind.scenarios import scenario_kind

    est = simulated_s / _TYPICAL_RTF[scenario_kind(scenario)]
    if est > 60.0:
        log.info("%s: %.0f s to simulate, expected wall time about %s on a 2-core machine",
                 scenario.name, simulated_s, _hms(est))


def _check_html(path) -> Path | None:
    """A --meshcat-html destination: its folder must exist and be writable."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"--meshcat-html {p}: is a folder; give a file name (replay.html)")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with open(p, "a"):
            pass
    except OSError as e:
        raise ValueError(f"--meshcat-html {p}: cannot be written ({e.strerror})") from None
    return p


# ----------------------------------------------------------------------------------
# Runs.
# ----------------------------------------------------------------------------------

def _simulate(scenario, out: Path, fmt: str, *, quiet: bool = False, meshcat_html=None,
              plots: bool = True):
    """Run one scenario of any kind into ``out`` (already checked) and write its outputs."""
    from drake_grind.config import ArmScenario, JobScenario
    from drake_grind.results import write_result

    if isinstance(scenario, JobScenario):
        return _run_job(scenario, out, fmt, meshcat_html, quiet=quiet, plots=plots)
    _warnings(scenario)
    _wall_time_note(scenario, scenario.duration)
    written = []
    if isinstance(scenario, ArmScenario):
        from drake_grind.cell.grinding_cell import MakeGrindingCell, diagram_graphviz
        from drake_grind.cell.simulation import simulate_cell

        meshcat = None
        if meshcat_html:
            from pydrake.geometry import Meshcat

            meshcat = Meshcat()
        ident = Progress(f"{scenario.name}: identifying the tool", enabled=not quiet)
        cell = MakeGrindingCell(scenario, meshcat=meshcat, identification_progress=ident)
        ident.close()
        bar = Progress(f"{scenario.name}: simulating", enabled=not quiet)
        result = simulate_cell(scenario, progress=bar, cell=cell, meshcat_html=meshcat_html)
        bar.close()
        written += diagram_graphviz(cell.diagram, out / "diagram")
    else:
        from drake_grind.line.simulation import simulate_line

        if meshcat_html:
            raise ValueError("--meshcat-html needs an arm or job scenario; "
                             f"'{scenario.name}' is a 1-D scenario")
        bar = Progress(f"{scenario.name}: simulating", enabled=not quiet)
        result = simulate_line(scenario, progress=bar)
        bar.close()
    written = write_result(result, out, fmt=fmt, plots=plots) + written
    if meshcat_html:
        written.append(Path(meshcat_html))
    if not quiet:
        print(_summary(scenario.name, result.metrics))
        print(f"  wrote {', '.join(str(p) for p in written)}")
    _warn_incomplete(result)
    return result


def _run_job(scenario, out: Path, fmt: str, meshcat_html, quiet: bool = False,
             plots: bool = True):
    from drake_grind.job.run import run_job
    from drake_grind.results import write_result

    _warnings(scenario)
    log.info("%s: planning the path and building the cell", scenario.name)
    ident = Progress(f"{scenario.name}: identifying the tool", enabled=not quiet)
    bar = Progress(f"{scenario.name}: grinding", enabled=not quiet)
    result = run_job(scenario, progress=bar, meshcat_html=meshcat_html,
                     identification_progress=ident)
    ident.close()
    bar.close()
    written = write_result(result, out, fmt=fmt, plots=plots)
    if meshcat_html:
        written.append(Path(meshcat_html))
    if not quiet:
        print(f"{scenario.name}: {result.metrics.get('status', 'completed')}")
        print(_job_summary(result.metrics))
        print(f"  wrote {', '.join(str(p) for p in written)}")
    _warn_incomplete(result)
    return result


# ----------------------------------------------------------------------------------
# Commands.
# ----------------------------------------------------------------------------------

def cmd_run(args) -> int:
    """The main job: the blade-patch scenario (or another job scenario)."""
    from drake_grind.config import JobScenario
    from drake_grind.results import prepare_output_dir
    from drake_grind.scenarios import load_scenario

    overrides = list(args.set)
    if args.passes is not None:
        overrides.append(f"passes={args.passes}")
    scenario = load_scenario(args.scenario, overrides)
    if not isinstance(scenario, JobScenario):
        raise ValueError(f"'{args.scenario}' is not a job scenario (kind: job); use "
                         "`drake-grind simulate` for it")
    out = prepare_output_dir(Path(args.out) / scenario.name, overwrite=args.overwrite)
    html = None if args.no_meshcat else _check_html(out / "replay.html")
    result = _run_job(scenario, out, args.format, html, quiet=args.verbosity < 0,
                      plots=not args.no_plots)
    return _exit_code(result.metrics)


def cmd_simulate(args) -> int:
    from drake_grind.results import prepare_output_dir
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    out = prepare_output_dir(Path(args.out) if args.out else Path("grind_out") / scenario.name,
                             overwrite=args.overwrite)
    html = _check_html(args.meshcat_html)
    result = _simulate(scenario, out, args.format, meshcat_html=html, quiet=args.verbosity < 0,
                       plots=not args.no_plots)
    return _exit_code(result.metrics)


def cmd_experiment(args) -> int:
    """Constant-force experiment: adaptive vs fixed impedance beside the paper's figures."""
    from drake_grind.job.experiment import experiment_table, run_experiment
    from drake_grind.parallel import resolve_jobs
    from drake_grind.results import prepare_output_dir
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    for f in args.forces:
        if not 0.0 < f < scenario.safety.force_limit:
            raise ValueError(f"--forces: {f:g} N is outside (0, {scenario.safety.force_limit:g})"
                             " N (safety.force_limit, the tool's rated force)")
    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    n_runs = 2 * len(args.forces)
    n_proc = min(resolve_jobs(args.jobs), n_runs)
    progress = _set_progress(f"{scenario.name}: {n_runs} runs", n_runs, n_proc, args)
    log.info("%s: %d forces x 2 controllers, %d pass(es) each, %d process(es)", scenario.name,
             len(args.forces), scenario.passes, n_proc)
    rows = run_experiment(scenario, args.forces, progress=progress, jobs=n_proc)
    progress.close()
    table = experiment_table(rows)
    print(table)
    (out / "experiment.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "experiment.txt").write_text(table + "\n")
    print(f"wrote {out / 'experiment.json'} and {out / 'experiment.txt'}")
    return _set_exit([r.get(f"{c}_status") for r in rows for c in ("adaptive", "fixed")])


class _SetProgress:
    """Progress of a set of runs: in one process a bar per run; in several, one bar of the
    whole set (each run's fraction as its worker reports it; the fault campaign's runs
    report only their end)."""

    def __init__(self, label: str, n_runs: int, n_proc: int, enabled: bool):
        self.label, self.n_runs, self.n_proc, self.enabled = label, n_runs, n_proc, enabled
        self._bars = {}
        self._fractions: dict = {}
        self._total = (Progress(f"{label} in {n_proc} processes", enabled=enabled)
                       if n_proc > 1 else None)

    def __call__(self, label: str, fraction: float = 1.0) -> None:
        if self._total is not None:
            if fraction >= 1.0:
                log.debug("  %s: done", label)
            self._fractions[label] = min(max(float(fraction), 0.0), 1.0)
            self._total(sum(self._fractions.values()) / self.n_runs)
            return
        if label not in self._bars:
            for b in self._bars.values():
                b.close()
            self._bars[label] = Progress(label, enabled=self.enabled)
        self._bars[label](fraction)

    def close(self) -> None:
        for b in [*self._bars.values(), self._total]:
            if b is not None:
                b.close()


def _set_progress(label, n_runs, n_proc, args) -> _SetProgress:
    return _SetProgress(label, n_runs, n_proc, args.verbosity >= 0)


def _set_exit(statuses) -> int:
    """Exit status of a set of runs: 1 if one failed, was interrupted or did not run; 3
    if the supervisor stopped one; 0 if all completed."""
    statuses = [s or "not run" for s in statuses]
    if any(not (s == "completed" or s.startswith("stopped")) for s in statuses):
        return EXIT_INCOMPLETE
    return EXIT_STOPPED if any(s.startswith("stopped") for s in statuses) else EXIT_COMPLETED


def cmd_paper(args) -> int:
    from drake_grind.results import prepare_output_dir
    from drake_grind.scenarios import load_scenario

    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    rows = []
    for name in PAPER_SCENARIOS:
        scenario = load_scenario(name, args.set)
        sub = prepare_output_dir(out / name, overwrite=args.overwrite)
        result = _simulate(scenario, sub, args.format, quiet=args.verbosity < 0,
                           plots=not args.no_plots)
        rows.append((name, result.metrics))
    head = (f"{'scenario':16s} {'peak [N]':>9s} {'settle contact [s]':>19s} "
            f"{'settle step [s]':>16s} {'e_ss [N]':>10s} {'req 0.5 s':>9s}")
    print()
    print(f"Paper Section 3.4 requirement: force back within ±2 % of F_d within "
          f"{REQUIREMENT_S} s of contact and of the step")
    print(head)
    print("-" * len(head))
    table = []
    all_ok = True
    for name, m in rows:
        sc, ss = m.get("settling_time_contact_s"), m.get("settling_time_step_s")
        ok = (sc is not None and sc <= REQUIREMENT_S and ss is not None and ss <= REQUIREMENT_S
              and not m.get("contact_lost") and m.get("completed", True))
        all_ok &= ok
        print(f"{name:16s} {_fmt(m['peak_force_N']):>9s} {_fmt(sc, 's'):>19s} "
              f"{_fmt(ss, 's'):>16s} {m['steady_state_error_N']:>10.2e} "
              f"{'met' if ok else 'NOT met':>9s}")
        table.append({"scenario": name, "requirement_met": ok, **m})
    (out / "summary.json").write_text(json.dumps(table, indent=2) + "\n")
    print(f"\nwrote {out / 'summary.json'} and one folder per scenario in {out}")
    return EXIT_COMPLETED if all_ok else EXIT_INCOMPLETE


def cmd_faults(args) -> int:
    """Each fault class alone, supervisor on and off: faults.json, faults.md, faults.png."""
    from drake_grind.faults import (
        FAULT_CLASSES,
        fault_table,
        plot_fault_campaign,
        run_fault_campaign,
    )
    from drake_grind.parallel import resolve_jobs
    from drake_grind.results import prepare_output_dir
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    classes = args.classes or list(FAULT_CLASSES)
    unknown = [c for c in classes if c not in FAULT_CLASSES]
    if unknown:
        raise ValueError(f"--classes: unknown fault class(es) {', '.join(unknown)}; "
                         f"known: {', '.join(FAULT_CLASSES)}")
    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    n_proc = min(resolve_jobs(args.jobs), 2 * len(classes))
    log.info("%s: %d fault classes x supervisor on/off, %d process(es)", scenario.name,
             len(classes), n_proc)
    verb = "done" if n_proc > 1 else "running"
    rows, runs = run_fault_campaign(scenario, classes, t_fault=args.at, jobs=n_proc,
                                    progress=lambda label: log.info("  %s: %s", label, verb))
    table = fault_table(rows)
    print(table)
    (out / "faults.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "faults.md").write_text(table + "\n")
    plot_fault_campaign(runs).savefig(out / "faults.png", dpi=110)
    print(f"wrote {out / 'faults.json'}, {out / 'faults.md'}, {out / 'faults.png'}")
    if len(rows) < 2 * len(classes) or any(
            str(r["outcome"]).startswith(("interrupted", "failed")) for r in rows):
        return EXIT_INCOMPLETE
    return EXIT_COMPLETED


def cmd_compare(args) -> int:
    """Every force controller on the same scenarios: compare.json, compare.md and plots."""
    from drake_grind.controller_comparison import (
        analysis_table,
        comparison_table,
        plot_comparison_bode,
        plot_comparison_force,
        run_comparison,
    )
    from drake_grind.parallel import resolve_jobs
    from drake_grind.results import prepare_output_dir, provenance, write_json
    from drake_grind.scenarios import load_scenario

    controllers, scenarios = list(args.controllers), list(args.scenarios)
    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    n_tasks = len(controllers) * (len(scenarios) + 1)
    n_proc = min(resolve_jobs(args.jobs), n_tasks)
    log.info("compare: %d controllers x %d scenarios (and each loop's analysis), "
             "%d process(es)", len(controllers), len(scenarios), n_proc)
    progress = _SetProgress("compare", n_tasks, max(n_proc, 2), args.verbosity >= 0)
    res = run_comparison(controllers, scenarios, jobs=n_proc, progress=progress)
    progress.close()
    rows = res["rows"]
    analysis = [a.row() for a in res["analysis"].values()]
    table = comparison_table(rows)
    print(table)
    bode = analysis_table(analysis)
    print()
    print(bode)
    write_json(out / "compare.json", {
        "rows": rows, "analysis": analysis,
        "provenance": provenance(load_scenario("position-step"))})
    (out / "compare.md").write_text(table + "\n\n" + bode + "\n")
    written = [out / "compare.json", out / "compare.md"]
    if res["traces"]:
        plot_comparison_force(res["traces"], scenarios).savefig(out / "compare_force.png",
                                                                dpi=110)
        written.append(out / "compare_force.png")
    if res["analysis"]:
        plot_comparison_bode(res["analysis"]).savefig(out / "compare_bode.png", dpi=110)
        written.append(out / "compare_bode.png")
    print("wrote " + ", ".join(str(p) for p in written))
    if res["interrupted"] or len(rows) < len(controllers) * len(scenarios):
        return EXIT_INCOMPLETE
    return _set_exit([r["status"] for r in rows])


def cmd_export(args) -> int:
    """``drake-grind export``: thin; the work is :func:`drake_grind.io.export.export_job`."""
    from drake_grind.io.export import export_job, load_job_scenario

    scenario = load_job_scenario(args.source, args.set)
    program, files = export_job(scenario, args.format, args.out, blend_mm=args.blend_mm)
    print(f"{program.name}: {program.n_points} points, {program.t[-1]:.2f} s, "
          f"F_d = {scenario.controller.f_d:g} N -> " + ", ".join(str(f) for f in files))
    return EXIT_COMPLETED


def cmd_replay_log(args) -> int:
    """``drake-grind replay-log``: thin; the work is :func:`drake_grind.replay.replay_log`."""
    from pathlib import Path

    from drake_grind.io.files import write_run_folder
    from drake_grind.io.logs import read_log
    from drake_grind.replay.calibration import read_tool_yaml
    from drake_grind.replay.replay_log import replay_log
    from drake_grind.results import write_result
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    out = Path(args.out or f"grind_out/replay-{Path(args.log).stem}")
    from drake_grind.results import prepare_output_dir

    prepare_output_dir(out, overwrite=args.overwrite)  # before any work
    tool = read_tool_yaml(args.tool) if args.tool else None
    result = replay_log(read_log(args.log, args.map), scenario, tool=tool)
    write_run_folder(out, lambda d: write_result(result, d, fmt=args.format,
                                                 plots=not args.no_plots),
                     overwrite=True)
    print(_summary(f"replay of {args.log}", result.metrics))
    print(f"-> {out}")
    return _exit_code(result.metrics)


def cmd_calibrate(args) -> int:
    """``drake-grind calibrate``: thin; the work is :func:`drake_grind.replay.calibration.
    calibrate`. Writes ``scenario.yaml`` (calibrated), ``calibration.json`` and, when the
    log has static poses, ``tool.yaml``."""
    from pathlib import Path

    from drake_grind.io.files import write_run_folder, write_text_atomic
    from drake_grind.io.logs import check_log, read_log
    from drake_grind.replay.calibration import calibrate, read_heights, read_tool_yaml, tool_yaml
    from drake_grind.results import prepare_output_dir, write_json
    from drake_grind.scenarios import load_scenario, scenario_to_yaml

    scenario = load_scenario(args.scenario, args.set)
    out = Path(args.out or f"grind_out/calibrate-{Path(args.log).stem}")
    prepare_output_dir(out, overwrite=args.overwrite)
    preston = None
    given = [a for a in ("before", "after", "duration", "area_mm2") if getattr(args, a)]
    if given and len(given) < 4:
        raise ValueError("the Preston fit needs --before, --after, --duration and --area-mm2 "
                         f"(got only {', '.join('--' + g.replace('_', '-') for g in given)})")
    if given:
        preston = {"before": read_heights(args.before), "after": read_heights(args.after),
                   "duration": args.duration, "area": 1e-6 * args.area_mm2}
    log = read_log(args.log, args.map)
    check_log(log, f_d=scenario.controller.f_d, period=scenario.controller.period)
    tool = read_tool_yaml(args.tool) if args.tool else None
    report, overrides, ident = calibrate(log, scenario, tool=tool, threshold=args.threshold,
                                         preston=preston)
    calibrated = load_scenario(args.scenario, list(args.set) + overrides)

    def write(d):
        write_text_atomic(d / "scenario.yaml", scenario_to_yaml(calibrated))
        if ident is not None:
            write_text_atomic(d / "tool.yaml", tool_yaml(*ident))
        write_json(d / "calibration.json", {"log": str(args.log), "scenario": args.scenario,
                                            "set": overrides, **report})

    write_run_folder(out, write, overwrite=True)
    for k, v in report.items():
        if isinstance(v, dict):
            print(f"{k}: {v['value']:.6g} ({100 * v['level']:g} % interval "
                  f"{v['low']:.6g} to {v['high']:.6g})")
        else:
            print(f"{k}: {v}")
    print(f"-> {out}")
    return EXIT_COMPLETED


def cmd_show(args) -> int:
    from drake_grind.scenarios import load_scenario, scenario_to_yaml

    print(scenario_to_yaml(load_scenario(args.scenario, args.set)), end="")
    return EXIT_COMPLETED


def cmd_list(args) -> int:
    from drake_grind.scenarios import load_scenario, scenario_kind, shipped_scenarios

    for name in shipped_scenarios():
        sc = load_scenario(name)
        print(f"{name:20s} {scenario_kind(sc):5s} {sc.description}")
    return EXIT_COMPLETED


# ----------------------------------------------------------------------------------
# The parser.
# ----------------------------------------------------------------------------------

_EXAMPLES = {
    "replay-log": """examples:
  drake-grind replay-log cell_run.csv --scenario arm-position-step --map cols.yaml --tool tool.yaml
  drake-grind replay-log rosbag2_run/ --scenario position-step --out grind_out/replay""",
    "calibrate": """examples:
  drake-grind calibrate contact_run.csv --scenario position-step --map columns.yaml
  drake-grind calibrate rosbag2_static/ --scenario arm-position-step      # + tool.yaml
  drake-grind calibrate run.csv --scenario blade-patch --before h0.npz --after h1.npz \\
      --duration 42 --area-mm2 60000""",
    "export": """examples:
  drake-grind export blade-patch --format krl --out robot/      # .src + .dat
  drake-grind export grind_out/blade-patch --format urscript    # the job of a run's folder
  drake-grind export blade-patch --format ros2-admittance --set controller.f_d=12""",
    "run": """examples:
  drake-grind run                                   # blade-patch, one pass (about a minute)
  drake-grind run --passes 20                       # the paper's 20 passes
  drake-grind run --set path.kind=hilbert --set controller.f_d=8
  drake-grind run --set workpiece.kind=grid --set workpiece.grid_file=my_blade.csv""",
    "experiment": """examples:
  drake-grind experiment                            # 4, 8, 12, 16 N, adaptive and fixed
  drake-grind experiment --forces 8 16 --set workpiece.patch_mm=[800,300,60,40]""",
    "paper": """examples:
  drake-grind paper                                 # Fig. 14 and 15 against the 0.5 s claim""",
    "simulate": """examples:
  drake-grind simulate position-step --set controller.f_d=8
  drake-grind simulate arm-reorient --meshcat-html replay.html
  drake-grind simulate arm-position-step --set "faults=[{kind: contact_loss, start: 1.5}]"
  drake-grind simulate my_scenario.yaml --out results/run1 --format csv""",
    "faults": """examples:
  drake-grind faults                                # arm-position-step, every fault class
  drake-grind faults position-step --classes spike contact_loss stiffness_step""",
    "compare": """examples:
  drake-grind compare                               # 5 controllers x 6 scenarios (minutes)
  drake-grind compare --controllers paper-adaptive rls --scenarios position-step stiffness-step
  drake-grind compare --scenarios blade-patch --jobs 2 --out grind_out/compare_job""",
    "show": """examples:
  drake-grind show blade-patch                      # every key and its value
  drake-grind show position-step --set controller.f_d=8""",
    "list": """examples:
  drake-grind list""",
    "sweep": """examples:
  drake-grind sweep position-step --vary environment.k_e=5e3:4e4:8 \\
      --vary controller.impedance.b_d=100:900:9             # 72 sets, batch engine
  drake-grind sweep position-step --vary controller.adaptation.r1=1:1e4:9:log \\
      --vary controller.adaptation.r2=1:1e4:9:log --metric settling_time_step_s
  drake-grind sweep stiffness-step --vary environment.k_e=5e3:5e4 \\
      --vary controller.f_d=2:12 --samples 1000             # Latin hypercube
  drake-grind sweep arm-position-step --set duration=2 --vary controller.f_d=4,8
  drake-grind sweep blade-patch --vary controller.f_d=8,16 \\
      --vary path.feed_speed=0.05,0.09 --scheduler tcp://head:8786
  drake-grind sweep position-step --vary environment.k_e=5e3:4e4:8 --resume""",
    "pressure": """examples:
  drake-grind pressure                              # 200 mm to a plane, 0 to 4 theta_min
  drake-grind pressure --radii 500 inf --multiples 0 1 --mesh coarse""",
}


def cmd_pressure(args) -> int:
    """Paper Fig. 7b: hydroelastic pressure under the tilted wheel against the Fig. 8 sector."""
    import math

    from drake_grind.cell.contact_pressure import sector_sweep
    from drake_grind.models.pressure_field import comparison_table, plot_pressure_annulus
    from drake_grind.results import prepare_output_dir

    out = prepare_output_dir(args.out, overwrite=args.overwrite)
    radii = [r * 1e-3 for r in args.radii]
    bar = Progress("pressure", enabled=args.verbosity >= 0)
    sweep = sector_sweep(radii, args.multiples, normal_force=args.force, blade=args.blade,
                         mesh=args.mesh, progress=bar)
    bar.close()
    table = comparison_table(sweep.rows)
    print(table)
    (out / "pressure_table.md").write_text(table + "\n")
    (out / "pressure_table.json").write_text(json.dumps(sweep.rows, indent=2) + "\n")
    written = [out / "pressure_table.md", out / "pressure_table.json"]
    middle = args.multiples[len(args.multiples) // 2]
    for (label, m), field in sweep.fields.items():
        if m == middle and field.penetration > 0.0:
            png = out / f"fig7b_{label}.png"
            plot_pressure_annulus(field, sweep.rig.wheel).savefig(png, dpi=110)
            written.append(png)
    print(f"mesh {len(sweep.rig.mesh.tetrahedra)} tetrahedra, built in "
          f"{sweep.rig.build_time:.1f} s; hydroelastic modulus {sweep.rig.modulus:.3g} Pa over "
          f"H = {sweep.rig.foundation_depth * 1e3:.2f} mm; tilts x theta_min(R) "
          f"(the plane's x theta_min(1 m) = {math.degrees(sweep.rig.wheel.min_tilt_angle(1.0)):.2f}"
          " deg)")
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_COMPLETED


def cmd_sweep(args) -> int:
    """A parameter sweep: one table row per set, heat maps and a failure map."""
    from collections import Counter

    from drake_grind.sweep import SweepSpec, plan_sweep, prepare_sweep_dir, run_sweep

    if not args.vary:
        raise ValueError("--vary: give at least one key=start:stop:num or key=v1,v2,...")
    spec = SweepSpec(args.scenario, list(args.set), list(args.vary), samples=args.samples,
                     sampling=args.sampling, seed=args.seed, engine=args.engine)
    plan = plan_sweep(spec)  # every set checked before anything runs
    out = Path(args.out) if args.out else Path("grind_out") / f"sweep-{plan.base.name}"
    out = prepare_sweep_dir(out, plan, resume=args.resume, overwrite=args.overwrite)
    name = plan.base.name
    log.info("%s: %d sets over %s, %s engine", name, plan.size, ", ".join(plan.keys),
             plan.engine)
    bar = Progress(f"sweep {name}", enabled=args.verbosity >= 0)

    def progress(done, failed, total):
        bar.label = f"sweep {name}: {done}/{total} sets, {failed} failed"
        bar(done / total if total else 1.0)

    result = run_sweep(plan, out, executor=args.executor, scheduler=args.scheduler,
                       workers=args.workers, resume=args.resume, fmt=args.format,
                       progress=progress, metrics=args.metric or None)
    bar.close()
    counts = Counter(r.get("outcome") for r in result.rows)
    print(f"{name}: {result.done} of {result.total} sets ({result.resumed} resumed), "
          f"{result.failed} failed, on {result.executor} in {_hms(result.wall_time_s)}")
    print("  outcomes: " + ", ".join(f"{k} {v}" for k, v in counts.most_common()))
    written = ([result.table] if result.table else []) + list(result.plots)
    print(f"  wrote {', '.join(str(p) for p in written)}")
    if result.interrupted:
        log.error("drake-grind: sweep %s after %d of %d sets; the table keeps them, the "
                  "same command with --resume runs the rest", result.message, result.done,
                  result.total)
        return EXIT_INCOMPLETE
    return EXIT_COMPLETED


def build_parser() -> argparse.ArgumentParser:
    from drake_grind import __version__

    p = argparse.ArgumentParser(
        prog="drake-grind",
        description="Robotic constant-force grinding with adaptive impedance control (Drake): "
                    "the paper's 1-D loop, the grinding cell through a KR 16 arm, and the "
                    "blade-patch grinding job.",
        epilog="exit status: 0 completed, 1 failed or interrupted (partial outputs written), "
               "2 bad input, 3 stopped by the safety supervisor (outputs written)")
    p.add_argument("--version", action="version", version=f"drake-grind {__version__}")
    # -v/-q before the command too (drake-grind -q run); after it they add to these
    p.add_argument("-v", "--verbose", dest="verbose_top", action="count", default=0,
                   help="more messages (Drake's own too)")
    p.add_argument("-q", "--quiet", dest="quiet_top", action="count", default=0,
                   help="errors and results only: no progress")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="count", default=0,
                        help="more messages (Drake's own too)")
    common.add_argument("-q", "--quiet", action="count", default=0,
                        help="errors and results only: no progress")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def parser(name, help_):
        return sub.add_parser(name, help=help_, description=help_, parents=[common],
                              epilog=_EXAMPLES[name],
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    def add_set(sp):
        sp.add_argument("--set", action="append", default=[], metavar="dotted.key=value",
                        help="override a scenario key (see `drake-grind show`); repeatable")

    def add_out(sp, default, what="output folder"):
        sp.add_argument("--out", default=default, metavar="DIR",
                        help=f"{what} (default: {default})" if default else what)
        sp.add_argument("--overwrite", action="store_true",
                        help="replace the outputs of a previous run in that folder")

    def add_jobs(sp):
        sp.add_argument("--jobs", "-j", type=int, default=0, metavar="N",
                        help="runs in parallel processes (default 0: every available core; "
                             "1: one after the other); the results are the same")

    def add_format(sp):
        sp.add_argument("--format", choices=("npz", "csv"), default="npz",
                        help="signals as compressed binary NumPy (default) or CSV")
        sp.add_argument("--no-plots", action="store_true",
                        help="write the data (signals, metrics, maps) but no figures")

    r = parser("run", "main job: the blade-patch grinding job through the arm")
    r.add_argument("scenario", nargs="?", default="blade-patch",
                   help="a job scenario, shipped name or YAML path (default: blade-patch)")
    r.add_argument("--passes", type=int, help="passes over the path (the paper used 20)")
    add_out(r, "grind_out", "parent folder; the run writes into DIR/<scenario name>")
    add_format(r)
    r.add_argument("--no-meshcat", action="store_true", help="skip the Meshcat HTML replay")
    add_set(r)
    r.set_defaults(func=cmd_run)

    e = parser("experiment", "constant-force experiment: 4/8/12/16 N, adaptive vs fixed")
    e.add_argument("scenario", nargs="?", default="blade-patch",
                   help="a job scenario (default: blade-patch)")
    e.add_argument("--forces", type=float, nargs="+", default=[4.0, 8.0, 12.0, 16.0],
                   metavar="N", help="target forces, N (default: the paper's 4 8 12 16)")
    add_jobs(e)
    add_out(e, "grind_out/experiment")
    add_set(e)
    e.set_defaults(func=cmd_experiment)

    pp = parser("paper", "the paper's two Section 3.4 simulations (1-D) against its 0.5 s claim")
    add_out(pp, "grind_out/paper")
    add_format(pp)
    add_set(pp)
    pp.set_defaults(func=cmd_paper)

    pr = parser("pressure", "paper Fig. 7b: hydroelastic contact pressure under the tilted "
                            "wheel vs the Fig. 8 sector, as a table and plots")
    add_out(pr, "grind_out/pressure")
    pr.add_argument("--radii", type=float, nargs="+", default=[200, 300, 500, 1000, float("inf")],
                    metavar="MM", help="concave radii, mm ('inf' for the plane)")
    pr.add_argument("--multiples", type=float, nargs="+", default=[0, 0.5, 1, 2, 4],
                    metavar="M", help="tilts as multiples of theta_min(R)")
    pr.add_argument("--force", type=float, default=16.0, help="normal force, N (default 16)")
    pr.add_argument("--mesh", choices=("coarse", "default", "fine"), default="default",
                    help="resolution of the wheel's mesh (default: 156 k tetrahedra, 1 deg)")
    pr.add_argument("--blade", action="store_true", help="add the blade's paper patch")
    pr.set_defaults(func=cmd_pressure)

    s = parser("simulate", "simulate one scenario and write plots, signals, metrics")
    s.add_argument("scenario", help="shipped scenario name (see `drake-grind list`) or YAML path")
    add_out(s, None, "output folder (default: grind_out/<scenario name>)")
    add_format(s)
    s.add_argument("--meshcat-html", metavar="FILE",
                   help="arm and job scenarios: save a Meshcat replay as one standalone HTML "
                        "file (opens offline)")
    add_set(s)
    s.set_defaults(func=cmd_simulate)

    fa = parser("faults", "inject each fault class alone, supervisor on and off: faults.json")
    fa.add_argument("scenario", nargs="?", default="arm-position-step",
                    help="any scenario (default: arm-position-step)")
    add_out(fa, "grind_out/faults")
    fa.add_argument("--classes", nargs="+", metavar="CLASS",
                    help="fault classes to run (default: all of drake_grind.faults."
                         "FAULT_CLASSES)")
    fa.add_argument("--at", type=float, metavar="SECONDS",
                    help="when the faults start (default: once contact has settled)")
    add_jobs(fa)
    add_set(fa)
    fa.set_defaults(func=cmd_faults)

    sw = parser("sweep", "parameter sweep over scenario keys: one table row per set, heat "
                         "maps and a failure map")
    sw.add_argument("scenario", help="the base scenario: shipped name or YAML path")
    sw.add_argument("--vary", action="append", default=[], metavar="KEY=SPEC",
                    help="a key and its values: start:stop:num (evenly spaced, both ends "
                         "included; start:stop:num:log geometric) or v1,v2,...; repeatable "
                         "(the grid is every combination)")
    sw.add_argument("--samples", type=int, metavar="N",
                    help="N sampled sets instead of the full grid (ranges need only "
                         "start:stop)")
    sw.add_argument("--sampling", choices=("lhs", "random"), default="lhs",
                    help="with --samples: Latin hypercube (default) or independent uniform")
    sw.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    sw.add_argument("--engine", choices=("batch", "drake"),
                    help="batch: the vectorised 1-D loop, all sets at once (default for 1-D "
                         "scenarios); drake: one Drake run per set (cell and job scenarios)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="run the Drake sets on this Dask cluster (tcp://host:8786); "
                         "default: a local cluster of this machine's cores")
    sw.add_argument("--executor", choices=("auto", "dask", "processes"), default="auto",
                    help="local workers for --engine drake: Dask if installed (auto), or "
                         "plain local processes")
    sw.add_argument("--workers", type=int, metavar="N",
                    help="local workers (default: the machine's cores)")
    sw.add_argument("--resume", action="store_true",
                    help="continue an interrupted sweep in --out: keep its rows, run the rest")
    sw.add_argument("--format", choices=("parquet", "csv"),
                    help="the table: sweep.parquet (default with pyarrow) or sweep.csv")
    sw.add_argument("--metric", action="append", default=[], metavar="NAME",
                    help="a metric of the heat maps (repeatable; default by scenario kind)")
    add_out(sw, None, "output folder (default: grind_out/sweep-<scenario name>)")
    add_set(sw)
    sw.set_defaults(func=cmd_sweep)
    from drake_grind.config import CONTROLLER_KINDS
    from drake_grind.controller_comparison import COMPARE_SCENARIOS

    co = parser("compare", "every force controller on the same scenarios and disturbances: "
                           "compare.json, compare.md, force and Bode plots")
    co.add_argument("--controllers", nargs="+", metavar="KIND", default=list(CONTROLLER_KINDS),
                    choices=CONTROLLER_KINDS,
                    help=f"controller.kind values (default: all: {' '.join(CONTROLLER_KINDS)})")
    co.add_argument("--scenarios", nargs="+", metavar="NAME", default=list(COMPARE_SCENARIOS),
                    choices=COMPARE_SCENARIOS,
                    help=f"benchmark scenarios (default: all: {' '.join(COMPARE_SCENARIOS)})")
    add_out(co, "grind_out/compare")
    add_jobs(co)
    co.set_defaults(func=cmd_compare)

    def add_log_inputs(sp):
        sp.add_argument("log", help="a CSV file or a ROS 2 bag folder")
        sp.add_argument("--scenario", required=True,
                        help="the scenario the run was made with (its controller, limits, F_d)")
        sp.add_argument("--map", metavar="YAML", help="column / topic / unit map of the log")
        sp.add_argument("--tool", metavar="YAML",
                        help="the tool model that compensates a raw wrench (the tool.yaml of "
                             "`drake-grind calibrate`)")

    ex = parser("export", "the job as a robot program or controller parameters: the timed TCP "
                          "path with F_d, tool axis and tilt (csv, json, krl, rapid, urscript), "
                          "the tuned controller (ros2-admittance, fzi-force)")
    ex.add_argument("source", help="a run's folder (its scenario.yaml) or a job scenario")
    from drake_grind.io import EXPORT_FORMAT_NAMES

    ex.add_argument("--format", required=True, choices=EXPORT_FORMAT_NAMES)
    ex.add_argument("--out", default="grind_out/export", metavar="DIR",
                    help="folder for the files (default: grind_out/export)")
    ex.add_argument("--blend-mm", type=float, default=1.0, metavar="MM",
                    help="approximation distance at the path's points, mm (default 1)")
    add_set(ex)
    ex.set_defaults(func=cmd_export)

    rl = parser("replay-log", "a recorded run (CSV or ROS 2 bag) through the compensator, "
                              "estimator and supervisor: the metrics and plots of a run")
    add_log_inputs(rl)
    add_out(rl, None, "output folder (default: grind_out/replay-<log name>)")
    add_format(rl)
    add_set(rl)
    rl.set_defaults(func=cmd_replay_log)

    ca = parser("calibrate", "the model from a recorded run: contact stiffness and position, "
                             "the tool from static poses, the Preston coefficient from a "
                             "measured removal; a calibrated scenario")
    add_log_inputs(ca)
    ca.add_argument("--threshold", type=float, default=0.5, metavar="N",
                    help="force above which a sample is in contact, N (default 0.5)")
    ca.add_argument("--before", metavar="FILE", help="heights before the run (npz or um csv)")
    ca.add_argument("--after", metavar="FILE", help="heights after, at the same points")
    ca.add_argument("--duration", type=float, metavar="S", help="grinding time over them, s")
    ca.add_argument("--area-mm2", type=float, metavar="MM2", help="the area ground, mm^2")
    add_out(ca, None, "output folder (default: grind_out/calibrate-<log name>)")
    add_set(ca)
    ca.set_defaults(func=cmd_calibrate)

    sh = parser("show", "print the fully resolved scenario YAML")
    sh.add_argument("scenario", help="shipped scenario name or YAML path")
    add_set(sh)
    sh.set_defaults(func=cmd_show)

    ls = parser("list", "list the shipped scenarios")
    ls.set_defaults(func=cmd_list)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    # < 0 quiet, > 0 verbose; -v/-q count before and after the command
    args.verbosity = args.verbose + args.verbose_top - args.quiet - args.quiet_top
    _setup_logging(args.verbosity)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        log.error("drake-grind: interrupted")
        return 130
    except (ValueError, RuntimeError, OSError, SystemExit) as e:
        # SystemExit: pydrake raises it on some internal assertions; it must not end the
        # process without a line
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        log.error("drake-grind: error: %s", msg)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
