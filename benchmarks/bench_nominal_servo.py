"""The 1 kHz costs of the trajectory manager's nominal pose and of the reduced engine's servo.

CPU time (``time.process_time``, less disturbed than wall time on a shared machine; the
best of ``--repeats``), in microseconds:

1. **nominal pose** a controller step along the blade-patch job's timed path (60 x 40 mm
   patch): :meth:`PathTiming.pose` with its 3 x 4 rows (what the manager computed every
   step before) against :class:`SampledNominal` (the table made a block at a time);
2. **servo step**: the :class:`ToolPoseServo`'s three 1 kHz outputs (body poses,
   velocities, reaction forces) evaluated once each at a new time, as its readers do;
3. **list conversion**: one ``Eval`` of a plant-sized list (11 bodies) converted from C++
   to Python, what every reader pays per port and step whatever the servo does.

    python benchmarks/bench_nominal_servo.py [--repeats 5]

Times are reported, never asserted (the load average is printed with them).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _best(fn, n: int, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return 1e6 * best / n


def _nominal(repeats: int) -> tuple[float, float]:
    from drake_grind.job.grinding_job import MakeGrindingJob
    from drake_grind.scenarios import load_scenario
    from drake_grind.systems.trajectory_manager import SampledNominal

    sc = load_scenario("blade-patch", ["workpiece.patch_mm=[780, 290, 60, 40]",
                                       "compensation.mode=model"])
    cell, _ = MakeGrindingJob(sc, engine="reduced")
    timing = cell.subsystem("target").timing
    h = sc.controller.period
    ks = range(int(timing.start_time / h) + 1, int(timing.end_time / h))

    def table():
        nominal = SampledNominal(timing, h)
        for k in ks:
            nominal.rows(k * h)

    before = _best(lambda: [timing.pose(k * h).GetAsMatrix34().tolist() for k in ks],
                   len(ks), repeats)
    return before, _best(table, len(ks), repeats)


def _servo(repeats: int) -> tuple[float, float]:
    from pydrake.common.value import AbstractValue
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_grind.models.gravity import ToolGravityModel
    from drake_grind.systems.tool_pose_servo import ToolPoseServo

    X0 = RigidTransform(RollPitchYaw(0.1, 3.0, 0.2), [0.8, 0.1, 0.5])
    servo = ToolPoseServo(X0, RigidTransform([0.0, 0.0, 0.2]), tool_body_index=10,
                          measuring_joint_index=9, num_bodies=11, num_joints=10,
                          gravity=ToolGravityModel(weight=30.0, com_S=(0.0, 0.0, 0.1)),
                          period=0.004, max_correction_m=1e-4, max_acceleration=1.0)
    ctx = servo.CreateDefaultContext()
    servo.get_X_WT_nominal_input_port().FixValue(ctx, X0)
    servo.get_correction_T_input_port().FixValue(ctx, np.zeros(3))
    servo.get_applied_spatial_force_input_port().FixValue(ctx, [])
    ports = [servo.get_body_poses_output_port(), servo.get_body_spatial_velocities_output_port(),
             servo.get_reaction_forces_output_port()]
    n = 5000

    def step():
        for k in range(n):
            ctx.SetTime(1e-3 * k)
            for port in ports:
                port.Eval(ctx)

    value = AbstractValue.Make([RigidTransform()] * 11)
    return _best(step, n, repeats), _best(lambda: [value.get_value() for _ in range(n)], n,
                                          repeats)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs of each (the best is kept)")
    args = ap.parse_args(argv)
    before, after = _nominal(args.repeats)
    servo, conversion = _servo(args.repeats)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average {load}; CPU microseconds, best of {args.repeats}")
    print(f"nominal pose a step: PathTiming.pose {before:.1f}, SampledNominal {after:.1f} "
          f"({before / after:.1f}x)")
    print(f"servo step (3 outputs, each converted back as a reader gets it): {servo:.1f}")
    print(f"one reader's Eval of an 11-body pose list (C++ to Python): {conversion:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
