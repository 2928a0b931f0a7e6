"""FTSensor against the numpy update it replaced, sample by sample, on constructed inputs.

The reference below is the sensor's update as it was written with numpy arrays (before
the plain-float rewrite): the same formulas in the same order. The plain-float version
must give the same bits (the two 3x3 products of the IMU stay in numpy on purpose).
"""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialAcceleration, SpatialForce, SpatialVelocity

from drake_grind.config import FaultConfig, FTSensorConfig
from drake_grind.models.faults import sensor_fault_state, sensor_faults
from drake_grind.systems.ft_sensor import FTSensor

JOINT, BODY = 1, 2  # the measuring joint and the IMU body in the constructed lists
POINT_S = (0.01, -0.02, 0.12)  # the IMU point in S, m


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


class _Reference:
    """The numpy update of FTSensor before the rewrite (state ``[out, y, sat, a_S, k]``)."""

    def __init__(self, cfg: FTSensorConfig, faults, imu: bool):
        T = 1.0 / cfg.rate_hz
        self.alpha = (1.0 - math.exp(-2.0 * math.pi * cfg.lowpass_hz * T)
                      if cfg.lowpass_hz > 0 else 1.0)
        self.bias = np.array(list(cfg.force_bias_N) + list(cfg.torque_bias_Nm))
        self.std = np.array([cfg.force_noise_std_N] * 3 + [cfg.torque_noise_std_Nm] * 3)
        self.res = np.array([cfg.force_resolution_N] * 3 + [cfg.torque_resolution_Nm] * 3)
        self.range = np.array([cfg.force_range_N] * 3 + [cfg.torque_range_Nm] * 3)
        self.faults = sensor_faults(faults)
        self.imu = imu
        self.point = np.asarray(POINT_S)

    def update(self, state, t, F, noise, X, V, A):
        fault = sensor_fault_state(self.faults, t) if self.faults else None
        if fault is not None and (fault.stale or fault.dropout):
            new = state.copy()
            if fault.dropout:
                new[:6] = 0.0
            return new
        f, tau = F.translational(), F.rotational()
        raw = np.array([-f[0], -f[1], -f[2], -tau[0], -tau[1], -tau[2]]) + self.bias
        if self.std.any():
            raw = raw + self.std * noise
        rng = self.range
        dead = False
        if fault is not None:
            raw[2] -= fault.normal_offset_N
            if fault.force_range_N is not None:
                rng = rng.copy()
                rng[:3] = np.minimum(rng[:3], fault.force_range_N)
            dead = fault.zeros or fault.nan  # every channel, new samples arriving
            if dead:
                raw = np.full(6, np.nan if fault.nan else 0.0)
        y_prev = state[6:12]
        y = y_prev + self.alpha * (raw - y_prev) if self.alpha < 1.0 and not dead else raw
        q = y
        if self.res.any():
            res = np.where(self.res > 0, self.res, 1.0)
            q = np.where(self.res > 0, np.round(y / res) * res, y)
        out = np.clip(q, -rng, rng)
        clipped = np.flatnonzero(np.abs(q) > rng)  # the code of the first clipped channel
        saturated = float(clipped[0] + 1) if clipped.size else 0.0
        if self.imu:
            R = X.rotation().matrix()
            w = V.rotational()
            r = R @ self.point
            a_W = A.translational() + _cross(A.rotational(), r) + _cross(w, _cross(w, r))
            a_S = R.T @ a_W
        else:
            a_S = (0.0, 0.0, 0.0)
        # a dead channel leaves the filter's memory as it was
        return np.concatenate([out, y_prev if dead else y, [saturated], a_S,
                               [state[16] + 1.0]])


def _inputs(rng, k, scale):
    """Random lists for sample ``k``: three joints / bodies, the measured ones inside."""
    F = SpatialForce(rng.normal(size=3) * 0.3 * scale, rng.normal(size=3) * scale)
    X = RigidTransform(RollPitchYaw(rng.uniform(-3.0, 3.0, 3)), rng.normal(size=3))
    V = SpatialVelocity(rng.normal(size=3) * 2.0, rng.normal(size=3))
    A = SpatialAcceleration(rng.normal(size=3) * 5.0, rng.normal(size=3) * 3.0)
    forces = [SpatialForce(np.zeros(3), np.zeros(3))] * 3
    forces[JOINT] = F
    poses, vels, accs = [RigidTransform()] * 3, [V] * 3, [A] * 3
    poses[BODY], vels[BODY], accs[BODY] = X, V, A
    return F, X, V, A, forces, poses, vels, accs


