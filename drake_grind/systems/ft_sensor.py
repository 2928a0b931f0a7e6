"""The wrist F/T sensor: the reaction wrench at the measuring weld, as an instrument reads it.

Frames (monogram notation): W world (= robot base B), S the F/T sensor's measuring frame
(the child frame of the measuring weld, on the tool body; +z along the tool axis, into
the workpiece). A wrench is ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (force first, as F/T sensors
report).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import LeafSystem

from drake_grind.config import FTSensorConfig
from drake_grind.models.faults import sensor_fault_state, sensor_faults
from drake_grind.systems._common import zero_spatial_acceleration, zero_spatial_velocity

__all__ = ["FTSensor"]


class FTSensor(LeafSystem):
    """A 6-axis force/torque sensor at the measuring weld.

    .. pydrake_system::

        name: FTSensor
        input_ports:
        - reaction_forces
        - noise
        - body_poses (with imu)
        - body_spatial_velocities (with imu)
        - body_spatial_accelerations (with imu)
        output_ports:
        - wrench_measured
        - wrench_true
        - saturated
        - sample_counter
        - acceleration_S (with imu)

    ``wrench_true`` is the wrench the tool exerts on the sensor, ``-F_CJc_Jc``
    of the plant's reaction force at the measuring joint (child = tool body,
    ``Jc`` = S), as ``[f_S; tau_S]``, no instrument effects. Every
    ``1 / rate_hz`` seconds (and at initialisation) the instrument samples it::

        raw  = true + bias + std * noise         (noise: standard normal input)
        y    = y + alpha (raw - y)                (low-pass, alpha = 1 - exp(-2 pi f_c / rate))
        y_q  = resolution * round(y / resolution) (quantisation)
        out  = clip(y_q, -range, +range)          (saturation; flagged while clipped)

    State, one discrete group each: ``wrench`` (``out``, 6), ``filter`` (``y``, 6),
    ``saturated`` (1: 0, or while clipped the first clipped channel of ``[F; tau]``, 1 to 6,
    as :data:`~drake_grind.systems.safety_supervisor.SATURATED_CHANNELS` names them),
    ``sample_counter`` (1) and, with the IMU, ``acceleration_S`` (3).
    ``wrench_measured``, ``saturated``, ``sample_counter`` and ``acceleration_S`` are
    those groups, published without a Python callback (``DeclareStateOutputPort``;
    held between samples); the counter advances with every new sample, as the
    sequence number of a real sensor's data stream does.

    Injected faults (``faults``, :class:`~drake_grind.config.FaultConfig`): ``spike``
    and ``bias_drift`` add to the normal force reading (``f_n = -F_z``, so ``F_z``
    decreases); ``saturation`` lowers the force range; ``stale`` repeats the last sample
    (reading and counter frozen); ``dropout`` reads zero with the counter stalled;
    ``zeros`` / ``nan`` read zero / NaN on every channel with new samples arriving;
    ``noise`` adds Gaussian noise to the normal force.

    With ``imu_body_index`` (the tool body, whose frame is S) the sensor also
    samples, at the same instants, the acceleration of the point ``imu_point_S``
    (the tool's centre of mass) expressed in S, gravity not included
    (``acceleration_S``, m/s^2): an F/T sensor's built-in IMU, its reading
    carried to that point by rigid-body kinematics
    (``a_P = a_So + alpha x r + omega x (omega x r)``). It serves inertia
    compensation.
    """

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
        # Per-axis constants as lists of floats: the update runs at the sensor's rate and
        # does its arithmetic on plain floats, element by element (tiny numpy calls would
        # dominate its cost), in the order of the formulas above.
        self._bias = [float(v) for v in list(config.force_bias_N) + list(config.torque_bias_Nm)]
        self._std = [float(config.force_noise_std_N)] * 3 + \
            [float(config.torque_noise_std_Nm)] * 3
        self._res = [float(config.force_resolution_N)] * 3 + \
            [float(config.torque_resolution_Nm)] * 3
        self._range = [float(config.force_range_N)] * 3 + [float(config.torque_range_Nm)] * 3
        self._noisy = any(v != 0.0 for v in self._std)
        self._quantised = any(v > 0.0 for v in self._res)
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
        # One discrete group per published signal, so that each output is its group.
        self._wrench = self.DeclareDiscreteState(6)
        self._filter = self.DeclareDiscreteState(6)
        self._saturated = self.DeclareDiscreteState(1)
        self._counter = self.DeclareDiscreteState(1)
        self._groups = [self._wrench, self._filter, self._saturated, self._counter]
        if self._imu is not None:
            self._accel = self.DeclareDiscreteState(3)
            self._groups.append(self._accel)
        self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self._measured_port = self.DeclareStateOutputPort("wrench_measured", self._wrench)
        self._true_port = self.DeclareVectorOutputPort("wrench_true", 6, self._calc_true)
        self._saturated_port = self.DeclareStateOutputPort("saturated", self._saturated)
        self._counter_port = self.DeclareStateOutputPort("sample_counter", self._counter)
        if self._imu is not None:
            self._accel_out = self.DeclareStateOutputPort("acceleration_S", self._accel)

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

    def _true_wrench(self, context) -> list[float]:
        # On the tool, at S, in S; get_coeffs() is [torque; force].
        t0, t1, t2, f0, f1, f2 = \
            self._reaction_port.Eval(context)[self._joint].get_coeffs().tolist()
        return [-f0, -f1, -f2, -t0, -t1, -t2]

    def _update(self, context, discrete_state):
        fault = (sensor_fault_state(self._faults, context.get_time()) if self._faults
                 else None)
        if fault is not None and (fault.stale or fault.dropout):
            # No new sample: every group holds (the counter stalls); a dropout reads zero.
            for group in self._groups:
                discrete_state.get_mutable_vector(group).SetFrom(
                    context.get_discrete_state(group))
            if fault.dropout:
                discrete_state.get_mutable_vector(self._wrench).SetZero()
            return
        bias = self._bias
        raw = self._true_wrench(context)
        raw = [raw[i] + bias[i] for i in range(6)]
        if self._noisy:
            std = self._std
            noise = self._noise_port.Eval(context).tolist()
            raw = [raw[i] + std[i] * noise[i] for i in range(6)]
        rng = self._range
        if fault is not None:
            raw[2] -= fault.normal_offset_N  # the normal force reading is -F_z
            if fault.noise_std_N > 0.0:
                raw[2] -= fault.noise_std_N * float(self._noise_port.Eval(context)[2])
            if fault.zeros or fault.nan:  # a dead channel: new samples, no information
                raw = [math.nan if fault.nan else 0.0] * 6
            if fault.force_range_N is not None:
                cap = fault.force_range_N
                rng = [r if r <= cap else cap for r in rng[:3]] + rng[3:]
        alpha = self._alpha
        dead = fault is not None and (fault.zeros or fault.nan)
        if alpha < 1.0 and not dead:
            y_prev = context.get_discrete_state(self._filter).value().tolist()
            y = [y_prev[i] + alpha * (raw[i] - y_prev[i]) for i in range(6)]
        else:
            y = raw
        q = _quantise(y, self._res) if self._quantised else y
        out = list(q)
        saturated = 0.0
        for i in range(6):  # clip to +-range, flag while clipped (NaN passes, unflagged)
            r = rng[i]
            if q[i] > r:
                out[i] = r
                saturated = saturated or float(i + 1)
            elif q[i] < -r:
                out[i] = -r
                saturated = saturated or float(i + 1)
        write = discrete_state.get_mutable_value  # a group's values, as a numpy view
        write(self._wrench)[:] = out
        if dead:  # a dead channel leaves the filter's memory as it was
            write(self._filter)[:] = context.get_discrete_state(self._filter).value()
        else:
            write(self._filter)[:] = y
        write(self._saturated)[0] = saturated
        write(self._counter)[0] = context.get_discrete_state().value(self._counter)[0] + 1.0
        if self._imu is not None:
            write(self._accel)[:] = self._imu_acceleration_S(context)

    def _imu_acceleration_S(self, context) -> np.ndarray:
        """``a_P`` in S, from one evaluation of each body list. The two 3x3 products stay
        in numpy (its BLAS rounds them as before); the cross products are plain floats."""
        i = self._imu
        R = self._poses_port.Eval(context)[i].rotation().matrix()
        al0, al1, al2, a0, a1, a2 = self._acc_port.Eval(context)[i].get_coeffs().tolist()
        w0, w1, w2 = self._vel_port.Eval(context)[i].rotational().tolist()
        r0, r1, r2 = (R @ self._imu_point_S).tolist()
        # alpha x r
        c0, c1, c2 = al1 * r2 - al2 * r1, al2 * r0 - al0 * r2, al0 * r1 - al1 * r0
        # w x (w x r)
        u0, u1, u2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
        e0, e1, e2 = w1 * u2 - w2 * u1, w2 * u0 - w0 * u2, w0 * u1 - w1 * u0
        return R.T @ np.array([a0 + c0 + e0, a1 + c1 + e1, a2 + c2 + e2])

    def _calc_true(self, context, output):
        output.SetFromVector(self._true_wrench(context))


def _quantise(y: list[float], res: list[float]) -> list[float]:
    """``res * round(y / res)`` (half to even, as ``np.round``) where ``res > 0``."""
    out = list(y)
    for i, r in enumerate(res):
        if r > 0.0:
            t = y[i] / r
            # round() is exact and half-to-even; copysign keeps np.round's -0.0; a
            # non-finite value passes through as np.round leaves it.
            out[i] = (math.copysign(round(t), t) if t - t == 0.0 else t) * r
    return out
