"""The ``drake-grind`` command line.

::

    drake-grind run [--passes N]             # main job: the blade-patch grinding job
    drake-grind experiment                   # constant force at 4/8/12/16 N, adaptive vs fixed
    drake-grind paper                        # the paper's Section 3.4 simulations vs 0.5 s
    drake-grind pressure [--out DIR]         # Fig. 7b: hydroelastic pressure vs the sector
    drake-grind simulate SCENARIO [--out DIR] [--set key=value ...] [--meshcat-html FILE]
    drake-grind show SCENARIO [--set ...]    # the fully resolved YAML: every key you can --set
    drake-grind list                         # shipped scenarios

Errors are reported as one line on stderr (exit status 2), not a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

#: The paper's requirement (Section 3.4): back at F_d within 0.5 s after a change.
REQUIREMENT_S = 0.5
PAPER_SCENARIOS = ("position-step", "stiffness-step")


class _ProgressBar:
    """A one-line text progress bar on stderr (silent when stderr is not a terminal)."""

    def __init__(self, label: str, width: int = 30, stream=None):
        self.label, self.width = label, width
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last = -1

    def __call__(self, fraction: float) -> None:
        pct = int(100 * fraction)
        if pct == self._last:
            return
        self._last = pct
        n = int(self.width * fraction)
        line = f"\r{self.label} [{'#' * n}{'.' * (self.width - n)}] {pct:3d}%"
        if self.tty:
            self.stream.write(line)
            if fraction >= 1.0:
                self.stream.write("\n")
            self.stream.flush()


def _fmt(x, unit="", digits=3):
    if x is None:
        return "not settled" if unit == "s" else "n/a"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"


def _write_outputs(result, out: Path, fmt: str, diagram=None) -> list[Path]:
    from drake_grind.plotting import plot_cell_result, plot_line_result
    from drake_grind.scenarios import scenario_to_yaml

    out.mkdir(parents=True, exist_ok=True)
    written = []
    is_cell = hasattr(result, "wrench_raw")
    fig = plot_cell_result(result) if is_cell else plot_line_result(result)
    png = out / "response.png"
    fig.savefig(png, dpi=110)
    written.append(png)
    if fmt == "npz":
        import numpy as np

        sig = out / "signals.npz"
        np.savez(sig, **result.arrays())
    else:
        sig = out / "signals.csv"
        result.save_csv(sig)
    written.append(sig)
    (out / "scenario.yaml").write_text(scenario_to_yaml(result.scenario))
    written.append(out / "scenario.yaml")
    mj = out / "metrics.json"
    mj.write_text(json.dumps(result.metrics, indent=2) + "\n")
    written.append(mj)
    if diagram is not None:
        from drake_grind.cell.grinding_cell import diagram_graphviz

        written += diagram_graphviz(diagram, out / "diagram")
    return written


def _summary(name: str, m: dict) -> str:
    has_step = m.get("peak_force_after_step_N") is not None
    lines = [
        f"{name}: {'completed' if m.get('completed', True) else 'INCOMPLETE'}",
        f"  first contact at {_fmt(m.get('t_first_contact_s'), 's')}, "
        f"impact peak {_fmt(m.get('peak_force_N'), 'N')}",
        f"  settling (±band of F_d) after contact {_fmt(m.get('settling_time_contact_s'), 's')}, "
        f"after step "
        f"{_fmt(m.get('settling_time_step_s'), 's') if has_step else 'n/a (no step)'}",
        f"  steady-state error {_fmt(m.get('steady_state_error_N'), 'N')}, "
        f"k^_e = {_fmt(m.get('k_e_hat_final_N_per_m'), 'N/m', 6)}, "
        f"x^_e = {_fmt(m.get('x_e_hat_final_m'), 'm', 5)}, "
        f"contact lost: {_fmt(m.get('contact_lost'))}",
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


def _simulate(source: str, overrides, out: Path | None, fmt: str, quiet: bool = False,
              meshcat_html: str | None = None):
    from drake_grind.config import ArmScenario
    from drake_grind.line.simulation import simulate_line
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(source, overrides)
    out = out or Path("grind_out") / scenario.name
    bar = None if quiet else _ProgressBar(scenario.name)
    diagram = None
    from drake_grind.config import JobScenario

    if isinstance(scenario, JobScenario):
        return _run_job(scenario, out, fmt, meshcat_html, quiet=quiet)
    if isinstance(scenario, ArmScenario):
        from drake_grind.cell.grinding_cell import MakeGrindingCell
        from drake_grind.cell.simulation import simulate_cell

        meshcat = None
        if meshcat_html:
            from pydrake.geometry import Meshcat

            meshcat = Meshcat()
        cell = MakeGrindingCell(scenario, meshcat=meshcat)
        diagram = cell.diagram
        result = simulate_cell(scenario, progress=bar, cell=cell, meshcat_html=meshcat_html)
    else:
        if meshcat_html:
            raise ValueError("--meshcat-html needs an arm scenario (kind: arm); "
                             f"'{scenario.name}' is a 1-D scenario")
        result = simulate_line(scenario, progress=bar)
    written = _write_outputs(result, out, fmt, diagram)
    if meshcat_html:
        written.append(Path(meshcat_html))
    if not quiet:
        print(_summary(scenario.name, result.metrics))
        print(f"  wrote {', '.join(str(p) for p in written)}")
    if not result.completed:
        print(f"drake-grind: warning: {result.error}; outputs hold the partial run",
              file=sys.stderr)
    return result


def _job_summary(m: dict) -> str:
    def f(key, unit="", digits=3):
        return _fmt(m.get(key), unit, digits)

    return "\n".join([
        f"  path {f('path_length_m', 'm')} over {m.get('taught_points')} taught points "
        f"(coverage {f('path_coverage')}), {m.get('passes')} pass(es), "
        f"grinding time {f('grinding_time_s', 's')}",
        f"  force: mean {f('force_mean_N', 'N')}, max fluctuation "
        f"{f('force_fluctuation_max_N', 'N')} ({f('force_fluctuation_pct', '%')}), "
        f"RMS error {f('force_error_rms_N', 'N')}",
        f"  removal: mean depth {f('removal_depth_mean_um', 'um')} "
        f"(std {f('removal_depth_std_um', 'um')}), residual marks "
        f"{f('initial_mark_height_um', 'um')} -> {f('residual_mark_height_um', 'um')}, "
        f"efficiency {f('efficiency_cm2_per_s', 'cm2/s')}",
        f"  real-time factor {f('real_time_factor', 'x')}",
    ])


def _run_job(scenario, out: Path, fmt: str, meshcat_html, quiet: bool = False):
    from drake_grind.job.outputs import write_job_outputs
    from drake_grind.job.run import run_job

    bar = None if quiet else _ProgressBar(scenario.name)
    if not quiet:
        print(f"{scenario.name}: planning, identifying the tool and building the cell ...",
              file=sys.stderr)
    result = run_job(scenario, progress=bar, meshcat_html=meshcat_html)
    written = write_job_outputs(result, out, fmt=fmt)
    if meshcat_html:
        written.append(Path(meshcat_html))
    if not quiet:
        state = "completed" if result.completed else f"INCOMPLETE ({result.error})"
        print(f"{scenario.name}: {state}")
        print(_job_summary(result.metrics))
        print(f"  wrote {', '.join(str(p) for p in written)}")
    if not result.completed:
        print(f"drake-grind: warning: {result.error}; outputs hold the partial run",
              file=sys.stderr)
    return result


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
    out = Path(args.out) / scenario.name
    html = None if args.no_meshcat else str(out / "replay.html")
    out.mkdir(parents=True, exist_ok=True)
    result = _run_job(scenario, out, args.format, html)
    return 0 if result.completed else 1


def cmd_experiment(args) -> int:
    """Constant-force experiment: adaptive vs fixed impedance beside the paper's figures."""
    from drake_grind.job.experiment import experiment_table, run_experiment
    from drake_grind.scenarios import load_scenario

    scenario = load_scenario(args.scenario, args.set)
    bar = {}

    def progress(label, x):
        if label not in bar:
            bar[label] = _ProgressBar(label)
        bar[label](x)

    print(f"{scenario.name}: {len(args.forces)} forces x 2 controllers, "
          f"{scenario.passes} pass(es) each ...", file=sys.stderr)
    rows = run_experiment(scenario, args.forces, progress=progress)
    table = experiment_table(rows)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "experiment.json").write_text(json.dumps(rows, indent=2) + "\n")
    (out / "experiment.txt").write_text(table + "\n")
    print(f"wrote {out / 'experiment.json'} and {out / 'experiment.txt'}")
    return 0


