"""Per-call cost of the F/T sensor, the gravity compensator and the robot interface, each
beside the other implementation the package keeps of it, in one run, with a check that
their outputs agree.

The pairs (A, B), both in this tree:

- ``FTSensorPython`` (the plain-Python law, the faulted path and the reference) and
  ``FTSensor`` (fault-free: the C++ reader, accelerometer and instrument law);
- ``GravityCompensatorPython`` and ``GravityCompensator`` (a ``SymbolicVectorSystem``);
- ``RobotInterface(closed_form=False)`` (the DiffIK QP on every cycle) and
  ``RobotInterface`` (the closed-form step where it applies, the QP otherwise).

Each is built alone, with the same constructor arguments and fixed inputs, and started
from the same state: those of the small blade-patch job
(``workpiece.patch_mm=[800, 300, 60, 40]``, ``compensation.mode=model``) simulated to
``--at`` seconds (in contact, moving along the path). One call is what the cell does with
the system in one of its periods:

- sensor, per 1 ms sample: the periodic update, then each output the cell reads
  (``wrench_measured``, ``saturated``, ``sample_counter``, ``acceleration_S``);
- compensator, per 1 ms sample: a new reading, then ``wrench_compensated`` and
  ``normal_force``;
- interface, per 4 ms RSI cycle: the update, then its four outputs; and
  ``desired_state`` alone at a new time (the plant reads it every 1 ms step; the same
  callback with either step, so it is timed for B alone).

A call includes Drake's dispatch and this harness's own steps (setting the state or an
input: the same on both sides), so the ratios understate the gain in the callbacks
themselves. A and B are timed alternately, ``--repeats`` times ``--calls`` calls, and the
median per call is printed with the ratio A / B. Then both run the same calls from the
same state and the largest difference of their outputs is printed.

With ``--job`` (default) the small job is run once more with the closed-form IK step
instrumented: at every RSI cycle the QP is solved as well, and the script prints how often
each path was taken, the Jacobian's condition numbers, and the largest difference between
the two steps (joint velocities, rad/s, and the TCP position after the step, m). Not a test:
these machines are shared and timings are noisy.

    python benchmarks/bench_systems.py [--repeats 7] [--calls 2000] [--at 2.0] [--no-job]
        [--no-bench] [--job-set KEY=VALUE ...]

No copy of old code is kept here. To compare with an older revision, check it out beside
this tree (``git worktree add /tmp/base <rev>``) and run the same script there where the
revision has it (``cd /tmp/base && PYTHONPATH=. python benchmarks/bench_systems.py``); for
the job and the cell as a whole, ``python benchmarks/bench_speed.py --baseline /tmp/base``
runs both trees in fresh processes, alternately.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import os
import platform
import statistics
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

import drake_grind.systems.robot_interface as robot_interface_module
from drake_grind.cell.robot_models import add_grinding_arm
from drake_grind.job.grinding_job import MakeGrindingJob
from drake_grind.job.run import run_job
from drake_grind.scenarios import load_scenario
from drake_grind.systems.ft_sensor import FTSensor, FTSensorPython
from drake_grind.systems.gravity_compensator import (
    GravityCompensator,
    GravityCompensatorPython,
)
from drake_grind.systems.robot_interface import RobotInterface

SMALL_JOB = ["workpiece.patch_mm=[800, 300, 60, 40]", "compensation.mode=model"]


# ------------------------------------------------------------------------------------------
# The harness.
# ------------------------------------------------------------------------------------------

def snapshot(at: float):
    """The small job simulated to ``at`` s: (cell, scenario, diagram context)."""
    scenario = load_scenario("blade-patch", SMALL_JOB)
    cell, _plan = MakeGrindingJob(scenario, logging=False)
    sim = Simulator(cell.diagram)
    cell.set_initial_state(sim.get_mutable_context())
    sim.Initialize()
    sim.AdvanceTo(at)
    return cell, scenario, sim.get_context()


def published_sample(sensor, root_context) -> list[np.ndarray]:
    """The job's FTSensor's last sample: ``[out, y, saturated, counter, a_S]``."""
    if sensor.python_path:
        inner = sensor.GetSubsystemByName("instrument")
        return groups(inner.GetMyContextFromRoot(root_context))
    published = sensor.GetSubsystemByName("published")
    p = published.get_output_port().Eval(published.GetMyContextFromRoot(root_context))
    return [p[:6], p[6:12], p[12:13], p[13:14], p[14:17]]


def groups(context) -> list[np.ndarray]:
    ds = context.get_discrete_state()
    return [ds.get_vector(i).CopyToVector() for i in range(ds.num_groups())]


def set_groups(context, values) -> None:
    for i, v in enumerate(values):
        context.SetDiscreteState(i, v)


def time_calls(fns, calls: int, repeats: int) -> tuple[float, ...]:
    """Median seconds per call of each callable ``fn(k)``, the callables timed alternately."""
    times = [[] for _ in fns]
    for _ in range(repeats):
        for fn, out in zip(fns, times, strict=True):
            t0 = time.perf_counter()
            for k in range(calls):
                fn(k)
            out.append((time.perf_counter() - t0) / calls)
    return tuple(statistics.median(t) for t in times)


def report(name, times, diff, unit):
    ta, tb = times
    print(f"{name:52s}{1e6 * ta:9.1f}{1e6 * tb:9.1f}{ta / tb:8.2f}   {diff:.2e} {unit}")


class Sensor:
    """An F/T sensor alone, its inputs fixed to the job's at the snapshot."""

    def __init__(self, cls, cell, scenario, job_context):
        job = cell.diagram.GetSubsystemByName("ft_sensor")
        jc = job.GetMyContextFromRoot(job_context)
        arm = cell.arm_model
        self.system = cls(scenario.sensor, arm.measuring_joint.index(),
                          imu_body_index=arm.tool_body.index(),
                          imu_point_S=cell.gravity_model.com_S, faults=scenario.faults)
        s = self.system
        self.context = s.CreateDefaultContext()
        self.t0 = job_context.get_time()
        self.context.SetTime(self.t0)
        for name in ("reaction_forces", "body_poses", "body_spatial_velocities",
                     "body_spatial_accelerations"):
            s.GetInputPort(name).FixValue(self.context, AbstractValue.Make(
                job.GetInputPort(name).Eval(jc)))
        s.GetInputPort("noise").FixValue(self.context, job.GetInputPort("noise").Eval(jc))
        self.outputs = [s.GetOutputPort(n) for n in ("wrench_measured", "saturated",
                                                     "sample_counter", "acceleration_S")]
        w, y, sat, k, a = published_sample(job, job_context)
        if cls is FTSensorPython or self.system.python_path:  # one group each
            set_groups(self.context, [w, y, sat, k, a])
        else:  # the C++ law after its first sample: s0 latched, x the published sample
            p = np.concatenate([w, y, sat, k, a])
            for name, values in (("reader", [p, -p]), ("latch", [-p]), ("law", [p])):
                sub = s.GetSubsystemByName(name)
                set_groups(sub.GetMyMutableContextFromRoot(self.context), values)
        self.start = self.context.get_discrete_state().Clone()

    def call(self, k):
        c = self.context
        c.SetTime(self.t0 + 1e-3 * (k % 2))  # a new step: the reader's cache is stale
        c.SetDiscreteState(self.system.EvalUniquePeriodicDiscreteUpdate(c))
        for p in self.outputs:
            p.Eval(c)

    def read(self, steps):
        self.context.SetDiscreteState(self.start)
        rows = []
        for k in range(steps):
            self.call(k)
            rows.append(np.concatenate([p.Eval(self.context) for p in self.outputs] + [
                self.system.GetOutputPort("wrench_true").Eval(self.context)]))
        return np.array(rows)


