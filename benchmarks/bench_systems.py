"""Per-call cost of the F/T sensor, the gravity compensator and the robot interface, before
and after issue 10 ("Speed"), in one run, with a check that their outputs agree.

"Before" is the three classes as they were at dfc13f0, copied below unchanged but for their
names (``FTSensorBefore``, ``GravityCompensatorBefore``, ``RobotInterfaceBefore``) and their
docstrings (shortened). "After" is the package's current ``FTSensor``,
``GravityCompensator`` and ``RobotInterface``. Each is built alone, with the same
constructor arguments and fixed inputs, and started from the same state: those of the small
blade-patch job (``workpiece.patch_mm=[800, 300, 60, 40]``, ``compensation.mode=model``)
simulated to ``--at`` seconds (in contact, moving along the path). One call is what the
cell does with the system in one of its periods:

- FTSensor, per 1 ms sample: the periodic update, then each output the cell reads
  (``wrench_measured``, ``saturated``, ``sample_counter``, ``acceleration_S``);
- GravityCompensator, per 1 ms sample: a new reading, then ``wrench_compensated`` and
  ``normal_force``;
- RobotInterface, per 4 ms RSI cycle: the update, then its four outputs; and
  ``desired_state`` alone at a new time (the plant reads it every 1 ms step).

A call includes Drake's dispatch and this harness's own steps (setting the state or an
input: the same on both sides), so the ratios understate the gain in the callbacks
themselves. Before and after are timed alternately, ``--repeats`` times ``--calls`` calls,
and the median per call is printed with the ratio before / after. Then both run the same
calls from the same state and the largest difference of their outputs is printed.

With ``--job`` (default) the small job is run once more with the closed-form IK step
instrumented: at every RSI cycle the QP is solved as well, and the script prints how often
each path was taken, the Jacobian's condition numbers, and the largest difference between
the two steps (joint velocities, rad/s, and the TCP position after the step, m). Not a test:
these machines are shared and timings are noisy.

    python benchmarks/bench_systems.py [--repeats 7] [--calls 2000] [--at 2.0] [--no-job]
        [--no-bench] [--job-set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import platform
import statistics
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.math import SpatialAcceleration, SpatialForce, SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

import drake_grind.systems.robot_interface as robot_interface_module
from drake_grind.cell.robot_models import add_grinding_arm
from drake_grind.config import FTSensorConfig
from drake_grind.job.grinding_job import MakeGrindingJob
from drake_grind.job.run import run_job
from drake_grind.models.faults import sensor_fault_state, sensor_faults
from drake_grind.models.gravity import (
    STANDARD_GRAVITY,
    ToolGravityModel,
    gravity_direction_from_abc,
)
from drake_grind.scenarios import load_scenario
from drake_grind.systems.ft_sensor import FTSensor, FTSensorPython
from drake_grind.systems.gravity_compensator import (
    GravityCompensator,
    GravityCompensatorPython,
)
from drake_grind.systems.robot_interface import RobotInterface

SMALL_JOB = ["workpiece.patch_mm=[800, 300, 60, 40]", "compensation.mode=model"]


# ------------------------------------------------------------------------------------------
# The reference implementations ("before"), as at dfc13f0.
# ------------------------------------------------------------------------------------------

def cross(a, b) -> np.ndarray:
    """drake_grind.systems._common.cross as at dfc13f0."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def zero_spatial_velocity() -> SpatialVelocity:
    return SpatialVelocity(np.zeros(3), np.zeros(3))


def zero_spatial_acceleration() -> SpatialAcceleration:
    return SpatialAcceleration(np.zeros(3), np.zeros(3))


