"""The campaigns: ``experiment``, ``paper``, ``faults``, ``compare``, ``sweep``, and the
``pressure`` table: many runs, one table."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from drake_grind.cli.common import (
    EXIT_COMPLETED,
    EXIT_INCOMPLETE,
    PAPER_SCENARIOS,
    REQUIREMENT_S,
    Progress,
    _campaign_exit,
    _fmt,
    _hms,
    _set_progress,
    _SetProgress,
    _table_status,
    log,
)
from drake_grind.cli.runs import _simulate


def _no_duplicates(option: str, names) -> list:
    """``names`` as a list; a name given twice is refused (it would run twice)."""
    names = list(names)
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        shown = ", ".join(f"{n:g}" if isinstance(n, float) else str(n) for n in twice)
        raise ValueError(f"{option}: {shown} given more than once; name each once")
    return names


def _wrote(folder, paths) -> str:
    return ", ".join(str(folder.final(p)) for p in paths)


def cmd_experiment(args) -> int:
    """Constant-force experiment: adaptive vs fixed impedance beside the paper's figures."""
    from drake_grind.job.experiment import experiment_table, run_experiment
    from drake_grind.parallel import resolve_jobs
    from drake_grind.results import atomic_write_text, run_folder
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    forces = _no_duplicates("--forces", args.forces)
    for f in forces:
        if not 0.0 < f < scenario.safety.force_limit:
            raise ValueError(f"--forces: {f:g} N is outside (0, {scenario.safety.force_limit:g})"
                             " N (safety.force_limit, the tool's rated force)")
    with run_folder(args.out, overwrite=args.overwrite) as folder:
        n_runs = 2 * len(forces)
        n_proc = min(resolve_jobs(args.jobs), n_runs)
        progress = _set_progress(f"{scenario.name}: {n_runs} runs", n_runs, n_proc, args)
        log.info("%s: %d forces x 2 controllers, %d pass(es) each, %d process(es)",
                 scenario.name, len(forces), scenario.passes, n_proc)
        rows = run_experiment(scenario, forces, progress=progress, jobs=n_proc)
        progress.close()
        table = experiment_table(rows)
        print(table)
        written = [atomic_write_text(folder.path / "experiment.json",
                                     json.dumps(rows, indent=2) + "\n"),
                   atomic_write_text(folder.path / "experiment.txt", table + "\n")]
        statuses = [r.get(f"{c}_status") for r in rows for c in ("adaptive", "fixed")]
        code = _campaign_exit(statuses, complete=len(rows) == len(forces), strict=args.strict)
        folder.finish(_table_status(statuses, len(rows) == len(forces)))
    print(f"wrote {_wrote(folder, written)}")
    return code


def cmd_paper(args) -> int:
    from drake_grind.cli.runs import _report
    from drake_grind.results import run_folder, write_json
    from drake_grind.scenarios import load_scenario

    with run_folder(args.out, overwrite=args.overwrite) as folder:
        rows, reports = [], []
        for name in PAPER_SCENARIOS:
            scenario = load_scenario(name, args.set)
            sub = folder.path / name
            sub.mkdir()
            result, written = _simulate(scenario, sub, args.format, quiet=args.verbosity < 0,
                                        plots=not args.no_plots)
            rows.append((name, result.metrics))
            reports.append((scenario, result, written))
        table = []
        for name, m in rows:
            sc, ss = m.get("settling_time_contact_s"), m.get("settling_time_step_s")
            ok = (sc is not None and sc <= REQUIREMENT_S and ss is not None
                  and ss <= REQUIREMENT_S and not m.get("contact_lost")
                  and m.get("completed", True))
            table.append({"scenario": name, "requirement_met": ok, **m})
        write_json(folder.path / "summary.json", table)
        statuses = [m.get("status", "completed") for _, m in rows]
        folder.finish(_table_status(statuses, True))
    for scenario, result, written in reports:
        _report(scenario, result, [folder.final(p) for p in written])
    head = (f"{'scenario':16s} {'peak [N]':>9s} {'settle contact [s]':>19s} "
            f"{'settle step [s]':>16s} {'e_ss [N]':>10s} {'req 0.5 s':>9s}")
    print()
    print(f"Paper Section 3.4 requirement: force back within ±2 % of F_d within "
          f"{REQUIREMENT_S} s of contact and of the step")
    print(head)
    print("-" * len(head))
    for row in table:
        print(f"{row['scenario']:16s} {_fmt(row['peak_force_N']):>9s} "
              f"{_fmt(row.get('settling_time_contact_s'), 's'):>19s} "
              f"{_fmt(row.get('settling_time_step_s'), 's'):>16s} "
              f"{row['steady_state_error_N']:>10.2e} "
              f"{'met' if row['requirement_met'] else 'NOT met':>9s}")
    print(f"\nwrote {folder.final(folder.path / 'summary.json')} and one folder per scenario "
          f"in {folder.destination}")
    code = _campaign_exit(statuses, complete=True, strict=args.strict)
    if code == EXIT_COMPLETED and args.strict and not all(r["requirement_met"] for r in table):
        return EXIT_INCOMPLETE
    return code


