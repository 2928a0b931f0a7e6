"""Tests of drake_grind.models.gravity: F/T sensor gravity compensation (EQUATIONS.md 4.1)."""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_grind.models.gravity import (
    IDENTIFICATION_POSES_ABC_DEG,
    STANDARD_GRAVITY,
    ToolGravityModel,
    gravity_direction_from_abc,
    identification_poses_abc,
    identify_tool_gravity,
    identify_tool_gravity_abc,
    kuka_abc_of_rows,
    kuka_abc_to_rotation,
    rotation_to_kuka_abc,
    simulate_sensor_readings,
)
from drake_grind.systems.gravity_compensator import GravityCompensator, GravityCompensatorPython

G = 3.5 * 9.81  # the paper's 3.5 kg tool, N
COM = (0.012, -0.008, 0.085)  # off-axis centre of mass in S, m
B_F = (0.8, -0.5, 1.2)  # force bias, N
B_T = (0.03, -0.02, 0.01)  # torque bias, N m
MODEL = ToolGravityModel(weight=G, com_S=COM, force_bias_S=B_F, torque_bias_S=B_T)

# (A, B, C) in degrees: tool down, tilted, horizontal, generic, and the B = +-90 locks.
POSES_DEG = [
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 180.0),
    (30.0, 20.0, -150.0),
    (-70.0, -45.0, 120.0),
    (120.0, 60.0, 35.0),
    (10.0, -80.0, -10.0),
    (0.0, 90.0, 0.0),
    (45.0, -90.0, 0.0),
]


def analytic_weight(G, b, c):
    """The sensor-frame weight of EQUATIONS.md 4.1, written out independently."""
    return np.array([G * math.sin(b),
                     -G * math.cos(b) * math.sin(c),
                     -G * math.cos(b) * math.cos(c)])


# ---------------------------------------------------------------------------
# KUKA angles
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("abc_deg", POSES_DEG)
def test_rotation_matches_drake_roll_pitch_yaw(abc_deg):
    a, b, c = np.radians(abc_deg)
    R_drake = RollPitchYaw(c, b, a).ToRotationMatrix().matrix()  # Rz(A) Ry(B) Rx(C)
    np.testing.assert_allclose(kuka_abc_to_rotation(a, b, c), R_drake, rtol=0, atol=1e-15)


@pytest.mark.parametrize("abc_deg", POSES_DEG[:6])
def test_abc_round_trip(abc_deg):
    abc = np.radians(abc_deg)
    back = rotation_to_kuka_abc(kuka_abc_to_rotation(*abc))
    np.testing.assert_allclose(back, abc, rtol=0, atol=1e-12)
    # Also from a pydrake RotationMatrix, and equal to Drake's own extraction.
    R = RotationMatrix(RollPitchYaw(abc[2], abc[1], abc[0]))
    rpy = RollPitchYaw(R)
    np.testing.assert_allclose(rotation_to_kuka_abc(R), [rpy.yaw_angle(), rpy.pitch_angle(),
                                                         rpy.roll_angle()], rtol=0, atol=1e-12)


def test_float_angles_equal_drakes_roll_pitch_yaw():
    # The 1 kHz path's float extraction against Drake's, over random rotations up to
    # 0.1 deg from the gimbal lock (where both lose digits as 1 / cos B).
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(2000):
        a, c = rng.uniform(-math.pi, math.pi, 2)
        b = rng.uniform(-1.0, 1.0) * math.radians(89.9)
        R = RotationMatrix(RollPitchYaw(c, b, a))
        rpy = RollPitchYaw(R)
        got = kuka_abc_of_rows(R.matrix().tolist())
        worst = max(worst, float(np.max(np.abs(
            np.array(got) - [rpy.yaw_angle(), rpy.pitch_angle(), rpy.roll_angle()]))))
    assert worst < 1e-12


@pytest.mark.parametrize("b_deg", [90.0, -90.0])
@pytest.mark.parametrize("a_deg, c_deg", [(0.0, 0.0), (40.0, 0.0), (40.0, 25.0), (-100.0, 70.0)])
def test_abc_gimbal_lock_sets_c_zero(b_deg, a_deg, c_deg):
    R = kuka_abc_to_rotation(*np.radians([a_deg, b_deg, c_deg]))
    a, b, c = rotation_to_kuka_abc(R)
    assert c == 0.0
    np.testing.assert_allclose(b, math.radians(b_deg), rtol=0, atol=1e-12)
    # The documented choice still reproduces the rotation.
    np.testing.assert_allclose(kuka_abc_to_rotation(a, b, c), R, rtol=0, atol=1e-12)


