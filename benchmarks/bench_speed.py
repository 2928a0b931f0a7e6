"""The speed of the job and of the cell, beside a baseline tree, in one run.

Measures, each in a fresh process and alternating between this tree and ``--baseline``
(paired runs on the same scenario; medians of ``--repeats``):

1. **job**: ``blade-patch``, one pass over a 100 x 100 mm patch with
   ``compensation.mode=model`` (no tool identification): microseconds of wall time per
   simulated millisecond of the simulation (``metrics["wall_time_s"]``), with the arm
   engine and, where the tree has it, the reduced engine (``engine="reduced"``: no arm
   dynamics, no DiffIK);
2. **cell**: ``arm-position-step``, 3 s, the full cell;
3. **ceiling**: the same arm, plant step and servos with the robot interface (DiffIK at
   the RSI rate) and every other system replaced by constants. The ceiling is measured
   with the interface's QP on every cycle (``closed_form=False``, the interface of the
   baseline), so that a faster interface does not move the reference the cell is
   compared with; this tree's interface (closed form where the QP returns it) is shown
   beside it;

then the ratios (baseline / this tree; cell / ceiling as real-time factors), a 20-pass
estimate (the job's cost per simulated millisecond times the simulated time of the
paper's 20 passes over the full blade patch: approach, dwell, passes, the 19 reversals,
retract) for each engine, and with ``--profile`` this tree's job (both engines) broken
down by system (every Python
callback of ``drake_grind.systems`` timed where it is entered from C++, exclusive of the
callbacks it triggers; the rest is the plant, the framework and the loggers).

    python benchmarks/bench_speed.py [--baseline DIR] [--repeats 3] [--profile] [--quick]
    python benchmarks/bench_speed.py --controllers [--repeats 5]

``--controllers`` times only the bare force controllers (this tree): each shipped law in a
diagram of constant inputs and a 1 kHz logger of its command, simulated 10 s at 1 kHz, the
plain-Python LeafSystem beside its compiled form (C++, ``MakeForceController(...,
connected_inputs=...)``) where it has one, with the largest difference of their logged
commands.

``DIR`` is a source tree of another revision, e.g. ``git worktree add /tmp/base <rev>``;
without it only this tree is measured. The baseline must be a drake_grind tree whose
``drake_grind`` package imports from ``DIR`` (its own dependencies installed here). Times
are reported, never asserted: these machines are shared and noisy (the load average is
printed with the figures).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
JOB_OVERRIDES = ["workpiece.patch_mm=[780, 290, 100, 100]", "compensation.mode=model"]
CELL_DURATION = 3.0
#: The job's metrics printed for each engine (the reduced engine against the arm's).
VALIDATION_KEYS = ("force_mean_N", "force_error_rms_N", "force_fluctuation_max_N",
                   "impact_peak_N", "removed_volume_mm3", "removal_depth_mean_um")


# --------------------------------------------------------------------------------------
# The worker: runs in a fresh process with ``sys.path[0]`` the tree under test. It uses
# only APIs both layouts of the package have (before and after the folder layout).
# --------------------------------------------------------------------------------------

def _import_job():
    try:
        from drake_grind.job.run import run_job
    except ImportError:  # the flat layout of early revisions
        from drake_grind.job import run_job
    return run_job


def _import_cell():
    try:
        from drake_grind.cell import grinding_cell as gc
        from drake_grind.cell.robot_models import add_arm_plant
    except ImportError:
        from drake_grind import cell as gc
        add_arm_plant = gc._add_arm_plant
    return gc, add_arm_plant


def _has_reduced_engine() -> bool:
    import inspect

    return "engine" in inspect.signature(_import_job()).parameters


def _measure_job(quick: bool, engine: str = "arm") -> dict:
    from drake_grind.scenarios import load_scenario

    run_job = _import_job()
    ov = list(JOB_OVERRIDES)
    if quick:
        ov[0] = "workpiece.patch_mm=[780, 290, 50, 50]"
    if engine != "arm" and not _has_reduced_engine():
        return {"us_per_ms": None}
    kwargs = {} if engine == "arm" else {"engine": engine}
    r = run_job(load_scenario("blade-patch", ov), **kwargs)
    t_end = float(r.t[-1])
    m = r.metrics
    return {"sim_s": t_end, "wall_s": float(m["wall_time_s"]),
            "us_per_ms": 1e3 * float(m["wall_time_s"]) / t_end,
            "agreement": {k: float(m[k]) for k in VALIDATION_KEYS if k in m}}


def _simulate(diagram, init, duration: float) -> float:
    from pydrake.systems.analysis import Simulator

    sim = Simulator(diagram)
    init(sim.get_mutable_context())
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(duration)
    return time.perf_counter() - t0


def _ceiling(closed_form: bool):
    import inspect

    import numpy as np
    from pydrake.common.value import AbstractValue
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

    from drake_grind.scenarios import load_scenario

    gc, add_arm_plant = _import_cell()
    scenario = load_scenario("arm-position-step", [f"duration={CELL_DURATION}"])
    builder = DiagramBuilder()
    plant, _, arm = add_arm_plant(builder, scenario)
    plant.Finalize()
    _, X_WT0 = gc.start_pose(scenario)
    q0 = gc.solve_start_configuration(plant, arm, X_WT0)
    kwargs = {}
    if "closed_form" in inspect.signature(gc.make_robot_interface).parameters:
        kwargs["closed_form"] = closed_form
    elif closed_form:
        return None  # this tree's interface has no closed form
    robot = builder.AddSystem(gc.make_robot_interface(plant, arm, q0, scenario.arm, **kwargs))
    nominal = builder.AddSystem(ConstantValueSource(AbstractValue.Make(X_WT0)))
    corr = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(nominal.get_output_port(), robot.get_X_WT_nominal_input_port())
    builder.Connect(corr.get_output_port(), robot.get_correction_T_input_port())
    builder.Connect(robot.get_desired_state_output_port(),
                    plant.get_desired_state_input_port(arm.arm))
    builder.Connect(robot.get_actuation_feedforward_output_port(),
                    plant.get_actuation_input_port(arm.arm))
    diagram = builder.Build()

    def init(context):
        plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)

    return diagram, init


def _measure_cell() -> dict:
    from drake_grind.scenarios import load_scenario

    gc, _ = _import_cell()
    scenario = load_scenario("arm-position-step", [f"duration={CELL_DURATION}"])
    cell = gc.MakeGrindingCell(scenario)
    out = {"cell_us_per_ms": 1e3 * _simulate(cell.diagram, cell.set_initial_state,
                                             CELL_DURATION) / CELL_DURATION}
    for key, closed in (("ceiling_us_per_ms", False), ("ceiling_closed_form_us_per_ms", True)):
        built = _ceiling(closed)
        out[key] = (None if built is None else
                    1e3 * _simulate(*built, CELL_DURATION) / CELL_DURATION)
    return out


def _profile_job(quick: bool, engine: str = "arm") -> dict:
    """This tree's job, the time of each system's Python callbacks (exclusive)."""
    import collections
    import functools
    import importlib
    import inspect
    import pkgutil

    import drake_grind.systems as systems

    spent = collections.Counter()
    stack = []

    def wrap(name, fn):
        @functools.wraps(fn)
        def timed(*a, **k):
            t0 = time.perf_counter()
            stack.append(0.0)
            try:
                return fn(*a, **k)
            finally:
                dt = time.perf_counter() - t0
                inner = stack.pop()
                spent[name] += dt - inner
                if stack:
                    stack[-1] += dt
        return timed

    for info in pkgutil.iter_modules(systems.__path__):
        mod = importlib.import_module(f"drake_grind.systems.{info.name}")
        for cls in [c for c in vars(mod).values()
                    if inspect.isclass(c) and c.__module__ == mod.__name__]:
            for attr, fn in list(vars(cls).items()):
                if inspect.isfunction(fn) and attr.startswith(("_calc", "_update", "_sample")):
                    setattr(cls, attr, wrap(info.name, fn))
    res = _measure_job(quick, engine)
    sim_ms = 1e3 * res["sim_s"]
    res["systems_us_per_ms"] = {k: 1e6 * v / sim_ms for k, v in spent.most_common()}
    return res


def _controller_diagram(controller):
    """``controller`` fed constants (16 N, 10 mm, engaged), its command logged at 1 kHz."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    builder = DiagramBuilder()
    c = builder.AddNamedSystem("controller", controller)
    for port, value in (("force_measured", 16.0), ("position_measured", 0.010),
                        ("engaged", 1.0)):
        if c.HasInputPort(port):
            src = builder.AddSystem(ConstantVectorSource([value]))
            builder.Connect(src.get_output_port(), c.GetInputPort(port))
    log = LogVectorOutput(c.GetOutputPort("position_command"), builder, 1e-3)
    return builder.Build(), log