def cmd_faults(args) -> int:
    """Each fault class alone, supervisor on and off: faults.json, faults.md, faults.png."""
    from drake_grind.faults import (
        FAULT_CLASSES,
        fault_table,
        plot_fault_campaign,
        run_fault_campaign,
    )
    from drake_grind.parallel import resolve_jobs
    from drake_grind.results import atomic_write_text, run_folder, save_figure
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    classes = _no_duplicates("--classes", args.classes or list(FAULT_CLASSES))
    unknown = [c for c in classes if c not in FAULT_CLASSES]
    if unknown:
        raise ValueError(f"--classes: unknown fault class(es) {', '.join(unknown)}; "
                         f"known: {', '.join(FAULT_CLASSES)}")
    with run_folder(args.out, overwrite=args.overwrite) as folder:
        n_proc = min(resolve_jobs(args.jobs), 2 * len(classes))
        log.info("%s: %d fault classes x supervisor on/off, %d process(es)", scenario.name,
                 len(classes), n_proc)
        verb = "done" if n_proc > 1 else "running"
        rows, runs = run_fault_campaign(scenario, classes, t_fault=args.at, jobs=n_proc,
                                        progress=lambda label: log.info("  %s: %s", label,
                                                                        verb))
        table = fault_table(rows)
        print(table)
        written = [atomic_write_text(folder.path / "faults.json",
                                     json.dumps(rows, indent=2) + "\n"),
                   atomic_write_text(folder.path / "faults.md", table + "\n"),
                   save_figure(plot_fault_campaign(runs), folder.path / "faults.png")]
        statuses = [str(r["outcome"]) for r in rows]
        complete = len(rows) == 2 * len(classes)
        folder.finish(_table_status(statuses, complete))
    print(f"wrote {_wrote(folder, written)}")
    return _campaign_exit(statuses, complete=complete, strict=args.strict)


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
    from drake_grind.results import (
        atomic_write_text,
        provenance,
        run_folder,
        save_figure,
        write_json,
    )
    from drake_grind.scenarios import load_scenario

    controllers = _no_duplicates("--controllers", args.controllers)
    scenarios = _no_duplicates("--scenarios", args.scenarios)
    with run_folder(args.out, overwrite=args.overwrite) as folder:
        out = folder.path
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
        written = [write_json(out / "compare.json", {
            "rows": rows, "analysis": analysis,
            "provenance": provenance(load_scenario("position-step"))}),
            atomic_write_text(out / "compare.md", table + "\n\n" + bode + "\n")]
        if res["traces"]:
            written.append(save_figure(plot_comparison_force(res["traces"], scenarios),
                                       out / "compare_force.png"))
        if res["analysis"]:
            written.append(save_figure(plot_comparison_bode(res["analysis"]),
                                       out / "compare_bode.png"))
        statuses = [r["status"] for r in rows]
        complete = not res["interrupted"] and len(rows) == len(controllers) * len(scenarios)
        folder.finish(_table_status(statuses, complete))
    print("wrote " + _wrote(folder, written))
    return _campaign_exit(statuses, complete=complete, strict=args.strict)