def test_rotation_to_abc_rejects_non_rotation():
    with pytest.raises(ValueError, match="R is not a rotation matrix"):
        rotation_to_kuka_abc(2.0 * np.eye(3))
    with pytest.raises(ValueError, match="3x3"):
        rotation_to_kuka_abc(np.eye(2))
    with pytest.raises(ValueError, match="a is NaN"):
        kuka_abc_to_rotation(float("nan"), 0.0, 0.0)


# ---------------------------------------------------------------------------
# The weight
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("abc_deg", POSES_DEG)
def test_gravity_force_equals_analytic_sensor_frame_weight(abc_deg):
    a, b, c = np.radians(abc_deg)
    F = analytic_weight(G, b, c)
    w_abc = MODEL.gravity_wrench_from_abc(a, b, c)
    np.testing.assert_allclose(w_abc[:3], F, rtol=0, atol=1e-12)
    # Same from the rotation matrix (numpy and Drake), and equal to R^T [0, 0, -G].
    R = RollPitchYaw(c, b, a).ToRotationMatrix()
    np.testing.assert_allclose(R.matrix().T @ [0.0, 0.0, -G], F, rtol=0, atol=1e-12)
    np.testing.assert_allclose(MODEL.gravity_wrench_S(R), w_abc, rtol=0, atol=1e-12)
    np.testing.assert_allclose(MODEL.gravity_wrench_S(kuka_abc_to_rotation(a, b, c)), w_abc,
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("abc_deg", POSES_DEG)
def test_gravity_torque_is_com_cross_force(abc_deg):
    a, b, c = np.radians(abc_deg)
    w = MODEL.gravity_wrench_from_abc(a, b, c)
    np.testing.assert_allclose(w[3:], np.cross(COM, analytic_weight(G, b, c)), rtol=0, atol=1e-13)
    # The weight's magnitude does not depend on the pose; A does not change it at all.
    np.testing.assert_allclose(np.linalg.norm(w[:3]), G, rtol=1e-14)
    np.testing.assert_allclose(MODEL.gravity_wrench_from_abc(a + 1.0, b, c), w, rtol=0, atol=1e-13)


def test_tool_down_reads_weight_along_plus_z():
    # C = 180 deg: the tool axis +z of S points down, so the weight pulls along +z.
    w = MODEL.gravity_wrench_from_abc(0.0, 0.0, math.pi)
    np.testing.assert_allclose(w[:3], [0.0, 0.0, G], rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# Compensation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("abc_deg", POSES_DEG)
def test_compensation_returns_the_contact_wrench(abc_deg):
    a, b, c = np.radians(abc_deg)
    f_n = 12.0  # N, the workpiece pushes the tool back along -z of S
    contact = np.array([1.5, -0.7, -f_n, 0.04, 0.11, -0.02])
    F_G = analytic_weight(G, b, c)
    reading = np.concatenate([F_G, np.cross(COM, F_G)]) + np.r_[B_F, B_T] + contact
    comp = MODEL.compensate_abc(reading, a, b, c)
    np.testing.assert_allclose(comp, contact, rtol=0, atol=1e-12)
    np.testing.assert_allclose(MODEL.compensate(reading, kuka_abc_to_rotation(a, b, c)), contact,
                               rtol=0, atol=1e-12)
    assert MODEL.normal_force(comp) == pytest.approx(f_n, abs=1e-12)
    assert MODEL.normal_force(comp) > 0.0  # compression positive


def test_contact_free_reading_compensates_to_zero():
    poses = np.radians(POSES_DEG)
    readings = simulate_sensor_readings(MODEL, poses)
    for p, w in zip(poses, readings, strict=True):
        np.testing.assert_allclose(MODEL.compensate_abc(w, *p), np.zeros(6), rtol=0, atol=1e-12)


def test_simulated_readings_are_weight_plus_bias_plus_contact_plus_noise():
    poses = identification_poses_abc()
    contact = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0])
    clean = simulate_sensor_readings(MODEL, poses, contact_wrench=contact)
    expected = np.array([MODEL.gravity_wrench_from_abc(*p) for p in poses]) + np.r_[B_F, B_T]
    np.testing.assert_allclose(clean, expected + contact, rtol=0, atol=1e-12)
    noisy = simulate_sensor_readings(MODEL, np.tile(poses, (200, 1)), force_noise_N=0.05,
                                     torque_noise_Nm=0.005, seed=3)
    dev = noisy - np.tile(expected, (200, 1))
    # 2400 samples per component: the sample std is within about 3 % (2 sigma) of the true one.
    np.testing.assert_allclose(dev[:, :3].std(axis=0), 0.05, rtol=0.06)
    np.testing.assert_allclose(dev[:, 3:].std(axis=0), 0.005, rtol=0.06)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_compensation_rejects_non_finite_input(bad):
    w = np.zeros(6)
    w[2] = bad
    with pytest.raises(ValueError, match=r"wrench_measured\[2\] is .*finite"):
        MODEL.compensate_abc(w, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"wrench_measured\[2\]"):
        MODEL.compensate(w, np.eye(3))
    with pytest.raises(ValueError, match="KUKA angle b"):
        MODEL.compensate_abc(np.zeros(6), 0.0, bad, 0.0)
    with pytest.raises(ValueError, match="KUKA angle c"):
        MODEL.gravity_wrench_from_abc(0.0, 0.0, bad)
    R = np.eye(3)
    R[2, 1] = bad
    with pytest.raises(ValueError, match="R_BS has non-finite"):
        MODEL.gravity_wrench_S(R)
    with pytest.raises(ValueError, match=r"wrench_compensated\[2\]"):
        MODEL.normal_force(w)


