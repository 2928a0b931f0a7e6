"""Real-time factor of the grinding cell against the ceiling of its design.

Runs, in one process and side by side:

1. the full ``arm-position-step`` cell (plant, F/T sensor, compensator,
   accelerometer, adaptive controller, target, robot interface, contact, loggers);
2. the ceiling: the same arm, plant step and inner loop (the ``RobotInterface``
   DiffIK at the RSI rate), with every other project system replaced by constant
   inputs (a fixed nominal pose and a zero correction).

Prints the wall time, real-time factor and the ratio full / ceiling, then a
profile of the full cell (top functions by own time). Not a test: these
machines are shared and timings are noisy.

    python benchmarks/bench_cell.py [--duration 3] [--repeats 2] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import platform
import pstats
import time

import numpy as np
import pydrake
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from drake_grind.cell.grinding_cell import (
    MakeGrindingCell,
    make_robot_interface,
    solve_start_configuration,
    start_pose,
)
from drake_grind.cell.robot_models import add_arm_plant
from drake_grind.scenarios import load_scenario


def build_ceiling(scenario):
    builder = DiagramBuilder()
    plant, _, arm = add_arm_plant(builder, scenario)
    plant.Finalize()
    _, X_WT0 = start_pose(scenario)
    q0 = solve_start_configuration(plant, arm, X_WT0)
    robot = builder.AddSystem(make_robot_interface(plant, arm, q0, scenario.arm))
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


def run(diagram, init, duration):
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    init(ctx)
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(duration)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--profile", action="store_true", help="print a cProfile of the cell")
    args = ap.parse_args()
    scenario = load_scenario("arm-position-step", [f"duration={args.duration}"])
    cell = MakeGrindingCell(scenario)
    ceiling, ceiling_init = build_ceiling(scenario)
    full = [run(cell.diagram, cell.set_initial_state, args.duration) for _ in range(args.repeats)]
    ceil = [run(ceiling, ceiling_init, args.duration) for _ in range(args.repeats)]
    wf, wc = min(full), min(ceil)
    print(f"machine: {platform.machine()}, python {platform.python_version()}, "
          f"drake {pydrake.__version__ if hasattr(pydrake, '__version__') else '?'}")
    print(f"scenario arm-position-step, {args.duration:g} s simulated, best of {args.repeats}")
    print(f"{'':34s}{'full cell':>12s}{'ceiling':>12s}")
    print(f"{'wall time (s)':34s}{wf:12.3f}{wc:12.3f}")
    print(f"{'real-time factor':34s}{args.duration / wf:12.2f}{args.duration / wc:12.2f}")
    print(f"{'us per simulated 1 ms':34s}{1e3 * wf / args.duration:12.1f}"
          f"{1e3 * wc / args.duration:12.1f}")
    print(f"ratio full / ceiling (real-time factors) = {wc / wf:.2f}  (target >= 0.5)")
    if args.profile:
        sim = Simulator(cell.diagram)
        ctx = sim.get_mutable_context()
        cell.set_initial_state(ctx)
        sim.Initialize()
        pr = cProfile.Profile()
        pr.enable()
        sim.AdvanceTo(min(args.duration, 2.0))
        pr.disable()
        pstats.Stats(pr).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