def _bench_controllers(repeats: int, duration: float = 10.0) -> None:
    """The bare controllers, 10 s at 1 kHz: Python LeafSystem vs compiled (C++)."""
    import numpy as np
    from pydrake.systems.analysis import Simulator

    from drake_grind.config import ControllerConfig
    from drake_grind.systems.force_controller import COMPILED_SYSTEMS, MakeForceController

    print(f"{'us of wall per simulated ms (10 s at 1 kHz)':46s}{'Python':>9s}{'compiled':>10s}"
          f"{'ratio':>8s}  max |command diff| (m)")
    for kind in ("paper-adaptive", "fixed", "rls", "variable-impedance", "pi-force"):
        cfg = ControllerConfig(kind=kind)
        variants = {"Python": lambda cfg=cfg: MakeForceController(cfg, 0.0)}
        if kind in COMPILED_SYSTEMS:
            variants["compiled"] = lambda cfg=cfg: MakeForceController(
                cfg, 0.0, connected_inputs=("engaged",))
        times = {k: [] for k in variants}
        logs = {}
        for _ in range(repeats):
            for name, make in variants.items():
                diagram, log = _controller_diagram(make())
                sim = Simulator(diagram)
                sim.Initialize()
                t0 = time.perf_counter()
                sim.AdvanceTo(duration)
                times[name].append(time.perf_counter() - t0)
                logs[name] = log.FindLog(sim.get_context()).data()[0]
        us = {k: 1e3 * statistics.median(v) / duration for k, v in times.items()}
        comp = us.get("compiled")
        diff = (float(np.max(np.abs(logs["compiled"] - logs["Python"])))
                if comp is not None else None)
        print(f"{kind:46s}{us['Python']:9.1f}{_fmt(comp):>10s}"
              f"{_fmt(None if comp is None else us['Python'] / comp, '.1f'):>8s}  "
              f"{_fmt(diff, '.2g')}")