def test_compensation_rejects_wrong_shapes():
    with pytest.raises(ValueError, match="wrench_measured must have 6 entries, got 3"):
        MODEL.compensate_abc([1.0, 2.0, 3.0], 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="R_BS is not a rotation matrix"):
        MODEL.gravity_wrench_S(3.0 * np.eye(3))


@pytest.mark.parametrize("kwargs, match", [
    (dict(weight=float("nan")), "weight is NaN"),
    (dict(weight=0.0), r"weight must be > 0 N"),
    (dict(weight=-34.0), r"weight must be > 0 N"),
    (dict(com_S=(0.0, float("nan"), 0.1)), r"com_S\[1\] is NaN"),
    (dict(com_S=(0.0, 0.1)), "com_S must have 3 entries"),
    (dict(force_bias_S=(0.0, 0.0, float("inf"))), r"force_bias_S\[2\] must be finite"),
    (dict(torque_bias_S="abc"), "torque_bias_S must be 3 real numbers"),
])
def test_model_validation(kwargs, match):
    args = dict(weight=G, com_S=COM) | kwargs
    with pytest.raises(ValueError, match=match):
        ToolGravityModel(**args)


def test_model_stores_tuples_of_floats():
    m = ToolGravityModel(weight=np.float64(G), com_S=np.array(COM))
    assert m.com_S == COM and isinstance(m.com_S, tuple) and type(m.weight) is float
    assert m.force_bias_S == (0.0, 0.0, 0.0) and m.torque_bias_S == (0.0, 0.0, 0.0)


# ---------------------------------------------------------------------------
# Identification
# ---------------------------------------------------------------------------

def _readings(poses, force_noise, torque_noise, seed):
    """Static contact-free readings built from the analytic formula plus seeded noise."""
    rng = np.random.default_rng(seed)
    W = []
    for _, b, c in poses:
        F = analytic_weight(G, b, c)
        W.append(np.concatenate([F + B_F, np.cross(COM, F) + B_T]))
    W = np.array(W)
    noise = rng.standard_normal(W.shape) * np.r_[[force_noise] * 3, [torque_noise] * 3]
    return W + noise


def _errors(model):
    return (model.weight - G, np.subtract(model.com_S, COM),
            np.subtract(model.force_bias_S, B_F), np.subtract(model.torque_bias_S, B_T))


def test_identification_poses_are_well_spread():
    poses = identification_poses_abc()
    assert poses.shape == (12, 3)
    np.testing.assert_allclose(np.degrees(poses), IDENTIFICATION_POSES_ABC_DEG, rtol=0, atol=1e-12)
    res = identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0))
    assert res.tilt_spread_deg > 45.0 and res.tilt_spread_second_axis_deg > 45.0
    assert res.condition_number < 3.0


