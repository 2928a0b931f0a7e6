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
from drake_grind.systems.ft_sensor import FTSensor, FTSensorPython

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
def test_reference_samples_equal_the_numpy_update_bit_for_bit(case, imu):
    cfg, faults = CASES[case]
    s = FTSensorPython(cfg, JOINT, imu_body_index=BODY if imu else None,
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


# ---------------------------------------------------------------------------
# FTSensor (the C++ law) against FTSensorPython (the reference law)
# ---------------------------------------------------------------------------

ACTIVE = FTSensorConfig(force_noise_std_N=0.5, torque_noise_std_Nm=0.02, lowpass_hz=80.0,
                        force_resolution_N=0.25, torque_resolution_Nm=0.01,
                        force_range_N=20.0, torque_range_Nm=2.0)


def _fix(s, ctx, t, forces, noise, poses=None, vels=None, accs=None):
    ctx.SetTime(t)
    s.get_reaction_forces_input_port().FixValue(ctx, AbstractValue.Make(forces))
    s.get_noise_input_port().FixValue(ctx, noise)
    if poses is not None:
        s.get_body_poses_input_port().FixValue(ctx, AbstractValue.Make(poses))
        s.get_body_spatial_velocities_input_port().FixValue(ctx, AbstractValue.Make(vels))
        s.get_body_spatial_accelerations_input_port().FixValue(ctx, AbstractValue.Make(accs))


def _outputs(s, ctx):
    return {s.get_output_port(i).get_name(): s.get_output_port(i).Eval(ctx).copy()
            for i in range(s.num_output_ports())}


QUANTISED = FTSensorConfig(force_noise_std_N=0.5, torque_noise_std_Nm=0.02,
                           force_resolution_N=0.25, torque_resolution_Nm=0.01,
                           force_range_N=20.0, torque_range_Nm=2.0, force_bias_N=[0.0, 0.0, 0.0],
                           torque_bias_Nm=[0.0, 0.0, 0.0])  # no low-pass, no bias: exact ties


@pytest.mark.parametrize("case, imu", [("default", True), ("active", False), ("active", True),
                                       ("quantised", False)],
                         ids=["default-imu", "active-no_imu", "active-imu", "quantised"])
def test_cpp_sensor_equals_the_python_law_on_every_output(case, imu):
    """1000 samples (and the initial one, and the second sample at t = 0 the simulator
    takes), low-pass, quantisation and saturation active: every output within 1e-12."""
    cfg = {"default": FTSensorConfig(), "active": ACTIVE, "quantised": QUANTISED}[case]
    args = (cfg, JOINT, BODY if imu else None, POINT_S if imu else (0.0, 0.0, 0.0))
    cpp, ref = FTSensor(*args), FTSensorPython(*args)
    assert not cpp.python_path
    ctxs = {cpp: cpp.CreateDefaultContext(), ref: ref.CreateDefaultContext()}
    rng = np.random.default_rng(11)
    clipped, ties = set(), 0
    for k in range(1000):
        _, _, _, _, forces, poses, vels, accs = _inputs(rng, k, 15.0)
        noise = rng.standard_normal(6)
        if k % 97 == 5:  # true F = [0.125, -0.375, 0.625] N: ties of 0.25 N (with no bias)
            noise = np.zeros(6)
            forces[JOINT] = SpatialForce([0.0, 0.0, 0.0], [-0.125, 0.375, -0.625])
            ties += 1
        for s, ctx in ctxs.items():
            _fix(s, ctx, k * 1e-3, forces, noise, *((poses, vels, accs) if imu else ()))
            if k == 0:
                s.ExecuteInitializationEvents(ctx)
        if k == 0:
            got, want = _outputs(cpp, ctxs[cpp]), _outputs(ref, ctxs[ref])
            for name in want:
                np.testing.assert_allclose(got[name], want[name], rtol=0, atol=1e-12,
                                           err_msg=f"{name} at initialisation")
        for s, ctx in ctxs.items():
            ctx.SetDiscreteState(s.EvalUniquePeriodicDiscreteUpdate(ctx))
        got, want = _outputs(cpp, ctxs[cpp]), _outputs(ref, ctxs[ref])
        assert got.keys() == want.keys()
        for name in want:
            np.testing.assert_allclose(got[name], want[name], rtol=0, atol=1e-12,
                                       err_msg=f"{name} at sample {k}")
        clipped.add(int(want["saturated"][0]))
    assert want["sample_counter"][0] == 1001.0  # the initial sample and 1000 periodic
    if case != "default":  # the sequence did exercise the clip on several channels
        assert {0, 1, 2, 3} <= clipped, clipped


def _one_sample(s, wrench_true):
    """The initial sample of ``s`` for a true wrench (no noise)."""
    ctx = s.CreateDefaultContext()
    forces = [SpatialForce(np.zeros(3), np.zeros(3))] * 3
    w = np.asarray(wrench_true, dtype=float)
    forces[JOINT] = SpatialForce(-w[3:], -w[:3])  # wrench_true = -[f; tau]
    _fix(s, ctx, 0.0, forces, np.zeros(6))
    s.ExecuteInitializationEvents(ctx)
    return _outputs(s, ctx)


ZERO_BIAS = dict(force_bias_N=[0.0, 0.0, 0.0], torque_bias_Nm=[0.0, 0.0, 0.0])


@pytest.mark.parametrize("cls", [FTSensor, FTSensorPython], ids=["cpp", "python"])
def test_quantisation_rounds_half_to_even(cls):
    s = cls(FTSensorConfig(force_resolution_N=0.25, torque_resolution_Nm=0.5, **ZERO_BIAS),
            JOINT)
    # y / res = 0.5, 1.5, 2.5 | -0.5, 2.4999999999999996, 3.5 (ties go to the even integer)
    out = _one_sample(s, [0.125, 0.375, 0.625, -0.25, 1.2499999999999998, 1.75])
    np.testing.assert_array_equal(out["wrench_measured"], [0.0, 0.5, 0.5, -0.0, 1.0, 2.0])


@pytest.mark.parametrize("cls", [FTSensor, FTSensorPython], ids=["cpp", "python"])
def test_saturation_clips_and_flags_the_first_clipped_channel(cls):
    s = cls(FTSensorConfig(force_range_N=10.0, torque_range_Nm=1.0, **ZERO_BIAS), JOINT)
    out = _one_sample(s, [3.0, 9.999, -10.5, 0.5, 1.5, -7.0])
    np.testing.assert_array_equal(out["wrench_measured"], [3.0, 9.999, -10.0, 0.5, 1.0, -1.0])
    assert out["saturated"][0] == 3.0  # F_z, below -range, the first of three
    out = _one_sample(s, [10.0, -10.0, 0.0, 1.0, -1.0, 0.0])  # on the range: not clipped
    assert out["saturated"][0] == 0.0
    out = _one_sample(s, [np.nan, 0.0, 0.0, 0.0, 0.0, 1.0 + 1e-12])  # NaN passes, unflagged
    assert np.isnan(out["wrench_measured"][0]) and out["saturated"][0] == 6.0


@pytest.mark.parametrize("faults", [[], [FaultConfig(kind="stale", start=0.0015,
                                                     duration=0.001)]],
                         ids=["cpp", "python_with_faults"])
def test_sensor_samples_at_initialisation_and_every_period_in_a_simulator(faults):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

    b = DiagramBuilder()
    s = b.AddNamedSystem("ft_sensor", FTSensor(FTSensorConfig(lowpass_hz=100.0), 0,
                                               faults=faults))
    assert s.python_path == bool(faults)
    F = b.AddSystem(ConstantValueSource(AbstractValue.Make(
        [SpatialForce([0.0, 0.0, 0.0], [0.0, 0.0, -10.0])])))
    n = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    b.Connect(F.get_output_port(), s.get_reaction_forces_input_port())
    b.Connect(n.get_output_port(), s.get_noise_input_port())
    sim = Simulator(b.Build())
    sim.Initialize()
    ctx = s.GetMyContextFromRoot(sim.get_context())
    alpha = 1.0 - math.exp(-2.0 * math.pi * 100.0 * 1e-3)
    y = 0.0
    expected_counter = {0.0: 2.0, 0.0009: 2.0, 0.0011: 3.0, 0.0031: 5.0}
    if faults:  # stale from 1.5 to 2.5 ms: the sample at 2 ms is not taken
        expected_counter[0.0031] = 4.0
    assert s.get_sample_counter_output_port().Eval(ctx)[0] == 1.0
    y = alpha * (10.0 + 1.2)  # the initial sample of F_z = 10 N + bias 1.2 N
    assert s.get_wrench_measured_output_port().Eval(ctx)[2] == pytest.approx(y, abs=1e-12)
    for t, count in expected_counter.items():
        sim.AdvanceTo(t)
        assert s.get_sample_counter_output_port().Eval(ctx)[0] == count, t
    k = int(expected_counter[0.0031])  # samples so far: y_k = 11.2 (1 - (1 - alpha)^k)
    np.testing.assert_allclose(s.get_wrench_measured_output_port().Eval(ctx)[2],
                               11.2 * (1.0 - (1.0 - alpha) ** k), rtol=0, atol=1e-12)


def test_cpp_sensor_has_one_python_reader_and_no_other_callback():
    s = FTSensor(ACTIVE, JOINT, imu_body_index=BODY, imu_point_S=POINT_S)
    kinds = sorted(type(sub).__name__ for sub in s.GetSystems()
                   if not type(sub).__module__.startswith("pydrake"))
    # the reader: a callback every step, its initialisation event once a run
    assert kinds == ["FTSensorReader"]
    assert FTSensor(ACTIVE, JOINT, faults=[FaultConfig(kind="nan", start=0.1,
                                                       duration=0.1)]).python_path
