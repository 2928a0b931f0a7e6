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
              plots: bool = True, engine: str = "arm"):
    """Run one scenario of any kind and write its outputs into the folder ``out``;
    returns ``(result, files written)``."""
    from drake_grind.config import ArmScenario, JobScenario
    from drake_grind.results import write_result

    if isinstance(scenario, JobScenario):
        return _run_job(scenario, out, fmt, meshcat_html, quiet=quiet, plots=plots,
                        engine=engine)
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
    if meshcat_html and Path(meshcat_html).is_file():
        written.append(Path(meshcat_html))
    return result, written


def _run_job(scenario, out: Path, fmt: str, meshcat_html, quiet: bool = False,
             plots: bool = True, engine: str = "arm"):
    from drake_grind.job.run import run_job
    from drake_grind.results import write_result

    _warnings(scenario)
    log.info("%s: planning the path and building the cell", scenario.name)
    ident = Progress(f"{scenario.name}: identifying the tool", enabled=not quiet)
    bar = Progress(f"{scenario.name}: grinding", enabled=not quiet)
    result = run_job(scenario, progress=bar, meshcat_html=meshcat_html,
                     identification_progress=ident, engine=engine)
    ident.close()
    bar.close()
    written = write_result(result, out, fmt=fmt, plots=plots)
    if meshcat_html and Path(meshcat_html).is_file():
        written.append(Path(meshcat_html))
    return result, written


def _report(scenario, result, written) -> None:
    """The run's summary and its files on stdout (also with -q), a line on stderr if it
    did not complete."""
    from drake_grind.config import JobScenario

    if isinstance(scenario, JobScenario):
        print(f"{scenario.name}: {result.metrics.get('status', 'completed')}")
        print(_job_summary(result.metrics))
    else:
        print(_summary(scenario.name, result.metrics))
    print(f"  wrote {', '.join(str(p) for p in written)}")
    _warn_incomplete(result)


def _run_into(scenario, out: Path, args, *, html_name=None, html=None,
              engine: str = "arm") -> int:
    """One run into the destination ``out`` through a temporary folder (see
    :func:`drake_grind.outputs.run_folder`); returns the exit status."""
    from drake_grind.results import run_folder

    with run_folder(out, overwrite=args.overwrite) as folder:
        if html_name is not None:
            html = folder.path / html_name
        result, written = _simulate(scenario, folder.path, args.format, meshcat_html=html,
                                    quiet=args.verbosity < 0, plots=not args.no_plots,
                                    engine=engine)
        folder.finish(result.metrics.get("status", "completed"))
        written = [folder.final(p) if folder.path in Path(p).parents else p
                   for p in written]
    _report(scenario, result, written)
    return _exit_code(result.metrics)


# ----------------------------------------------------------------------------------
# Commands.
# ----------------------------------------------------------------------------------

def cmd_run(args) -> int:
    """The main job: the blade-patch scenario (or another job scenario)."""
    from drake_grind.config import JobScenario
    from drake_grind.scenarios import load_scenario

    overrides = list(args.set)
    if args.passes is not None:
        overrides.append(f"passes={args.passes}")
    scenario = load_scenario(args.scenario, overrides)
    if not isinstance(scenario, JobScenario):
        raise ValueError(f"'{args.scenario}' is not a job scenario (kind: job); use "
                         "`drake-grind simulate` for it")
    reduced = args.engine == "reduced"
    if reduced and not args.no_meshcat:
        log.info("--engine reduced: no Meshcat replay (there is no arm to show)")
    return _run_into(scenario, Path(args.out) / scenario.name, args,
                     html_name=None if args.no_meshcat or reduced else "replay.html",
                     engine=args.engine)


def cmd_simulate(args) -> int:
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    out = Path(args.out) if args.out else Path("grind_out") / scenario.name
    return _run_into(scenario, out, args, html=_check_html(args.meshcat_html))
