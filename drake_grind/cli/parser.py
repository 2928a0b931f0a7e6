"""The argument parser of ``drake-grind``: every command, its options and examples."""

from __future__ import annotations

import argparse
import textwrap

from drake_grind.cli.campaigns import (
    cmd_compare,
    cmd_experiment,
    cmd_faults,
    cmd_paper,
    cmd_pressure,
    cmd_sweep,
)
from drake_grind.cli.common import EXIT_STATUS_HELP
from drake_grind.cli.info import cmd_list, cmd_show
from drake_grind.cli.robot_io import cmd_calibrate, cmd_export, cmd_replay_log
from drake_grind.cli.runs import cmd_run, cmd_simulate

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
  drake-grind run --passes 20 --engine reduced      # the same without the arm's dynamics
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
  drake-grind sweep blade-patch --engine reduced --set passes=2 \\
      --vary controller.f_d=8,12,16 --vary path.feed_speed=0.05,0.07,0.09
  drake-grind sweep position-step --vary environment.k_e=5e3:4e4:8 --resume""",
    "pressure": """examples:
  drake-grind pressure                              # 200 mm to a plane, 0 to 4 theta_min
  drake-grind pressure --radii 500 inf --multiples 0 1 --mesh coarse""",
}


def build_parser() -> argparse.ArgumentParser:
    from drake_grind import __version__

    p = argparse.ArgumentParser(
        prog="drake-grind",
        description="Robotic constant-force grinding with adaptive impedance control (Drake): "
                    "the paper's 1-D loop, the grinding cell through a KR 16 arm, and the "
                    "blade-patch grinding job.",
        epilog=EXIT_STATUS_HELP)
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
                              epilog=_EXAMPLES[name] + "\n\n" + textwrap.fill(
                                  EXIT_STATUS_HELP, 88),
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    def add_set(sp):
        sp.add_argument("--set", action="append", default=[], metavar="dotted.key=value",
                        help="override a scenario key (see `drake-grind show`); repeatable")

    def add_out(sp, default, what="output folder"):
        sp.add_argument("--out", default=default, metavar="DIR",
                        help=f"{what} (default: {default})" if default else what)
        sp.add_argument("--overwrite", action="store_true",
                        help="replace a previous run in that folder, once the new one has "
                             "ended (until then the old one is kept)")

    def add_strict(sp):
        sp.add_argument("--strict", action="store_true",
                        help="exit 1 if a row failed, 3 if the supervisor stopped a row "
                             "(default: 0 once the table is complete)")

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
    r.add_argument("--engine", choices=("arm", "reduced"), default="arm",
                   help="arm: the KR 16's dynamics and DiffIK (the reference, default); "
                        "reduced: the TCP exactly on its corrected path, same sensor, "
                        "controller, supervisor, contact and removal (about 1.3x faster; "
                        "no replay)")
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
    add_strict(e)
    e.set_defaults(func=cmd_experiment)

    pp = parser("paper", "the paper's two Section 3.4 simulations (1-D) against its 0.5 s claim")
    add_out(pp, "grind_out/paper")
    add_format(pp)
    add_set(pp)
    add_strict(pp)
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
    add_strict(fa)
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
    sw.add_argument("--engine", choices=("batch", "drake", "reduced"),
                    help="batch: the vectorised 1-D loop, all sets at once (default for 1-D "
                         "scenarios); drake: one Drake run per set (cell and job scenarios; "
                         "a job through the arm); reduced: one job a set on the reduced job "
                         "engine (run --engine reduced: no arm dynamics), job scenarios only")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="run the Drake sets on this Dask cluster (tcp://host:8786); "
                         "default: a local cluster of this machine's cores")
    sw.add_argument("--yes", action="store_true",
                    help="run a large sweep (over 1,000,000 sets, 4 h estimated or 2 GB of "
                         "rows) without being asked; above 10,000,000 sets it is refused")
    sw.add_argument("--executor", choices=("auto", "dask", "processes"), default="auto",
                    help="local workers for the Drake engines (drake, reduced): Dask if "
                         "installed (auto), or plain local processes")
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
    add_strict(sw)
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
    add_strict(co)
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
    ex.add_argument("--blend-mm", type=float, default=None, metavar="MM",
                    help="approximation distance at the path's points, mm (default: the "
                         "scenario's path.blend_zone_mm, at most 50)")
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