class FTSensorBefore(LeafSystem):
    """FTSensor as of dfc13f0 (numpy update, Python output callbacks)."""

    def __init__(self, config: FTSensorConfig, measuring_joint_index, imu_body_index=None,
                 imu_point_S=(0.0, 0.0, 0.0), *, faults=()):
        super().__init__()
        config.validate()
        self._config = config
        self._faults = sensor_faults(faults)
        self._joint = int(measuring_joint_index)
        T = 1.0 / config.rate_hz
        self._alpha = (1.0 - math.exp(-2.0 * math.pi * config.lowpass_hz * T)
                       if config.lowpass_hz > 0 else 1.0)
        self._bias = np.array(list(config.force_bias_N) + list(config.torque_bias_Nm))
        self._std = np.array([config.force_noise_std_N] * 3 + [config.torque_noise_std_Nm] * 3)
        self._res = np.array([config.force_resolution_N] * 3 + [config.torque_resolution_Nm] * 3)
        self._range = np.array([config.force_range_N] * 3 + [config.torque_range_Nm] * 3)
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._noise_port = self.DeclareVectorInputPort("noise", 6)
        self._imu = None if imu_body_index is None else int(imu_body_index)
        if self._imu is not None:
            self._imu_point_S = np.asarray(imu_point_S, dtype=float)
            self._poses_port = self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform()]))
            self._vel_port = self.DeclareAbstractInputPort(
                "body_spatial_velocities", AbstractValue.Make([zero_spatial_velocity()]))
            self._acc_port = self.DeclareAbstractInputPort(
                "body_spatial_accelerations",
                AbstractValue.Make([zero_spatial_acceleration()]))
        self._state = self.DeclareDiscreteState(17)
        self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        xd = {self.xd_ticket()}
        self._measured_port = self.DeclareVectorOutputPort(
            "wrench_measured", 6, self._calc_measured, prerequisites_of_calc=xd)
        self._true_port = self.DeclareVectorOutputPort("wrench_true", 6, self._calc_true)
        self._saturated_port = self.DeclareVectorOutputPort(
            "saturated", 1, self._calc_saturated, prerequisites_of_calc=xd)
        self._counter_port = self.DeclareVectorOutputPort(
            "sample_counter", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).GetAtIndex(16)),
            prerequisites_of_calc=xd)
        if self._imu is not None:
            self._accel_out = self.DeclareVectorOutputPort(
                "acceleration_S", 3,
                lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).value()[13:16]),
                prerequisites_of_calc=xd)

    def get_reaction_forces_input_port(self):
        return self._reaction_port

    def get_noise_input_port(self):
        return self._noise_port

    def get_wrench_measured_output_port(self):
        return self._measured_port

    def get_wrench_true_output_port(self):
        return self._true_port

    def get_saturated_output_port(self):
        return self._saturated_port

    def get_sample_counter_output_port(self):
        return self._counter_port

    def get_body_poses_input_port(self):
        return self._poses_port

    def get_body_spatial_velocities_input_port(self):
        return self._vel_port

    def get_body_spatial_accelerations_input_port(self):
        return self._acc_port

    def get_acceleration_S_output_port(self):
        return self._accel_out

    @property
    def config(self) -> FTSensorConfig:
        return self._config

    def _true_wrench(self, context) -> np.ndarray:
        F = self._reaction_port.Eval(context)[self._joint]  # on the tool, at S, in S
        f = F.translational()
        tau = F.rotational()
        return np.array([-f[0], -f[1], -f[2], -tau[0], -tau[1], -tau[2]])

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._state).value()
        fault = (sensor_fault_state(self._faults, context.get_time()) if self._faults
                 else None)
        if fault is not None and (fault.stale or fault.dropout):
            new = state.copy()  # no new sample: the counter stalls
            if fault.dropout:
                new[:6] = 0.0
            discrete_state.get_mutable_vector(self._state).SetFromVector(new)
            return
        true = self._true_wrench(context)
        raw = true + self._bias
        if self._std.any():
            raw = raw + self._std * self._noise_port.Eval(context)
        rng = self._range
        if fault is not None:
            raw[2] -= fault.normal_offset_N  # the normal force reading is -F_z
            if fault.force_range_N is not None:
                rng = rng.copy()
                rng[:3] = np.minimum(rng[:3], fault.force_range_N)
        y_prev = state[6:12]
        y = y_prev + self._alpha * (raw - y_prev) if self._alpha < 1.0 else raw
        q = y
        if self._res.any():
            res = np.where(self._res > 0, self._res, 1.0)
            q = np.where(self._res > 0, np.round(y / res) * res, y)
        out = np.clip(q, -rng, rng)
        saturated = float(np.any(np.abs(q) > rng))
        if self._imu is not None:
            R = self._poses_port.Eval(context)[self._imu].rotation().matrix()
            A = self._acc_port.Eval(context)[self._imu]
            w = self._vel_port.Eval(context)[self._imu].rotational()
            r = R @ self._imu_point_S
            a_W = A.translational() + cross(A.rotational(), r) + cross(w, cross(w, r))
            a_S = R.T @ a_W
        else:
            a_S = (0.0, 0.0, 0.0)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([out, y, [saturated], a_S, [state[16] + 1.0]]))

    def _calc_measured(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).value()[:6])

    def _calc_true(self, context, output):
        output.SetFromVector(self._true_wrench(context))

    def _calc_saturated(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._state).value()[12])