CASES = {
    "default": (FTSensorConfig(), []),
    "noise": (FTSensorConfig(force_noise_std_N=0.1, torque_noise_std_Nm=0.005), []),
    "lowpass_quantised": (FTSensorConfig(force_noise_std_N=0.5, torque_noise_std_Nm=0.02,
                                         lowpass_hz=80.0, force_resolution_N=0.25,
                                         torque_resolution_Nm=0.01), []),
    "quantised_ties": (FTSensorConfig(force_bias_N=[0.0, 0.0, 0.0],
                                      torque_bias_Nm=[0.0, 0.0, 0.0],
                                      force_resolution_N=0.25), []),
    "saturating": (FTSensorConfig(force_noise_std_N=0.1, force_range_N=20.0,
                                  torque_range_Nm=2.0), []),
    "faults": (FTSensorConfig(force_noise_std_N=0.1, lowpass_hz=30.0), [
        FaultConfig(kind="spike", start=0.004, duration=0.002, force_N=40.0),
        FaultConfig(kind="bias_drift", start=0.008, duration=0.010, rate_N_per_s=300.0),
        FaultConfig(kind="saturation", start=0.012, duration=0.004, range_N=3.0),
        FaultConfig(kind="stale", start=0.020, duration=0.003),
        FaultConfig(kind="dropout", start=0.026, duration=0.003),
        FaultConfig(kind="saturation", start=0.030, duration=0.004, range_N=500.0),
        FaultConfig(kind="zeros", start=0.036, duration=0.003),
        FaultConfig(kind="nan", start=0.041, duration=0.002),
    ]),
}


@pytest.mark.parametrize("imu", [False, True], ids=["no_imu", "imu"])
@pytest.mark.parametrize("case", list(CASES))
def test_sensor_samples_equal_the_numpy_update_bit_for_bit(case, imu):
    cfg, faults = CASES[case]
    s = FTSensor(cfg, JOINT, imu_body_index=BODY if imu else None,
                 imu_point_S=POINT_S if imu else (0.0, 0.0, 0.0), faults=faults)
    ref = _Reference(cfg, faults, imu)
    ctx = s.CreateDefaultContext()
    T = 1.0 / cfg.rate_hz
    rng = np.random.default_rng(7)
    state = np.zeros(17)
    scale = 30.0 if case == "saturating" else 10.0
    for k in range(48):
        t = k * T
        ctx.SetTime(t)
        F, X, V, A, forces, poses, vels, accs = _inputs(rng, k, scale)
        noise = rng.standard_normal(6)
        if k in (3, 4):  # exact ties of the quantisation (half to even), signed zeros
            noise = np.zeros(6)
            F = SpatialForce([0.0, 0.0, 0.0], [-0.125, 0.375, 0.1] if k == 3 else
                             [0.625, -0.1, 0.0])
            forces[JOINT] = F
        s.get_reaction_forces_input_port().FixValue(ctx, AbstractValue.Make(forces))
        s.get_noise_input_port().FixValue(ctx, noise)
        if imu:
            s.get_body_poses_input_port().FixValue(ctx, AbstractValue.Make(poses))
            s.get_body_spatial_velocities_input_port().FixValue(ctx, AbstractValue.Make(vels))
            s.get_body_spatial_accelerations_input_port().FixValue(
                ctx, AbstractValue.Make(accs))
        ctx.SetDiscreteState(s.EvalUniquePeriodicDiscreteUpdate(ctx))
        state = ref.update(state, t, F, noise, X, V, A)
        out = s.get_wrench_measured_output_port().Eval(ctx)
        np.testing.assert_array_equal(out, state[:6], err_msg=f"wrench_measured at sample {k}")
        np.testing.assert_array_equal(np.signbit(out), np.signbit(state[:6]))
        np.testing.assert_array_equal(ctx.get_discrete_state(1).value(), state[6:12],
                                      err_msg=f"low-pass state at sample {k}")
        np.testing.assert_array_equal(s.get_saturated_output_port().Eval(ctx), state[12:13])
        np.testing.assert_array_equal(s.get_sample_counter_output_port().Eval(ctx),
                                      state[16:17])
        if imu:
            np.testing.assert_array_equal(s.get_acceleration_S_output_port().Eval(ctx),
                                          state[13:16], err_msg=f"acceleration_S at {k}")
    if case == "saturating":
        assert state[12] >= 1.0  # the case does saturate (the code of a clipped channel)


def test_sensor_true_wrench_is_minus_the_reaction():
    s = FTSensor(FTSensorConfig(), JOINT)
    ctx = s.CreateDefaultContext()
    forces = [SpatialForce(np.zeros(3), np.zeros(3))] * 3
    forces[JOINT] = SpatialForce([0.1, -0.2, 0.3], [1.0, -2.0, 3.0])
    s.get_reaction_forces_input_port().FixValue(ctx, AbstractValue.Make(forces))
    np.testing.assert_array_equal(s.get_wrench_true_output_port().Eval(ctx),
                                  [-1.0, 2.0, -3.0, -0.1, 0.2, -0.3])


def test_sensor_state_outputs_need_no_callback():
    """The sampled signals are state output ports: no input feeds them through."""
    s = FTSensor(FTSensorConfig(), JOINT, imu_body_index=BODY, imu_point_S=POINT_S)
    ports = [s.get_wrench_measured_output_port(), s.get_saturated_output_port(),
             s.get_sample_counter_output_port(), s.get_acceleration_S_output_port()]
    for y in ports:
        for u in range(s.num_input_ports()):
            assert not s.HasDirectFeedthrough(u, y.get_index())
    assert [p.size() for p in ports] == [6, 1, 1, 3]
    assert [p.get_name() for p in ports] == ["wrench_measured", "saturated", "sample_counter",
                                             "acceleration_S"]