def cmd_pressure(args) -> int:
    """Paper Fig. 7b: hydroelastic pressure under the tilted wheel against the Fig. 8 sector."""
    import math

    from drake_grind.cell.contact_pressure import sector_sweep
    from drake_grind.models.pressure_field import comparison_table, plot_pressure_annulus
    from drake_grind.results import atomic_write_text, run_folder, save_figure

    with run_folder(args.out, overwrite=args.overwrite) as folder:
        out = folder.path
        radii = [r * 1e-3 for r in args.radii]
        bar = Progress("pressure", enabled=args.verbosity >= 0)
        sweep = sector_sweep(radii, args.multiples, normal_force=args.force, blade=args.blade,
                             mesh=args.mesh, progress=bar)
        bar.close()
        table = comparison_table(sweep.rows)
        print(table)
        written = [atomic_write_text(out / "pressure_table.md", table + "\n"),
                   atomic_write_text(out / "pressure_table.json",
                                     json.dumps(sweep.rows, indent=2) + "\n")]
        middle = args.multiples[len(args.multiples) // 2]
        for (label, m), field in sweep.fields.items():
            if m == middle and field.penetration > 0.0:
                written.append(save_figure(plot_pressure_annulus(field, sweep.rig.wheel),
                                           out / f"fig7b_{label}.png"))
        folder.finish("completed")
    print(f"mesh {len(sweep.rig.mesh.tetrahedra)} tetrahedra, built in "
          f"{sweep.rig.build_time:.1f} s; hydroelastic modulus {sweep.rig.modulus:.3g} Pa over "
          f"H = {sweep.rig.foundation_depth * 1e3:.2f} mm; tilts x theta_min(R) "
          f"(the plane's x theta_min(1 m) = {math.degrees(sweep.rig.wheel.min_tilt_angle(1.0)):.2f}"
          " deg)")
    print("wrote " + _wrote(folder, written))
    return EXIT_COMPLETED


def cmd_sweep(args) -> int:
    """A parameter sweep: one table row per set, heat maps and a failure map."""
    from drake_grind.outputs import OutputDirError, folder_lock
    from drake_grind.results import prepare_output_dir
    from drake_grind.sweep import SweepSpec, plan_sweep, prepare_sweep_dir

    if not args.vary:
        raise ValueError("--vary: give at least one key=start:stop:num or key=v1,v2,...")
    spec = SweepSpec(args.scenario, list(args.set), list(args.vary), samples=args.samples,
                     sampling=args.sampling, seed=args.seed, engine=args.engine)
    plan = plan_sweep(spec, yes=args.yes, workers=args.workers, scheduler=args.scheduler,
                      executor=args.executor)  # sized, then every set checked, first
    out = Path(args.out) if args.out else Path("grind_out") / f"sweep-{plan.base.name}"
    # A sweep runs in <out>.incomplete (its rows and journal: Ctrl-C or a kill leaves it
    # there, --resume runs the rest there) and becomes <out> when every set has its row
    # (an old <out> of --overwrite stays until then), so a folder named <out> is always a
    # complete sweep.
    incomplete = out.with_name(out.name + ".incomplete")
    out.parent.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        if args.resume:
            work = prepare_sweep_dir(incomplete if incomplete.exists() else out, plan,
                                     resume=True)
        else:
            if out.exists() and not args.overwrite:
                prepare_output_dir(out)  # refuses a folder that holds a run
            if incomplete.exists():
                if not args.overwrite:
                    raise OutputDirError(
                        f"--out {out}: an interrupted sweep is in {incomplete}; the same "
                        "command with --resume runs the rest, --overwrite starts anew")
                shutil.rmtree(incomplete)
            work = prepare_sweep_dir(incomplete, plan)
        return _sweep_into(args, plan, work, out, incomplete)


def _sweep_into(args, plan, work: Path, out: Path, incomplete: Path) -> int:
    """Run the sweep in ``work`` and name its folder by its word: ``out`` when complete,
    ``out.incomplete`` when interrupted."""
    from collections import Counter

    from drake_grind.outputs import replace_folder
    from drake_grind.sweep import run_sweep

    name = plan.base.name
    log.info("%s: %d sets over %s, %s engine", name, plan.size, ", ".join(plan.keys),
             plan.engine)
    bar = Progress(f"sweep {name}", enabled=args.verbosity >= 0)

    def progress(done, failed, total):
        bar.label = f"sweep {name}: {done}/{total} sets, {failed} failed"
        bar(done / total if total else 1.0)

    result = run_sweep(plan, work, executor=args.executor, scheduler=args.scheduler,
                       workers=args.workers, resume=args.resume, fmt=args.format,
                       progress=progress, metrics=args.metric or None)
    bar.close()
    counts = Counter(r.get("outcome") for r in result.rows)
    print(f"{name}: {result.done} of {result.total} sets ({result.resumed} resumed), "
          f"{result.failed} failed, on {result.executor} in {_hms(result.wall_time_s)}")
    print("  outcomes: " + ", ".join(f"{k} {v}" for k, v in counts.most_common()))
    complete = not result.interrupted and result.done == result.total
    final = out if complete else incomplete
    if work != final:
        replace_folder(work, final)
    written = ([result.table] if result.table else []) + list(result.plots)
    print(f"  wrote {', '.join(str(final / Path(p).name) for p in written)}")
    if result.interrupted:
        log.error("drake-grind: sweep %s after %d of %d sets; %s keeps them, the "
                  "same command with --resume runs the rest", result.message, result.done,
                  result.total, final)
        return EXIT_INCOMPLETE
    return _campaign_exit([r.get("status") for r in result.rows],
                          complete=result.done == result.total, strict=args.strict)