def test_identification_is_exact_without_noise():
    poses = identification_poses_abc()
    R_list = [RollPitchYaw(c, b, a).ToRotationMatrix() for a, b, c in poses]
    res = identify_tool_gravity(R_list, _readings(poses, 0.0, 0.0, 0))
    dG, dc, dbF, dbT = _errors(res.model)
    assert abs(dG) < 1e-12
    np.testing.assert_allclose(dc, 0.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(dbF, 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dbT, 0.0, rtol=0, atol=1e-13)
    assert res.force_residual_rms_N < 1e-12 and res.torque_residual_rms_Nm < 1e-13
    assert res.n_poses == 12
    np.testing.assert_allclose(res.condition_number,
                               max(res.force_condition_number, res.torque_condition_number))
    # The force problem's condition number is cot(spread / 2) (closed form).
    np.testing.assert_allclose(res.force_condition_number,
                               1.0 / math.tan(math.radians(res.tilt_spread_deg) / 2), rtol=1e-9)


def test_identification_recovers_the_model_from_noisy_readings():
    """Noise 0.05 N / 0.005 N m on each component, 12 poses, seed 7.

    Tolerances: G 0.05 N, c 0.5 mm (tighter than the 2 mm asked for: c's standard
    error here is about 0.07 mm), force bias 0.05 N, torque bias 0.005 N m. The
    standard errors with these poses (see the Monte Carlo test below) are about
    0.017 N (G), 0.015 N (b_F), 0.002 N m (b_T), so the bounds are about 3, 3,
    2.5 and 7 standard errors; about 97 % of seeds pass all four.
    """
    poses = identification_poses_abc()
    res = identify_tool_gravity_abc(poses, _readings(poses, 0.05, 0.005, seed=7))
    dG, dc, dbF, dbT = _errors(res.model)
    np.testing.assert_allclose(res.model.weight, G, rtol=0, atol=0.05)
    np.testing.assert_allclose(res.model.com_S, COM, rtol=0, atol=0.5e-3)
    np.testing.assert_allclose(res.model.force_bias_S, B_F, rtol=0, atol=0.05)
    np.testing.assert_allclose(res.model.torque_bias_S, B_T, rtol=0, atol=0.005)
    # Residual RMS estimates the noise: sqrt((3n - p) / 3n) of it (p unknowns).
    np.testing.assert_allclose(res.force_residual_rms_N, 0.05 * math.sqrt(32 / 36), rtol=0.3)
    np.testing.assert_allclose(res.torque_residual_rms_Nm, 0.005 * math.sqrt(30 / 36), rtol=0.3)
    # Compensating a fresh contact-free reading with the identified model leaves
    # about the noise level, far below the uncompensated weight.
    fresh = _readings(poses, 0.05, 0.005, seed=8)
    left = np.array([res.model.compensate_abc(w, *p) for p, w in zip(poses, fresh, strict=True)])
    assert np.sqrt(np.mean(left[:, :3] ** 2)) < 0.1
    assert np.sqrt(np.mean(left[:, 3:] ** 2)) < 0.01


def test_identification_error_is_linear_in_the_noise():
    # Same seed, noise x10: the force estimate (a linear estimator) errs exactly 10x.
    poses = identification_poses_abc()
    e1 = _errors(identify_tool_gravity_abc(poses, _readings(poses, 0.01, 0.001, 5)).model)
    e10 = _errors(identify_tool_gravity_abc(poses, _readings(poses, 0.1, 0.01, 5)).model)
    np.testing.assert_allclose(e10[0], 10 * e1[0], rtol=1e-8)
    np.testing.assert_allclose(e10[2], 10 * e1[2], rtol=1e-8, atol=1e-12)
    # The torque step uses the identified G, so it is linear only to first order.
    np.testing.assert_allclose(e10[3], 10 * e1[3], rtol=1e-2, atol=1e-7)
    np.testing.assert_allclose(e10[1], 10 * e1[1], rtol=2e-2, atol=1e-8)


def test_identification_standard_errors_match_least_squares_theory():
    """Monte Carlo over 300 seeds: the spread of the estimates is sigma sqrt(diag((A^T A)^-1)).

    With 300 draws the sample std is within about 4 % (1 sigma) of the truth; the
    bound is 15 %.
    """
    poses = identification_poses_abc()
    s_f, s_t = 0.05, 0.005
    g = np.array([analytic_weight(1.0, b, c) for _, b, c in poses])
    A_f = np.vstack([np.column_stack([g[i], np.eye(3)]) for i in range(len(g))])
    sd_f = s_f * np.sqrt(np.diag(np.linalg.inv(A_f.T @ A_f)))

    def skew(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    A_t = np.vstack([np.hstack([-skew(G * gi), np.eye(3)]) for gi in g])
    sd_bT = s_t * np.sqrt(np.diag(np.linalg.inv(A_t.T @ A_t)))[3:]
    err = []
    for seed in range(300):
        dG, _, dbF, dbT = _errors(identify_tool_gravity_abc(
            poses, _readings(poses, s_f, s_t, seed)).model)
        err.append(np.r_[dG, dbF, dbT])
    sd = np.array(err).std(axis=0)
    np.testing.assert_allclose(sd[:4], sd_f, rtol=0.15)
    np.testing.assert_allclose(sd[4:], sd_bT, rtol=0.15)
    np.testing.assert_allclose(sd_f[0], 0.017, rtol=0.05)  # the figure quoted above


def test_identification_too_few_poses():
    poses = identification_poses_abc()[:2]
    with pytest.raises(ValueError, match="need at least 3 static poses.*got 2"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0))


def test_identification_mismatched_lengths():
    poses = identification_poses_abc()
    with pytest.raises(ValueError, match="12 poses but wrenches has 11 readings"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0)[:11])
    with pytest.raises(ValueError, match=r"wrenches must have shape \(n, 6\)"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0)[:, :3])


