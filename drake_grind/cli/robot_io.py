"""``drake-grind export``, ``replay-log`` and ``calibrate``: thin commands over
:mod:`drake_grind.io` and :mod:`drake_grind.replay`."""

from __future__ import annotations

from pathlib import Path

from drake_grind.cli.common import EXIT_COMPLETED, _exit_code, _summary

__all__ = ["cmd_export", "cmd_replay_log", "cmd_calibrate"]


def cmd_export(args) -> int:
    """The job as a robot program or controller parameters
    (:func:`drake_grind.io.export.export_job`)."""
    from drake_grind.io.export import export_job, load_job_scenario

    scenario = load_job_scenario(args.source, args.set)
    program, files = export_job(scenario, args.format, args.out, blend_mm=args.blend_mm)
    print(f"{program.name}: {program.n_points} points, {program.t[-1]:.2f} s, "
          f"F_d = {scenario.controller.f_d:g} N -> " + ", ".join(str(f) for f in files))
    return EXIT_COMPLETED


def cmd_replay_log(args) -> int:
    """A recorded log through the compensator, supervisor and controller
    (:func:`drake_grind.replay.replay_log.replay_log`), written as a run's folder."""
    from drake_grind.io.logs import read_log
    from drake_grind.replay.calibration import read_tool_yaml
    from drake_grind.replay.replay_log import replay_log
    from drake_grind.results import run_folder, write_result
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    out = Path(args.out or f"grind_out/replay-{Path(args.log).stem}")
    tool = read_tool_yaml(args.tool) if args.tool else None
    log = read_log(args.log, args.map)
    with run_folder(out, overwrite=args.overwrite) as folder:
        result = replay_log(log, scenario, tool=tool)
        write_result(result, folder.path, fmt=args.format, plots=not args.no_plots)
        folder.finish(result.metrics.get("status", "completed") if result.completed
                      else f"incomplete: {result.error}")
    print(_summary(f"replay of {args.log}", result.metrics))
    print(f"-> {folder.destination}")
    return _exit_code(result.metrics)


def cmd_calibrate(args) -> int:
    """The model from a log (:func:`drake_grind.replay.calibration.calibrate`): writes
    ``scenario.yaml`` (calibrated), ``calibration.json`` and, when the log has static
    poses, ``tool.yaml``."""
    from drake_grind.io.logs import check_log, read_log
    from drake_grind.outputs import atomic_write_text
    from drake_grind.replay.calibration import calibrate, read_heights, read_tool_yaml, tool_yaml
    from drake_grind.results import run_folder, write_json
    from drake_grind.scenarios import load_scenario, scenario_to_yaml

    scenario = load_scenario(args.scenario, args.set)
    out = Path(args.out or f"grind_out/calibrate-{Path(args.log).stem}")
    given = [a for a in ("before", "after", "duration", "area_mm2") if getattr(args, a)]
    if given and len(given) < 4:
        raise ValueError("the Preston fit needs --before, --after, --duration and --area-mm2 "
                         f"(got only {', '.join('--' + g.replace('_', '-') for g in given)})")
    preston = None
    if given:
        preston = {"before": read_heights(args.before), "after": read_heights(args.after),
                   "duration": args.duration, "area": 1e-6 * args.area_mm2}
    log = read_log(args.log, args.map)
    check_log(log, f_d=scenario.controller.f_d, period=scenario.controller.period)
    tool = read_tool_yaml(args.tool) if args.tool else None
    with run_folder(out, overwrite=args.overwrite) as folder:
        report, overrides, ident = calibrate(log, scenario, tool=tool,
                                             threshold=args.threshold, preston=preston)
        calibrated = load_scenario(args.scenario, list(args.set) + overrides)
        d = folder.path
        atomic_write_text(d / "scenario.yaml", scenario_to_yaml(calibrated))
        if ident is not None:
            atomic_write_text(d / "tool.yaml", tool_yaml(*ident))
        write_json(d / "calibration.json", {"log": str(args.log), "scenario": args.scenario,
                                            "set": overrides, **report})
        folder.finish("completed")
    for k, v in report.items():
        if isinstance(v, dict):
            print(f"{k}: {v['value']:.6g} ({100 * v['level']:g} % interval "
                  f"{v['low']:.6g} to {v['high']:.6g})")
        else:
            print(f"{k}: {v}")
    print(f"-> {folder.destination}")
    return EXIT_COMPLETED