class Compensator:
    def __init__(self, cls, cell, job_context):
        job = cell.diagram.GetSubsystemByName("compensator")
        jc = job.GetMyContextFromRoot(job_context)
        self.system = cls(cell.gravity_model, inertia=True)
        s = self.system
        self.context = s.CreateDefaultContext()
        self.w0 = job.get_wrench_measured_input_port().Eval(jc).copy()
        s.get_sensor_abc_input_port().FixValue(self.context,
                                               job.get_sensor_abc_input_port().Eval(jc))
        s.get_tool_acceleration_S_input_port().FixValue(
            self.context, job.get_tool_acceleration_S_input_port().Eval(jc))
        self.outputs = [s.get_wrench_compensated_output_port(), s.get_normal_force_output_port()]

    def reading(self, k):
        return self.w0 + 1e-3 * (k % 7)

    def call(self, k):
        self.system.get_wrench_measured_input_port().FixValue(self.context, self.reading(k))
        for p in self.outputs:
            p.Eval(self.context)

    def read(self, steps):
        rows = []
        for k in range(steps):
            self.call(k)
            rows.append(np.concatenate([p.Eval(self.context) for p in self.outputs]))
        return np.array(rows)


class Interface:
    """A robot interface alone, its inputs and state the job's at the snapshot."""

    def __init__(self, closed_form, cell, scenario, job_context):
        job = cell.diagram.GetSubsystemByName("robot_interface")
        jc = job.GetMyContextFromRoot(job_context)
        arm = scenario.arm
        self.system = RobotInterface(
            cell.plant, cell.arm_model.arm, cell.arm_model.tcp_frame, cell.q0,
            period=arm.interface_period,
            max_correction_m=1e-3 * arm.max_correction_per_cycle_mm,
            max_acceleration=arm.max_acceleration,
            tracking_error_limit_m=1e-3 * arm.tracking_error_limit_mm,
            closed_form=closed_form)
        s = self.system
        self.period = arm.interface_period
        self.context = s.CreateDefaultContext()
        s.get_X_WT_nominal_input_port().FixValue(
            self.context, AbstractValue.Make(job.get_X_WT_nominal_input_port().Eval(jc)))
        s.get_correction_T_input_port().FixValue(self.context,
                                                 job.get_correction_T_input_port().Eval(jc))
        set_groups(self.context, groups(jc))
        # The update instant after the snapshot (the last one is the command's last entry).
        self.t_update = float(groups(jc)[0][-1])
        self.t_next = self.t_update + self.period
        self.start = self.context.get_discrete_state().Clone()
        self.outputs = [s.GetOutputPort(n) for n in ("desired_state", "correction_applied",
                                                     "limited_cycles", "actuation_feedforward")]

    def cycle(self, k):
        c = self.context
        c.SetDiscreteState(self.start)
        c.SetTime(self.t_next)
        c.SetDiscreteState(self.system.EvalUniquePeriodicDiscreteUpdate(c))
        for p in self.outputs:
            p.Eval(c)

    def desired(self, k):
        self.context.SetTime(self.t_update + 1e-3 * (k % 4 + 1))
        self.outputs[0].Eval(self.context)

    def read_cycle(self):
        self.cycle(0)
        c = self.context
        out = []
        for j in range(5):  # the ramp over the next cycle, then the other outputs
            c.SetTime(self.t_next + 1e-3 * j)
            out.append(self.outputs[0].Eval(c))
        return np.concatenate(out + [p.Eval(c) for p in self.outputs[1:]])


