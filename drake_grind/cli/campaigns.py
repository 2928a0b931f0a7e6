"""The campaigns: ``experiment``, ``paper``, ``faults``, ``compare``, ``sweep``, and the
``pressure`` table: many runs, one table."""

from __future__ import annotations

import json
from pathlib import Path

from drake_grind.cli.common import (
    EXIT_COMPLETED,
    EXIT_INCOMPLETE,
    PAPER_SCENARIOS,
    REQUIREMENT_S,
    Progress,
    _fmt,
    _hms,
    _set_exit,
    _set_progress,
    _SetProgress,
    log,
)
from drake_grind.cli.runs import _simulate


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