class GravityCompensatorBefore(LeafSystem):
    """GravityCompensator as of dfc13f0 (a cache entry and two outputs)."""

    def __init__(self, model: ToolGravityModel | None, *, inertia: bool = False):
        super().__init__()
        if model is not None and not isinstance(model, ToolGravityModel):
            raise ValueError("model must be a ToolGravityModel or None (no compensation), "
                             f"got {type(model).__name__}")
        self._model = model
        self._wrench_port = self.DeclareVectorInputPort("wrench_measured", 6)
        self._abc_port = self.DeclareVectorInputPort("sensor_abc", 3)
        self._inertia = bool(inertia)
        tickets = {self._wrench_port.ticket(), self._abc_port.ticket()}
        if self._inertia:
            self._accel_port = self.DeclareVectorInputPort("tool_acceleration_S", 3)
            tickets.add(self._accel_port.ticket())
        allocate = AbstractValue.Make(BasicVector(6))
        self._cache = self.DeclareCacheEntry(
            "wrench_compensated", ValueProducer(allocate=allocate.Clone, calc=self._calc_cache),
            tickets)
        uses_cache = {self._cache.ticket()}
        self._wrench_out = self.DeclareVectorOutputPort(
            "wrench_compensated", 6, self._calc_wrench, prerequisites_of_calc=uses_cache)
        self._normal_out = self.DeclareVectorOutputPort(
            "normal_force", 1, self._calc_normal, prerequisites_of_calc=uses_cache)

    # Port getters (Drake style: never reach a port by index).
    def get_wrench_measured_input_port(self):
        return self._wrench_port

    def get_sensor_abc_input_port(self):
        return self._abc_port

    def get_tool_acceleration_S_input_port(self):
        """Only with ``inertia=True``: the tool's centre-of-mass acceleration in S, m/s^2."""
        return self._accel_port

    def get_wrench_compensated_output_port(self):
        return self._wrench_out

    def get_normal_force_output_port(self):
        return self._normal_out

    @property
    def model(self) -> ToolGravityModel | None:
        return self._model

    @staticmethod
    def _read_input(port, context) -> list[float]:
        vals = port.Eval(context).tolist()
        for i, v in enumerate(vals):
            if not math.isfinite(v):
                raise ValueError(f"input '{port.get_name()}'[{i}] is {v} at "
                                 f"t = {context.get_time():.6f} s; the input must be finite")
        return vals

    def _calc_cache(self, context, value):
        w = self._read_input(self._wrench_port, context)
        a, b, c = self._read_input(self._abc_port, context)
        if self._model is None:
            value.get_mutable_value().SetFromVector(w)
            return
        g = gravity_direction_from_abc(a, b, c)
        if self._inertia:
            # The sensor feels the tool's weight minus its inertia, m (g - a): the
            # "apparent gravity" direction is g_dir - a / g0 (what an accelerometer
            # in the sensor reads, with its sign flipped).
            ax, ay, az = self._read_input(self._accel_port, context)
            g = (g[0] - ax / STANDARD_GRAVITY, g[1] - ay / STANDARD_GRAVITY,
                 g[2] - az / STANDARD_GRAVITY)
        value.get_mutable_value().SetFromVector(self._model.compensate_direction(w, g))

    def _calc_wrench(self, context, output):
        output.SetFromVector(self._cache.Eval(context).value())

    def _calc_normal(self, context, output):
        output.SetAtIndex(0, -self._cache.Eval(context)[2])