def cmd_simulate(args) -> int:
    result = _simulate(args.scenario, args.set, Path(args.out) if args.out else None,
                       args.format, meshcat_html=args.meshcat_html)
    return 0 if result.completed else 1


def cmd_show(args) -> int:
    from drake_grind.scenarios import load_scenario, scenario_to_yaml

    print(scenario_to_yaml(load_scenario(args.scenario, args.set)), end="")
    return 0


def cmd_list(args) -> int:
    from drake_grind.scenarios import load_scenario, shipped_scenarios

    for name in shipped_scenarios():
        print(f"{name:20s} {load_scenario(name).description}")
    return 0


def cmd_paper(args) -> int:
    out = Path(args.out)
    rows = []
    for name in PAPER_SCENARIOS:
        result = _simulate(name, args.set, out / name, args.format, quiet=False)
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
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(table, indent=2) + "\n")
    print(f"\nwrote {out / 'summary.json'} and one folder per scenario in {out}")
    return 0 if all_ok else 1


def cmd_pressure(args) -> int:
    """Paper Fig. 7b: hydroelastic pressure under the tilted wheel against the Fig. 8 sector."""
    import math

    from drake_grind.cell.contact_pressure import sector_sweep
    from drake_grind.models.pressure_field import comparison_table, plot_pressure_annulus

    radii = [r * 1e-3 for r in args.radii]
    bar = _ProgressBar("pressure")
    sweep = sector_sweep(radii, args.multiples, normal_force=args.force, blade=args.blade,
                         mesh=args.mesh, progress=bar)
    table = comparison_table(sweep.rows)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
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
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="drake-grind",
        description="Robotic constant-force grinding with adaptive impedance control (Drake).")
    sub = p.add_subparsers(dest="command", required=True)

    def add_set(sp):
        sp.add_argument("--set", action="append", default=[], metavar="dotted.key=value",
                        help="override a scenario key (see `drake-grind show`); repeatable")

    r = sub.add_parser("run", help="main job: the blade-patch grinding job through the arm")
    r.add_argument("scenario", nargs="?", default="blade-patch",
                   help="a job scenario (default: blade-patch)")
    r.add_argument("--passes", type=int, help="passes over the path (the paper used 20)")
    r.add_argument("--out", default="grind_out", help="output folder (default: grind_out)")
    r.add_argument("--format", choices=("csv", "npz"), default="csv")
    r.add_argument("--no-meshcat", action="store_true", help="skip the Meshcat HTML replay")
    add_set(r)
    r.set_defaults(func=cmd_run)

    e = sub.add_parser("experiment",
                       help="constant-force experiment: 4/8/12/16 N, adaptive vs fixed")
    e.add_argument("scenario", nargs="?", default="blade-patch")
    e.add_argument("--forces", type=float, nargs="+", default=[4.0, 8.0, 12.0, 16.0],
                   metavar="N", help="target forces, N")
    e.add_argument("--out", default="grind_out/experiment", help="output folder")
    add_set(e)
    e.set_defaults(func=cmd_experiment)

    pp = sub.add_parser("paper", help="the paper's two Section 3.4 simulations (1-D)")
    pp.add_argument("--out", default="grind_out/paper", help="output folder")
    pp.add_argument("--format", choices=("csv", "npz"), default="csv")
    add_set(pp)
    pp.set_defaults(func=cmd_paper)

    pr_help = ("paper Fig. 7b: hydroelastic contact pressure under the tilted wheel vs the "
               "Fig. 8 sector, as a table and plots")
    pr = sub.add_parser("pressure", help=pr_help, description=pr_help)
    pr.add_argument("--out", default="grind_out/pressure", help="output folder")
    pr.add_argument("--radii", type=float, nargs="+", default=[200, 300, 500, 1000, float("inf")],
                    metavar="MM", help="concave radii, mm ('inf' for the plane)")
    pr.add_argument("--multiples", type=float, nargs="+", default=[0, 0.5, 1, 2, 4],
                    metavar="M", help="tilts as multiples of theta_min(R)")
    pr.add_argument("--force", type=float, default=16.0, help="normal force, N (default 16)")
    pr.add_argument("--mesh", choices=("coarse", "default", "fine"), default="default",
                    help="resolution of the wheel's mesh (default: 156 k tetrahedra, 1 deg)")
    pr.add_argument("--blade", action="store_true", help="add the blade's paper patch")
    pr.set_defaults(func=cmd_pressure)

    s = sub.add_parser("simulate", help="simulate one scenario and write plots, signals, metrics")
    s.add_argument("scenario", help="shipped scenario name or YAML path")
    s.add_argument("--out", help="output folder (default: grind_out/<name>)")
    s.add_argument("--format", choices=("csv", "npz"), default="csv")
    s.add_argument("--meshcat-html", metavar="FILE",
                   help="arm scenarios: save a Meshcat replay as one standalone HTML file")
    add_set(s)
    s.set_defaults(func=cmd_simulate)

    sh = sub.add_parser("show", help="print the fully resolved scenario YAML")
    sh.add_argument("scenario")
    add_set(sh)
    sh.set_defaults(func=cmd_show)

    ls = sub.add_parser("list", help="list the shipped scenarios")
    ls.set_defaults(func=cmd_list)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("drake-grind: interrupted", file=sys.stderr)
        return 130
    except (ValueError, RuntimeError, OSError) as e:
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        print(f"drake-grind: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