def _worker(kind: str, quick: bool) -> None:
    result = {"job": lambda: _measure_job(quick), "cell": _measure_cell,
              "job_reduced": lambda: _measure_job(quick, "reduced"),
              "profile": lambda: _profile_job(quick),
              "profile_reduced": lambda: _profile_job(quick, "reduced")}[kind]()
    print("RESULT " + json.dumps(result))


# --------------------------------------------------------------------------------------
# The driver.
# --------------------------------------------------------------------------------------

def _run(tree: Path, kind: str, quick: bool) -> dict:
    code = (f"import sys; sys.path.insert(0, {str(tree)!r}); import drake_grind; "
            f"assert drake_grind.__file__.startswith({str(tree)!r}), drake_grind.__file__; "
            f"sys.path.insert(0, {str(Path(__file__).parent)!r}); import bench_speed; "
            f"bench_speed._worker({kind!r}, {quick!r})")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=str(tree))
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    if p.returncode != 0 or not lines:
        raise RuntimeError(f"{kind} in {tree} failed:\n{p.stderr[-2000:]}")
    return json.loads(lines[-1][len("RESULT "):])


def _median(rows, key):
    vals = [r[key] for r in rows if r.get(key) is not None]
    return statistics.median(vals) if vals else None


def _fmt(x, spec=".1f"):
    return "-" if x is None else format(x, spec)