def test_identification_rejects_nan_reading():
    poses = identification_poses_abc()
    W = _readings(poses, 0.0, 0.0, 0)
    W[4, 3] = np.nan
    with pytest.raises(ValueError, match=r"wrenches\[4\] \(pose 4\) has non-finite"):
        identify_tool_gravity_abc(poses, W)


def test_identification_rejects_non_rotation():
    poses = identification_poses_abc()
    Rs = [kuka_abc_to_rotation(*p) for p in poses]
    Rs[2] = 1.1 * Rs[2]
    with pytest.raises(ValueError, match=r"R_BS_list\[2\] is not a rotation matrix"):
        identify_tool_gravity(Rs, _readings(poses, 0.0, 0.0, 0))


@pytest.mark.parametrize("c_deg", [
    [180.0] * 6,  # the same pose six times
    [175.0, 180.0, -175.0, 178.0, -178.0],  # tilts of a few degrees
])
def test_identification_similar_poses_cannot_separate_weight_from_bias(c_deg):
    poses = np.radians([(0.0, 0.0, c) for c in c_deg])
    with pytest.raises(ValueError, match="weight cannot be separated from the force bias; "
                                         "tilt the tool more"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0))


def test_identification_rotating_about_vertical_only_is_ill_conditioned():
    # A does not change the weight seen by the sensor.
    poses = np.radians([(a, 10.0, 170.0) for a in (0.0, 60.0, 120.0, 180.0, -60.0)])
    with pytest.raises(ValueError, match="ill-conditioned.*span only 0.00 deg"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0))


def test_identification_small_tilts_about_one_axis_cannot_separate_com_from_bias():
    poses = np.radians([(0.0, 0.0, c) for c in (160.0, 170.0, 180.0, -170.0, -160.0)])
    with pytest.raises(ValueError, match="nearly on one line.*centre of mass cannot be "
                                         "separated from the torque bias"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0))
    # Lowering the threshold lets it through (at the user's risk).
    res = identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0), min_tilt_spread_deg=1.0)
    assert res.tilt_spread_second_axis_deg < 10.0


def test_identification_wrong_sign_readings():
    poses = identification_poses_abc()
    with pytest.raises(ValueError, match="identified weight G = .* is not positive"):
        identify_tool_gravity_abc(poses, -_readings(poses, 0.0, 0.0, 0))


def test_identification_threshold_validated():
    poses = identification_poses_abc()
    with pytest.raises(ValueError, match=r"min_tilt_spread_deg must be in \[0.0, 90.0\)"):
        identify_tool_gravity_abc(poses, _readings(poses, 0.0, 0.0, 0), min_tilt_spread_deg=90.0)


