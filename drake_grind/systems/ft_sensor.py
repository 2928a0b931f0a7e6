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
from drake_grind.systems._common import (
    cross,
    zero_spatial_acceleration,
    zero_spatial_velocity,
)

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
        out  = clip(y_q, -range, +range)          (saturation; flag set while clipped)

    State: ``[out (6), y (6), saturated (1), a_S (3), sample counter (1)]``.
    ``wrench_measured``, ``saturated`` and ``sample_counter`` are functions of the state
    (held between samples); the counter advances with every new sample, as the sequence
    number of a real sensor's data stream does.

    Injected faults (``faults``, :class:`~drake_grind.config.FaultConfig`): ``spike``
    and ``bias_drift`` add to the normal force reading (``f_n = -F_z``, so ``F_z``
    decreases); ``saturation`` lowers the force range; ``stale`` repeats the last sample
    (reading and counter frozen); ``dropout`` reads zero with the counter stalled.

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