def _twenty_pass_sim_s() -> float:
    """Simulated time of 20 passes over the full blade patch (this tree's planner)."""
    from drake_grind.job.planning import plan_job
    from drake_grind.job.timing import plan_timing
    from drake_grind.scenarios import load_scenario

    sc = load_scenario("blade-patch", ["passes=20"])
    timing = plan_timing(sc, plan_job(sc))
    ap = sc.approach
    return timing.end_time + 0.2 + (ap.retract_distance / ap.retract_speed
                                    if sc.safety.enabled and ap.retract else 0.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, help="source tree of the revision to compare with")
    ap.add_argument("--repeats", type=int, default=3, help="paired runs of each (median)")
    ap.add_argument("--profile", action="store_true", help="this tree's job by system")
    ap.add_argument("--quick", action="store_true", help="a 50 x 50 mm job patch")
    ap.add_argument("--controllers", action="store_true",
                    help="only the bare controllers, Python vs compiled (this tree)")
    args = ap.parse_args(argv)
    if args.controllers:
        sys.path.insert(0, str(HERE))
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} "
              f"cpus, load average {load}; python {platform.python_version()}")
        _bench_controllers(args.repeats)
        return 0
    sys.path.insert(0, str(HERE))  # the driver's own figures (the 20 passes) from this tree
    trees = {"this": HERE}
    if args.baseline is not None:
        trees = {"baseline": args.baseline.resolve(), "this": HERE}
    kinds = ("job", "job_reduced", "cell")
    rows = {name: {kind: [] for kind in kinds} for name in trees}
    t0 = time.perf_counter()
    for k in range(args.repeats):
        for kind in kinds:
            for name, tree in trees.items():
                rows[name][kind].append(_run(tree, kind, args.quick))
        print(f"  repeat {k + 1}/{args.repeats} done ({time.perf_counter() - t0:.0f} s)",
              file=sys.stderr)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
          f"load average {load}; python {platform.python_version()}")
    print(f"job: blade-patch, {'50 x 50' if args.quick else '100 x 100'} mm, one pass, "
          f"compensation.mode=model; cell: arm-position-step {CELL_DURATION:g} s; "
          f"medians of {args.repeats} paired runs")
    fig = {}
    for name in trees:
        fig[name] = {
            "job": _median(rows[name]["job"], "us_per_ms"),
            "job_reduced": _median(rows[name]["job_reduced"], "us_per_ms"),
            "cell": _median(rows[name]["cell"], "cell_us_per_ms"),
            "ceiling": _median(rows[name]["cell"], "ceiling_us_per_ms"),
            "ceiling_cf": _median(rows[name]["cell"], "ceiling_closed_form_us_per_ms"),
        }
    sim20 = _twenty_pass_sim_s()
    head = f"{'us of wall time per simulated ms':42s}" + "".join(f"{n:>12s}" for n in trees)
    if "baseline" in trees:
        head += f"{'ratio':>10s}"
    print(head)
    print("-" * len(head))

    def line(label, key, ratio=True):
        vals = [fig[n][key] for n in trees]
        s = f"{label:42s}" + "".join(f"{_fmt(v):>12s}" for v in vals)
        if "baseline" in trees and ratio and None not in vals:
            s += f"{vals[0] / vals[1]:>9.2f}x"
        print(s)

    line("job (the simulation), arm engine", "job")
    line("job, reduced engine", "job_reduced", ratio=False)
    line("cell, full", "cell")
    line("ceiling: plant, servos, interface (QP)", "ceiling")
    line("  the same with this tree's interface", "ceiling_cf", ratio=False)
    for n in trees:
        f = fig[n]
        print(f"{n}: cell at {f['ceiling'] / f['cell']:.2f} of its ceiling (target >= 0.5); "
              f"20 passes ({sim20:.0f} s simulated) take about "
              f"{f['job'] * sim20 / 1e3 / 60:.1f} min (arm engine)" +
              ("" if f["job_reduced"] is None else
               f", {f['job_reduced'] * sim20 / 1e3 / 60:.1f} min (reduced engine, "
               f"{f['job'] / f['job_reduced']:.2f}x faster)"))
    arm, red = rows["this"]["job"][-1], rows["this"]["job_reduced"][-1]
    if red.get("agreement"):
        print("this tree's job, arm vs reduced engine: " + "; ".join(
            f"{k} {arm['agreement'][k]:.3f} vs {red['agreement'][k]:.3f}"
            for k in VALIDATION_KEYS if k in red["agreement"]))
    if "baseline" in trees:
        print(f"this cell against the baseline's ceiling (the same plant, servos and QP "
              f"interface as then): {fig['baseline']['ceiling'] / fig['this']['cell']:.2f}")
    if args.profile:
        for kind, label in (("profile", "arm engine"), ("profile_reduced", "reduced engine")):
            prof = _run(HERE, kind, args.quick)
            total = prof["us_per_ms"]
            py = sum(prof["systems_us_per_ms"].values())
            print(f"\nprofile of this tree's job, {label} (instrumented: {total:.0f} us/ms "
                  "in all)")
            for name, us in prof["systems_us_per_ms"].items():
                print(f"  {us:7.1f} us/ms  systems/{name}.py")
            rest = ("the plant step, the framework, the loggers (C++)" if kind == "profile"
                    else "the framework and the loggers (C++; no plant)")
            print(f"  {total - py:7.1f} us/ms  {rest}")
    print(f"benchmark wall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