# ---------------------------------------------------------------------------
# Drake system
# ---------------------------------------------------------------------------

def _fixed_context(system, wrench, abc):
    context = system.CreateDefaultContext()
    system.get_wrench_measured_input_port().FixValue(context, wrench)
    system.get_sensor_abc_input_port().FixValue(context, abc)
    return context


@pytest.mark.parametrize("abc_deg", POSES_DEG)
def test_compensator_outputs_equal_the_model(abc_deg):
    abc = np.radians(abc_deg)
    reading = simulate_sensor_readings(MODEL, [abc], force_noise_N=0.5, torque_noise_Nm=0.05,
                                       seed=1)[0]
    system = GravityCompensator(MODEL)
    context = _fixed_context(system, reading, abc)
    expected = MODEL.compensate_abc(reading, *abc)
    np.testing.assert_allclose(system.get_wrench_compensated_output_port().Eval(context),
                               expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(system.get_normal_force_output_port().Eval(context),
                               [MODEL.normal_force(expected)], rtol=0, atol=1e-12)


def test_compensator_ports_and_feedthrough():
    system = GravityCompensator(MODEL)
    assert system.get_wrench_measured_input_port().size() == 6
    assert system.get_sensor_abc_input_port().size() == 3
    assert system.get_wrench_compensated_output_port().size() == 6
    assert system.get_normal_force_output_port().size() == 1
    assert system.get_wrench_measured_input_port().get_name() == "wrench_measured"
    assert system.get_normal_force_output_port().get_name() == "normal_force"
    for u in (system.get_wrench_measured_input_port(), system.get_sensor_abc_input_port()):
        for y in (system.get_wrench_compensated_output_port(),
                  system.get_normal_force_output_port()):
            assert system.HasDirectFeedthrough(u.get_index(), y.get_index())
    assert system.model is MODEL
    with pytest.raises(ValueError, match="model must be a ToolGravityModel"):
        GravityCompensator({"weight": G})


class _CountingModel(ToolGravityModel):
    calls = []

    def compensate_direction(self, w, g):
        _CountingModel.calls.append(1)
        return super().compensate_direction(w, g)


def test_python_compensator_computes_once_for_both_outputs():
    model = _CountingModel(weight=G, com_S=COM, force_bias_S=B_F, torque_bias_S=B_T)
    system = GravityCompensatorPython(model)
    abc = np.radians([0.0, 20.0, 160.0])
    context = _fixed_context(system, np.ones(6), abc)
    _CountingModel.calls.clear()
    system.get_wrench_compensated_output_port().Eval(context)
    system.get_normal_force_output_port().Eval(context)
    system.get_wrench_compensated_output_port().Eval(context)
    assert len(_CountingModel.calls) == 1
    system.get_sensor_abc_input_port().FixValue(context, abc + 0.1)  # a new input recomputes
    system.get_normal_force_output_port().Eval(context)
    assert len(_CountingModel.calls) == 2


def test_cpp_compensator_has_no_python_callback():
    model = _CountingModel(weight=G, com_S=COM)
    _CountingModel.calls.clear()
    cpp = GravityCompensator(model, inertia=True)
    assert len(_CountingModel.calls) == 1  # the law, written once as expressions
    ctx = cpp.CreateDefaultContext()
    cpp.get_wrench_measured_input_port().FixValue(ctx, np.ones(6))
    cpp.get_sensor_abc_input_port().FixValue(ctx, [0.1, 0.2, 0.3])
    cpp.get_tool_acceleration_S_input_port().FixValue(ctx, [0.0, 0.0, 1.0])
    for name in ("wrench_compensated", "normal_force", "sensor_zero"):
        cpp.GetOutputPort(name).Eval(ctx)
    assert len(_CountingModel.calls) == 1
    assert all(type(s).__module__.startswith("pydrake") for s in cpp.GetSystems())
    with pytest.raises(ValueError, match="model must be a ToolGravityModel"):
        GravityCompensator({"weight": G})


def test_python_compensator_rejects_a_nan_sensor_angle():
    system = GravityCompensatorPython(MODEL)
    abc = np.zeros(3)
    abc[1] = np.nan
    context = _fixed_context(system, np.zeros(6), abc)
    context.SetTime(0.25)
    with pytest.raises(ValueError, match=r"input 'sensor_abc'\[1\] is nan at t = 0.250000 s"):
        system.get_normal_force_output_port().Eval(context)


def test_compensator_passes_a_nan_sensor_sample_on_for_the_supervisor_to_hold():
    system = GravityCompensator(MODEL)
    wrench = np.zeros(6)
    wrench[2] = np.nan  # F_z: the normal force
    context = _fixed_context(system, wrench, np.zeros(3))
    assert np.isnan(system.get_normal_force_output_port().Eval(context)[0])


@pytest.mark.parametrize("f_n", [0.0, 8.0])
def test_compensator_in_a_diagram_reads_the_contact_force(f_n):
    """A static tilted tool pressed with f_n: the diagram outputs f_n and the contact wrench."""
    abc = np.radians([30.0, 25.0, 150.0])
    contact = np.array([0.0, 0.0, -f_n, 0.0, 0.0, 0.0])
    reading = simulate_sensor_readings(MODEL, [abc], contact_wrench=contact)[0]
    builder = DiagramBuilder()
    sensor = builder.AddNamedSystem("sensor", ConstantVectorSource(reading))
    pose = builder.AddNamedSystem("pose", ConstantVectorSource(abc))
    comp = builder.AddNamedSystem("gravity_compensator", GravityCompensator(MODEL))
    builder.Connect(sensor.get_output_port(), comp.get_wrench_measured_input_port())
    builder.Connect(pose.get_output_port(), comp.get_sensor_abc_input_port())
    builder.ExportOutput(comp.get_normal_force_output_port(), "normal_force")
    builder.ExportOutput(comp.get_wrench_compensated_output_port(), "wrench_compensated")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    np.testing.assert_allclose(diagram.GetOutputPort("normal_force").Eval(context), [f_n],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(diagram.GetOutputPort("wrench_compensated").Eval(context), contact,
                               rtol=0, atol=1e-12)


def _compensated_before(model, reading, abc, accel):
    """The compensator's output as computed before it lost its separate cache entry."""
    w = [float(v) for v in reading]
    if model is None:
        return w
    g = gravity_direction_from_abc(*abc)
    if accel is not None:
        g = (g[0] - accel[0] / STANDARD_GRAVITY, g[1] - accel[1] / STANDARD_GRAVITY,
             g[2] - accel[2] / STANDARD_GRAVITY)
    return model.compensate_direction(w, g)


@pytest.mark.parametrize("model, inertia", [(MODEL, False), (MODEL, True), (None, False)],
                         ids=["static", "inertia", "no_model"])
def test_python_compensator_outputs_equal_the_previous_computation_bit_for_bit(model, inertia):
    system = GravityCompensatorPython(model, inertia=inertia)
    rng = np.random.default_rng(3)
    context = system.CreateDefaultContext()
    for k in range(50):
        reading = rng.normal(size=6) * [10, 10, 10, 1, 1, 1]
        abc = rng.uniform(-math.pi, math.pi, 3)
        accel = rng.normal(size=3) * 2.0 if inertia else None
        system.get_wrench_measured_input_port().FixValue(context, reading)
        system.get_sensor_abc_input_port().FixValue(context, abc)
        if inertia:
            system.get_tool_acceleration_S_input_port().FixValue(context, accel)
        expected = _compensated_before(model, reading, abc, accel)
        # normal_force first: it must compute the cached wrench itself.
        np.testing.assert_array_equal(system.get_normal_force_output_port().Eval(context),
                                      [-expected[2]], err_msg=f"sample {k}")
        np.testing.assert_array_equal(
            system.get_wrench_compensated_output_port().Eval(context), expected,
            err_msg=f"sample {k}")


def test_python_compensator_rejects_nan_acceleration_and_accepts_huge_finite_readings():
    system = GravityCompensatorPython(MODEL, inertia=True)
    context = _fixed_context(system, np.full(6, 1e308), np.zeros(3))  # the sum overflows
    system.get_tool_acceleration_S_input_port().FixValue(context, [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match=r"input 'tool_acceleration_S'\[1\] is inf at t = 0"):
        system.get_normal_force_output_port().Eval(context)
    system.get_tool_acceleration_S_input_port().FixValue(context, [0.0, 0.0, 0.0])
    assert system.get_wrench_compensated_output_port().Eval(context)[0] == 1e308
