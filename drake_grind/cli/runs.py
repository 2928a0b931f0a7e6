"""``drake-grind run`` and ``drake-grind simulate``: one run into its folder."""

from __future__ import annotations

from pathlib import Path

from drake_grind.cli.common import (
    Progress,
    _check_html,
    _exit_code,
    _job_summary,
    _summary,
    _wall_time_note,
    _warn_incomplete,
    _warnings,
    log,
)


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