class RobotInterfaceBefore(LeafSystem):
    """RobotInterface as of dfc13f0 (the DiffIK QP every cycle)."""

    def __init__(self, plant, arm_instance, tcp_frame, q0, *, period: float,
                 max_correction_m: float, max_acceleration: float,
                 tracking_error_limit_m: float, initial_correction=(0.0, 0.0, 0.0)):
        super().__init__()
        self._plant = plant
        self._arm = arm_instance
        self._frame = tcp_frame
        self._scratch = plant.CreateDefaultContext()
        self._period = float(period)
        self._max_step = float(max_correction_m)
        self._a_max = float(max_acceleration)
        self._limit = float(tracking_error_limit_m)
        n = plant.num_positions(arm_instance)
        if plant.num_positions() != n:
            raise ValueError("RobotInterface expects the arm to own every position of the plant")
        self._n = n
        params = DifferentialInverseKinematicsParameters(n, n)
        params.set_time_step(self._period)
        params.set_joint_position_limits((plant.GetPositionLowerLimits(),
                                          plant.GetPositionUpperLimits()))
        params.set_joint_velocity_limits((plant.GetVelocityLowerLimits(),
                                          plant.GetVelocityUpperLimits()))
        params.set_joint_centering_gain(np.zeros((n, n)))
        self._params = params
        q0 = np.asarray(q0, dtype=float)
        plant.SetPositions(self._scratch, q0)
        u_ff0 = -plant.CalcGravityGeneralizedForces(self._scratch)
        self._state = self.DeclareDiscreteState(
            np.concatenate([q0, np.zeros(n), np.asarray(initial_correction, dtype=float), [0.0],
                            u_ff0, np.zeros(3), [-period]]))
        self._nominal_port = self.DeclareAbstractInputPort(
            "X_WT_nominal", AbstractValue.Make(RigidTransform()))
        self._correction_port = self.DeclareVectorInputPort("correction_T", 3)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        xd = {self.xd_ticket()}
        self._desired_port = self.DeclareVectorOutputPort(
            "desired_state", 2 * n, self._calc_desired_state,
            prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})
        self._tcp_port = self.DeclareVectorOutputPort(
            "correction_applied", 3,
            lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._state).value()[2 * n:2 * n + 3]),
            prerequisites_of_calc=xd)
        self._limited_port = self.DeclareVectorOutputPort(
            "limited_cycles", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[2 * n + 3]),
            prerequisites_of_calc=xd)
        self._ff_port = self.DeclareVectorOutputPort(
            "actuation_feedforward", n,
            lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._state).value()[2 * n + 4:3 * n + 4]),
            prerequisites_of_calc=xd)

    def get_X_WT_nominal_input_port(self):
        return self._nominal_port

    def get_correction_T_input_port(self):
        return self._correction_port

    def get_desired_state_output_port(self):
        return self._desired_port

    def get_correction_applied_output_port(self):
        return self._tcp_port

    def get_actuation_feedforward_output_port(self):
        return self._ff_port

    def get_limited_cycles_output_port(self):
        return self._limited_port

    def _calc_desired_state(self, context, output):
        # Interpolate within the cycle, as the robot's own interpolator does: the
        # set-point ramps from the previous command to the new one over the cycle.
        n = self._n
        s = context.get_discrete_state(self._state).value()
        q, v = s[:n], s[n:2 * n]
        # Elapsed fraction since the last update (stored in the state), so that at an
        # update instant the plant sees the end of the old ramp, not its start.
        frac = min(max((context.get_time() - s[3 * n + 7]) / self._period, 0.0), 1.0)
        output.SetFromVector(np.concatenate([q - (1.0 - frac) * self._period * v, v]))

    def _update(self, context, discrete_state):
        n = self._n
        s = context.get_discrete_state(self._state).value()
        q = s[:n]
        d_prev = s[2 * n:2 * n + 3]
        limited = s[2 * n + 3]
        u_prev = s[3 * n + 4:3 * n + 7]
        X_nom = self._nominal_port.Eval(context)
        request = self._correction_port.Eval(context)
        if not np.all(np.isfinite(request)):
            raise RuntimeError(f"robot interface: the requested correction is not finite at "
                               f"t = {context.get_time():.3f} s ({request.tolist()} m)")
        d, u, was_limited = self._limit_motion(request, d_prev, u_prev)
        limited += was_limited
        X_des = X_nom @ RigidTransform(d)
        p_des = X_des.translation()
        plant, ctx = self._plant, self._scratch
        plant.SetPositions(ctx, q)
        X_cmd = plant.CalcRelativeTransform(ctx, plant.world_frame(), self._frame)
        R_err = X_des.rotation() @ X_cmd.rotation().inverse()
        aa = R_err.ToAngleAxis()
        w = aa.axis() * aa.angle() / self._period
        v = (p_des - X_cmd.translation()) / self._period
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, self._frame,
                                              np.zeros(3), plant.world_frame(),
                                              plant.world_frame())
        result = DoDifferentialInverseKinematics(q, np.zeros(n), np.concatenate([w, v]), J,
                                                 self._params)
        t = context.get_time()
        if result.status == DifferentialInverseKinematicsStatus.kNoSolutionFound:
            sv = np.linalg.svd(J, compute_uv=False)
            raise RuntimeError(
                f"robot interface: no joint motion reaches the TCP target at t = {t:.3f} s "
                f"(target p = {np.round(p_des, 4).tolist()} m; smallest singular value of "
                f"the Jacobian {sv[-1]:.2e}): the target is out of reach or at a singularity")
        v_next = np.asarray(result.joint_velocities).ravel()
        q_next = q + self._period * v_next
        plant.SetPositions(ctx, q_next)
        p_cmd = plant.CalcRelativeTransform(ctx, plant.world_frame(), self._frame).translation()
        lag = float(np.linalg.norm(p_des - p_cmd))
        if lag > self._limit:
            lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
            margin = np.minimum(q_next - lo, hi - q_next)
            j = int(np.argmin(margin))
            raise RuntimeError(
                f"robot interface: the TCP cannot follow its target at t = {t:.3f} s "
                f"(lag {1e3 * lag:.1f} mm > {1e3 * self._limit:.1f} mm; target p = "
                f"{np.round(p_des, 4).tolist()} m; joint {j + 1} is {np.degrees(margin[j]):.1f} "
                f"deg from its limit): the target is out of reach or at a singularity")
        u_ff = -plant.CalcGravityGeneralizedForces(ctx)  # ctx holds q_next
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([q_next, v_next, d, [limited], u_ff, u, [t]]))

    def _limit_motion(self, p_goal, p_prev, v_prev):
        """Next applied correction under the interface's speed and acceleration limits."""
        dt = self._period
        step = p_goal - p_prev
        dist = math.sqrt(float(step @ step))
        v_want = step / dt
        speed_cap = min(self._max_step / dt, math.sqrt(2.0 * self._a_max * dist))
        limited = 0.0
        if dist / dt > speed_cap:
            v_want = step * (speed_cap / dist)
            limited = 1.0
        dv = v_want - v_prev
        dv_norm = math.sqrt(float(dv @ dv))
        if dv_norm > self._a_max * dt:
            v_want = v_prev + dv * (self._a_max * dt / dv_norm)
            limited = 1.0
        return p_prev + dt * v_want, v_want, limited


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