def bench(args):
    print(f"machine: {platform.machine()}, python {platform.python_version()}, drake "
          f"{importlib.metadata.version('drake')}, load {os.getloadavg()[0]:.1f}; small "
          f"blade-patch job at t = {args.at} s; median of {args.repeats} x {args.calls} calls "
          "(RSI cycles: / 4)")
    cell, scenario, ctx = snapshot(args.at)
    print(f"{'per call (us)':52s}{'A':>9s}{'B':>9s}{'A / B':>8s}   largest |B - A|")
    sa, sb = (Sensor(c, cell, scenario, ctx) for c in (FTSensorPython, FTSensor))
    diff = float(np.abs(sa.read(50) - sb.read(50)).max())
    sa.context.SetDiscreteState(sa.start)
    sb.context.SetDiscreteState(sb.start)
    report("sensor sample (update + 4 outputs)",
           time_calls((sa.call, sb.call), args.calls, args.repeats), diff, "(N, N m, m/s^2)")
    print("  A FTSensorPython, B FTSensor (C++ law)")
    ca, cb = (Compensator(c, cell, ctx) for c in (GravityCompensatorPython, GravityCompensator))
    diff = float(np.abs(ca.read(50) - cb.read(50)).max())
    report("compensator sample (2 outputs)",
           time_calls((ca.call, cb.call), args.calls, args.repeats), diff, "(N, N m)")
    print("  A GravityCompensatorPython, B GravityCompensator")
    ra, rb = (Interface(closed, cell, scenario, ctx) for closed in (False, True))
    diff = float(np.abs(ra.read_cycle() - rb.read_cycle()).max())
    report("interface RSI cycle (update + 4 outputs)",
           time_calls((ra.cycle, rb.cycle), max(args.calls // 4, 50), args.repeats), diff,
           "(rad, rad/s, m, N m)")
    rb.context.SetDiscreteState(rb.start)
    (tb,) = time_calls((rb.desired,), args.calls, args.repeats)
    print(f"{'interface desired_state at a new time (B)':52s}{'':>9s}{1e6 * tb:9.1f}")
    print("  A RobotInterface(closed_form=False), B RobotInterface")


def job_paths(scenario_overrides=SMALL_JOB):
    """Run the small job with the closed-form step instrumented against the QP."""
    original = robot_interface_module.closed_form_joint_velocities
    plant = MultibodyPlant(time_step=1e-3)
    arm = add_grinding_arm(plant)
    plant.Finalize()
    fk = plant.CreateDefaultContext()
    rows = []

    def tcp(q):
        plant.SetPositions(fk, q)
        return plant.CalcRelativeTransform(fk, plant.world_frame(), arm.tcp_frame).translation()

    def instrumented(J, V, q, dt, position_limits, velocity_limits, *a, **kw):
        v = original(J, V, q, dt, position_limits, velocity_limits, *a, **kw)
        n = len(q)
        p = DifferentialInverseKinematicsParameters(n, n)
        p.set_time_step(dt)
        p.set_joint_position_limits(position_limits)
        p.set_joint_velocity_limits(velocity_limits)
        p.set_joint_centering_gain(np.zeros((n, n)))
        v_qp = np.asarray(DoDifferentialInverseKinematics(q, np.zeros(n), V, J, p)
                          .joint_velocities).ravel()
        sv = np.linalg.svd(J, compute_uv=False)
        if v is None:
            rows.append((0.0, sv[0] / sv[-1], math.nan, math.nan))
        else:
            rows.append((1.0, sv[0] / sv[-1], float(np.abs(v - v_qp).max()),
                         float(np.linalg.norm(tcp(q + dt * v) - tcp(q + dt * v_qp)))))
        return v

    robot_interface_module.closed_form_joint_velocities = instrumented
    try:
        r = run_job(load_scenario("blade-patch", list(scenario_overrides)))
    finally:
        robot_interface_module.closed_form_joint_velocities = original
    a = np.array(rows)
    closed = int(a[:, 0].sum())
    print(f"\nblade-patch job {list(scenario_overrides)} ({r.t[-1]:.2f} s simulated, "
          f"{r.run_status}): {len(a)} RSI cycles, closed form {closed} "
          f"({100.0 * closed / len(a):.1f} %), QP {len(a) - closed}")
    print(f"  condition number of J: {a[:, 1].min():.2f} .. {a[:, 1].max():.2f} "
          f"(closed form up to {robot_interface_module.CLOSED_FORM_MAX_CONDITION:g})")
    if closed:
        print(f"  closed form vs QP where both apply: largest |dv| {np.nanmax(a[:, 2]):.2e} "
              f"rad/s, largest TCP position difference after the step "
              f"{np.nanmax(a[:, 3]):.2e} m")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--at", type=float, default=2.0, help="snapshot time of the job, s")
    ap.add_argument("--no-job", dest="job", action="store_false",
                    help="skip the instrumented job run")
    ap.add_argument("--no-bench", dest="bench", action="store_false",
                    help="skip the per-call timings")
    ap.add_argument("--job-set", nargs="*", default=SMALL_JOB, metavar="KEY=VALUE",
                    help="overrides of the instrumented blade-patch job (default: the small "
                         "job; give none for the full blade-patch)")
    args = ap.parse_args()
    if args.bench:
        bench(args)
    if args.job:
        job_paths(args.job_set)


if __name__ == "__main__":
    main()