def time_pair(before, after, calls: int, repeats: int):
    """Median seconds per call of the two callables, timed alternately."""
    tb, ta = [], []
    for _ in range(repeats):
        for fn, out in ((before, tb), (after, ta)):
            t0 = time.perf_counter()
            for k in range(calls):
                fn(k)
            out.append((time.perf_counter() - t0) / calls)
    return statistics.median(tb), statistics.median(ta)


def report(name, tb, ta, diff, unit):
    print(f"{name:48s}{1e6 * tb:10.1f}{1e6 * ta:10.1f}{tb / ta:9.2f}   {diff:.2e} {unit}")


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
        if cls is FTSensorBefore:  # [out, y, saturated, a_S, counter] in one group
            set_groups(self.context, [np.concatenate([w, y, sat, a, k])])
        elif cls is FTSensorPython or self.system.python_path:  # one group each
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
    def __init__(self, cls, cell, scenario, job_context):
        job = cell.diagram.GetSubsystemByName("robot_interface")
        jc = job.GetMyContextFromRoot(job_context)
        arm = scenario.arm
        self.system = cls(cell.plant, cell.arm_model.arm, cell.arm_model.tcp_frame, cell.q0,
                          period=arm.interface_period,
                          max_correction_m=1e-3 * arm.max_correction_per_cycle_mm,
                          max_acceleration=arm.max_acceleration,
                          tracking_error_limit_m=1e-3 * arm.tracking_error_limit_mm)
        s = self.system
        self.period = arm.interface_period
        self.context = s.CreateDefaultContext()
        s.get_X_WT_nominal_input_port().FixValue(
            self.context, AbstractValue.Make(job.get_X_WT_nominal_input_port().Eval(jc)))
        s.get_correction_T_input_port().FixValue(self.context,
                                                 job.get_correction_T_input_port().Eval(jc))
        command, d, limited, u_ff, u = groups(jc)
        n = len(u_ff)
        q, v, t_update = command[:n], command[n:2 * n], command[2 * n:]
        if cls is RobotInterfaceBefore:  # [q, v, d_prev, limited, u_ff, u_prev, t_update]
            set_groups(self.context, [np.concatenate([q, v, d, limited, u_ff, u, t_update])])
        else:
            set_groups(self.context, [command, d, limited, u_ff, u])
        # The update instant after the snapshot.
        self.t_next = float(t_update[0]) + self.period
        self.t_update = float(t_update[0])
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
          f"{importlib.metadata.version('drake')}; small blade-patch job at t = {args.at} s; "
          f"median of {args.repeats} x {args.calls} calls (RSI cycles: / 4)")
    cell, scenario, ctx = snapshot(args.at)
    print(f"{'per call (us)':48s}{'before':>10s}{'after':>10s}{'ratio':>9s}   "
          "largest |after - before|")
    for before, label in ((FTSensorBefore, "FTSensor: sample (update + 4 outputs)"),
                          (FTSensorPython, "  FTSensorPython (before) / FTSensor (C++ law)")):
        sb, sa = (Sensor(c, cell, scenario, ctx) for c in (before, FTSensor))
        diff = float(np.abs(sb.read(50) - sa.read(50)).max())
        sb.context.SetDiscreteState(sb.start)
        sa.context.SetDiscreteState(sa.start)
        tb, ta = time_pair(sb.call, sa.call, args.calls, args.repeats)
        report(label, tb, ta, diff, "(N, N m, m/s^2)")
    for before, label in ((GravityCompensatorBefore, "GravityCompensator: sample (2 outputs)"),
                          (GravityCompensatorPython,
                           "  GravityCompensatorPython / GravityCompensator")):
        cb, ca = (Compensator(c, cell, ctx) for c in (before, GravityCompensator))
        diff = float(np.abs(cb.read(50) - ca.read(50)).max())
        tb, ta = time_pair(cb.call, ca.call, args.calls, args.repeats)
        report(label, tb, ta, diff, "(N, N m)")
    rb, ra = (Interface(c, cell, scenario, ctx) for c in (RobotInterfaceBefore, RobotInterface))
    diff = float(np.abs(rb.read_cycle() - ra.read_cycle()).max())
    tb, ta = time_pair(rb.cycle, ra.cycle, max(args.calls // 4, 50), args.repeats)
    report("RobotInterface: RSI cycle (update + 4 outputs)", tb, ta, diff, "(rad, rad/s, ...)")
    rb.context.SetDiscreteState(rb.start)
    ra.context.SetDiscreteState(ra.start)
    tb, ta = time_pair(rb.desired, ra.desired, args.calls, args.repeats)
    report("RobotInterface: desired_state at a new time", tb, ta, 0.0, "(in the cycle above)")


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
