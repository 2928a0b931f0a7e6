"""The grinding cell: sensor, compensation, identification, contact, the loop through the arm."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.tree import BodyIndex

from drake_grind.cell.grinding_cell import MakeGrindingCell
from drake_grind.cell.identification import MakeSensorRig, identify_tool_in_cell
from drake_grind.cell.robot_models import home_joint_positions
from drake_grind.cell.simulation import simulate_cell
from drake_grind.config import ArmScenario, FTSensorConfig, Step, SurfaceConfig
from drake_grind.line.simulation import simulate_line
from drake_grind.models.gravity import ToolGravityModel
from drake_grind.models.penetration import SurfaceGeometry
from drake_grind.scenarios import ScenarioError, load_scenario
from drake_grind.systems.environment_spring_3d import EnvironmentSpring3D
from drake_grind.systems.ft_sensor import FTSensor

G0 = 9.81
TOOL_MASS = 3.5  # kg, the paper's Table 2 (tool and wheel)


def test_config_servo_defaults_match_models():
    from drake_grind import config
    from drake_grind.cell import robot_models as models

    assert config.DEFAULT_JOINT_KP == models.DEFAULT_JOINT_KP
    assert config.DEFAULT_JOINT_KD == models.DEFAULT_JOINT_KD


# ----------------------------------------------------------------------------------
# The F/T sensor on the arm, no contact: it reads the tool weight rotated into S.
# ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def quiet_rig():
    sc = ArmScenario()
    sc.sensor.force_bias_N = [0.0, 0.0, 0.0]
    sc.sensor.torque_bias_Nm = [0.0, 0.0, 0.0]
    return MakeSensorRig(sc)


POSES_DEG = [(0, 0, 0), (40, -30, 60), (-80, 45, -120), (150, 20, 10), (10, -40, 170)]


@pytest.mark.parametrize("wrist_deg", POSES_DEG)
def test_sensor_reads_rotated_tool_weight_without_contact(quiet_rig, wrist_deg):
    q = home_joint_positions()
    q[3:6] += np.radians(wrist_deg)
    R_WS, w = quiet_rig.read_static(q, settle_s=0.2)
    G = quiet_rig.arm_model.tool_mass * G0
    np.testing.assert_allclose(G, TOOL_MASS * G0, rtol=1e-12)
    F_expected = R_WS.T @ np.array([0.0, 0.0, -G])
    np.testing.assert_allclose(w[:3], F_expected, atol=1e-6)
    # Torque about S: c x F with the tool's centre of mass c in S.
    c = np.asarray(quiet_rig.arm_model.tool_com_S)
    np.testing.assert_allclose(w[3:], np.cross(c, F_expected), atol=1e-6)
    # And compensation with the true tool model leaves (well) under 1e-6 N.
    model = ToolGravityModel(weight=G, com_S=tuple(c))
    comp = model.compensate(w, R_WS)
    assert np.abs(comp[:3]).max() < 1e-6
    assert np.abs(comp[3:]).max() < 1e-6


def test_identification_in_cell_recovers_tool_and_bias_from_noisy_readings():
    sc = load_scenario("arm-position-step", ["sensor.force_noise_std_N=0.05",
                                             "sensor.torque_noise_std_Nm=0.005"])
    ident = identify_tool_in_cell(sc, home_joint_positions())
    m = ident.model
    # Noise 0.05 N averaged over 50 samples x 12 poses: the standard errors are about
    # 0.003 N (weight, bias) and 0.02 mm (centre of mass); the tolerances are ~5 sigma.
    np.testing.assert_allclose(m.weight, TOOL_MASS * G0, atol=0.02)
    rig = MakeSensorRig(sc)
    np.testing.assert_allclose(m.com_S, rig.arm_model.tool_com_S, atol=0.5e-3)
    np.testing.assert_allclose(m.force_bias_S, sc.sensor.force_bias_N, atol=0.02)
    np.testing.assert_allclose(m.torque_bias_S, sc.sensor.torque_bias_Nm, atol=0.002)
    assert ident.n_poses == 12


# ----------------------------------------------------------------------------------
# The instrument model, on a fixed reaction wrench.
# ----------------------------------------------------------------------------------

def _sensor_reading(cfg, F_on_tool, noise=None, steps=1):
    noise = np.zeros(6) if noise is None else noise
    s = FTSensor(cfg, measuring_joint_index=0)
    ctx = s.CreateDefaultContext()
    forces = [SpatialForce(np.asarray(F_on_tool[3:]), np.asarray(F_on_tool[:3]))]
    s.get_reaction_forces_input_port().FixValue(ctx, AbstractValue.Make(forces))
    s.get_noise_input_port().FixValue(ctx, noise)
    for _ in range(steps):
        ctx.SetDiscreteState(s.EvalUniquePeriodicDiscreteUpdate(ctx))  # every state group
    return (s.get_wrench_measured_output_port().Eval(ctx),
            s.get_saturated_output_port().Eval(ctx)[0])


def test_sensor_sign_bias_noise_quantisation():
    cfg = FTSensorConfig(force_bias_N=[1.0, 2.0, 3.0], torque_bias_Nm=[0.1, 0.2, 0.3],
                         force_noise_std_N=0.5, torque_noise_std_Nm=0.05,
                         force_resolution_N=0.25, torque_resolution_Nm=0.0)
    noise = np.array([1.0, -1.0, 0.0, 2.0, 0.0, -2.0])
    # The reaction is the force ON the tool; the sensor reports the tool's force on it.
    # Raw force reading off the 0.25 N grid: -10.07 + 1 + 0.5, 0.33 + 2 - 0.5, 5.2 + 3.
    w, sat = _sensor_reading(cfg, [10.07, -0.33, -5.2, 0.0, 1.0, 0.0], noise)
    raw = np.array([-8.57, 1.83, 8.2])
    np.testing.assert_allclose(w[:3], [-8.5, 1.75, 8.25], rtol=0, atol=1e-12)
    assert np.all(np.abs(w[:3] - raw) <= 0.125 + 1e-12)   # to the nearest step
    # Torques are not quantised (resolution 0): sign, bias and noise only.
    np.testing.assert_allclose(w[3:], [0.0 + 0.1 + 0.1, -1.0 + 0.2, 0.0 + 0.3 - 0.1],
                               rtol=0, atol=1e-12)
    assert sat == 0.0


def test_sensor_torque_quantisation_off_the_grid():
    cfg = FTSensorConfig(force_bias_N=[0, 0, 0], torque_bias_Nm=[0, 0, 0],
                         torque_resolution_Nm=0.01)
    w, _ = _sensor_reading(cfg, [0.0, 0.0, 0.0, -0.0349, 0.0151, 1.2345])
    np.testing.assert_allclose(w[3:], [0.03, -0.02, -1.23], rtol=0, atol=1e-12)
    np.testing.assert_allclose(w[:3], 0.0, rtol=0, atol=0)


def test_sensor_saturation_is_flagged_not_silent():
    cfg = FTSensorConfig(force_bias_N=[0, 0, 0], torque_bias_Nm=[0, 0, 0], force_range_N=50.0)
    w, sat = _sensor_reading(cfg, [0.0, 0.0, 80.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(w[2], -50.0)
    assert sat == 3.0  # F_z, the third channel (SATURATED_CHANNELS)
    w, sat = _sensor_reading(cfg, [0.0, 0.0, 10.0, 0.0, 12.0, 0.0])
    assert sat == 5.0  # tau_y past its 10 N m


def test_sensor_lowpass_step_response():
    fc, rate = 50.0, 1000.0
    cfg = FTSensorConfig(force_bias_N=[0, 0, 0], torque_bias_Nm=[0, 0, 0], lowpass_hz=fc,
                         rate_hz=rate)
    n = 10
    w, _ = _sensor_reading(cfg, [0.0, 0.0, -1.0, 0.0, 0.0, 0.0], steps=n)
    alpha = 1.0 - math.exp(-2 * math.pi * fc / rate)
    np.testing.assert_allclose(w[2], 1.0 - (1.0 - alpha) ** n, rtol=1e-12)


@pytest.mark.parametrize("field, value, match", [
    ("rate_hz", 0.0, r"sensor.rate_hz must be in \(0.0"),
    ("force_noise_std_N", -0.1, "sensor.force_noise_std_N must be >= 0"),
    ("lowpass_hz", 600.0, "sensor.lowpass_hz must be below half the sample rate"),
    ("force_range_N", 0.0, "sensor.force_range_N must be > 0"),
    ("force_bias_N", [0.0, float("nan"), 0.0], r"sensor.force_bias_N\[1\] is NaN"),
])
def test_bad_sensor_parameters_raise(field, value, match):
    cfg = FTSensorConfig()
    setattr(cfg, field, value)
    with pytest.raises(ValueError, match=match):
        FTSensor(cfg, measuring_joint_index=0)


def test_bad_arm_yaml_key_is_named():
    with pytest.raises(ScenarioError, match="unknown key 'sensor.rate'"):
        load_scenario("arm-position-step", ["sensor.rate=500"])


# ----------------------------------------------------------------------------------
# The 3-D contact.
# ----------------------------------------------------------------------------------

def _spring_force(surface: SurfaceConfig, X_WS: RigidTransform, p0, x0, z0, R2=0.0375,
                  tcp_offset=0.22):
    geom = SurfaceGeometry(surface, p0, x0, z0)
    X_ST = RigidTransform([0.0, 0.0, tcp_offset])
    env = EnvironmentSpring3D(surface, geom, tool_body_index=BodyIndex(0), X_ST=X_ST,
                              wheel_outer_radius=R2)
    ctx = env.CreateDefaultContext()
    env.get_body_poses_input_port().FixValue(ctx, AbstractValue.Make([X_WS]))
    env.get_body_spatial_velocities_input_port().FixValue(
        ctx, AbstractValue.Make([SpatialVelocity(np.zeros(3), np.zeros(3))]))
    return env, ctx


def test_plate_contact_force_is_k_e_times_depth_and_tilt_adds_rim_depth():
    # Tool pointing down (S z = -W z); plate 10 mm below the TCP start p0 = (0, 0, 0.3).
    R_down = RollPitchYaw(math.pi, 0.0, 0.0).ToRotationMatrix()
    p0 = np.array([0.0, 0.0, 0.3])
    z0 = np.array([0.0, 0.0, -1.0])
    surface = SurfaceConfig(k_e=15000.0, x_e=0.010)
    for depth in (0.0005, 0.002):
        p_T = p0 + (0.010 + depth) * z0
        X_WS = RigidTransform(R_down, p_T - 0.22 * z0)
        env, ctx = _spring_force(surface, X_WS, p0, [1.0, 0.0, 0.0], z0)
        np.testing.assert_allclose(env.get_normal_force_output_port().Eval(ctx)[0],
                                   15000.0 * depth, rtol=1e-9)
        # Straight down, the force acts along the tool axis only: F_S = (0, 0, -f_n).
        np.testing.assert_allclose(env.get_contact_force_S_output_port().Eval(ctx),
                                   [0.0, 0.0, -15000.0 * depth], atol=1e-9)
    # Tilted by theta about the tool's y: the deepest rim point is R2 sin(theta) deeper.
    theta = math.radians(2.15)
    R_tilt = R_down @ RollPitchYaw(0.0, theta, 0.0).ToRotationMatrix()
    p_T = p0 + 0.010 * z0
    X_WS = RigidTransform(R_tilt, p_T - 0.22 * R_tilt.col(2))
    env, ctx = _spring_force(surface, X_WS, p0, [1.0, 0.0, 0.0], z0)
    np.testing.assert_allclose(env.get_normal_force_output_port().Eval(ctx)[0],
                               15000.0 * 0.0375 * math.sin(theta), rtol=1e-9)


@pytest.mark.parametrize("v_W, scale", [
    ([0.05, 0.02, 0.0], 1.0),              # sliding along the plate
    ([0.0, -0.09, 0.003], 1.0),            # with a normal component (no damping here)
    ([0.0003, -0.0004, 0.0], 0.5),         # below sliding_speed_eps (1 mm/s): scaled down
])
def test_friction_opposes_sliding_with_size_mu_f_n(v_W, scale):
    # Tool straight down, 1 mm into the plate, moving with v_W (no rotation).
    R_down = RollPitchYaw(math.pi, 0.0, 0.0).ToRotationMatrix()
    p0 = np.array([0.0, 0.0, 0.3])
    z0 = np.array([0.0, 0.0, -1.0])
    surface = SurfaceConfig(k_e=15000.0, x_e=0.010, mu=0.3)
    p_T = p0 + 0.011 * z0
    X_WS = RigidTransform(R_down, p_T - 0.22 * z0)
    env, ctx = _spring_force(surface, X_WS, p0, [1.0, 0.0, 0.0], z0)
    env.get_body_spatial_velocities_input_port().FixValue(
        ctx, AbstractValue.Make([SpatialVelocity(np.zeros(3), np.asarray(v_W))]))
    f_n = env.get_normal_force_output_port().Eval(ctx)[0]
    np.testing.assert_allclose(f_n, 15.0, rtol=1e-9)
    F = env.get_contact_force_W_output_port().Eval(ctx)
    n = np.array([0.0, 0.0, 1.0])                    # the plate's outward normal
    np.testing.assert_allclose(F @ n, f_n, rtol=1e-12)
    v_t = np.asarray(v_W) - (np.asarray(v_W) @ n) * n
    F_t = F - (F @ n) * n
    # Against the sliding, of size mu f_n (a fraction of it below eps).
    np.testing.assert_allclose(F_t, -scale * 0.3 * f_n * v_t / np.linalg.norm(v_t),
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(F_t), scale * 0.3 * 15.0, rtol=1e-9)
    # The same force on the tool body, and in S (the sensor frame).
    applied = env.get_applied_spatial_force_output_port().Eval(ctx)[0]
    np.testing.assert_allclose(applied.F_Bq_W.translational(), F, rtol=1e-12)
    np.testing.assert_allclose(env.get_contact_force_S_output_port().Eval(ctx),
                               R_down.matrix().T @ F, rtol=1e-12, atol=1e-12)


def test_no_contact_means_no_applied_force():
    R_down = RollPitchYaw(math.pi, 0.0, 0.0).ToRotationMatrix()
    p0 = np.array([0.0, 0.0, 0.3])
    z0 = np.array([0.0, 0.0, -1.0])
    X_WS = RigidTransform(R_down, p0 - 0.22 * z0)
    env, ctx = _spring_force(SurfaceConfig(x_e=0.010), X_WS, p0, [1.0, 0.0, 0.0], z0)
    assert env.get_applied_spatial_force_output_port().Eval(ctx) == []
    assert env.get_normal_force_output_port().Eval(ctx)[0] == 0.0


def test_concave_cylinder_penetration_is_radial():
    cfg = SurfaceConfig(kind="concave_cylinder", radius=0.5, x_e=0.010)
    p0 = np.array([0.0, 0.0, 0.0])
    geom = SurfaceGeometry(cfg, p0, [1.0, 0.0, 0.0], [0.0, 0.0, -1.0])
    # Axis at (0, 0, 0.49) along x; points at radius 0.5 + d from it are d deep.
    ang = np.radians([0.0, 30.0, -45.0])
    pts = np.column_stack([np.zeros(3), 0.503 * np.sin(ang), 0.49 - 0.503 * np.cos(ang)])
    depth, normals = geom.penetration(pts, 0.010)
    np.testing.assert_allclose(depth, 0.003, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(normals[0], [0.0, 0.0, 1.0], atol=1e-12)


# ----------------------------------------------------------------------------------
# The loop through the arm against the 1-D model.
# ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def arm_runs():
    return {name: simulate_cell(load_scenario(name))
            for name in ("arm-position-step", "arm-stiffness-step")}


@pytest.fixture(scope="module")
def line_runs():
    return {name: simulate_line(load_scenario(name, [
        "controller.adaptation.contact_force_threshold=0.5"]))
        for name in ("position-step", "stiffness-step")}


@pytest.mark.parametrize("arm, line", [("arm-position-step", "position-step"),
                                       ("arm-stiffness-step", "stiffness-step")])
def test_arm_reaches_f_d_and_agrees_with_1d_model(arm_runs, line_runs, arm, line):
    a, b = arm_runs[arm].metrics, line_runs[line].metrics
    assert a["completed"] and not a["contact_lost"]
    # Steady force: within 0.1 N (2 % of F_d) of the 1-D model, which reaches F_d exactly;
    # the difference is the joint servos' compliance (x measured != x commanded).
    np.testing.assert_allclose(arm_runs[arm].force[-1], line_runs[line].force[-1], atol=0.1)
    # Settling after the step within 0.08 s of the 1-D model, and inside 0.5 s. (The arm
    # settles 0.05 N below F_d, i.e. half-way to the edge of the +-2 % band, so it enters
    # the band later when the force approaches from below, as after the stiffness drop:
    # measured 0.218 s vs 0.162 s; after the position step 0.219 s vs 0.236 s.)
    assert a["settling_time_step_s"] is not None and a["settling_time_step_s"] <= 0.5
    np.testing.assert_allclose(a["settling_time_step_s"], b["settling_time_step_s"],
                               atol=0.08)
    # After contact: both settle within 0.5 s (the arm approaches at the interface's
    # 12.5 mm/s, the ideal 1-D loop faster, so the impacts differ).
    assert a["settling_time_contact_s"] is not None and a["settling_time_contact_s"] <= 0.5
    # The two-stage touch-down presses on to 0.9 F_d before the hand-over: the impact
    # stays within 10 % of F_d (issue 18), and reaches F_d's neighbourhood.
    assert 0.95 * 5.0 < a["peak_force_N"] <= 1.10 * 5.0
    # The compensated sensor is what the environment applies (noise-free runs).
    assert abs(a["measured_force_error_N"]) < 1e-3
    assert a["gravity_residual_max_N"] < 1e-2


def test_reorient_holds_force_while_abc_sweep():
    r = simulate_cell(load_scenario("arm-reorient"))
    m = r.metrics
    assert m["completed"] and not m["contact_lost"]
    assert min(m["sensor_abc_span_deg"]) > 20.0
    after = r.t > m["t_handover_s"] + m["settling_time_handover_s"]
    assert r.t[after][0] < 2.5  # settled before the sweep starts
    # Sensor noise 0.05 N: the true force stays within 0.5 N of 10 N through the sweep.
    assert np.abs(r.force[after] - 10.0).max() < 0.5
    assert m["force_error_rms_N"] < 0.2
    # Identification from the noisy sensor: errors far below what would matter.
    assert abs(m["identification_weight_error_N"]) < 0.02
    assert m["identification_com_error_mm"] < 0.5


def test_without_compensation_the_weight_is_taken_for_contact():
    r = simulate_cell(load_scenario("arm-reorient", ["compensation.mode=none",
                                                     "duration=3.0"]))
    # The raw reading's -Fz is about -G cos(tilt) < 0 at rest: the controller sees no
    # contact force, pushes on, and the true force ends far above F_d... or the run
    # loses contact; either way it is far from F_d.
    assert abs(r.force[-1] - 10.0) > 5.0


# ----------------------------------------------------------------------------------
# Errors that must be clear.
# ----------------------------------------------------------------------------------

def test_unreachable_start_pose_is_a_clear_error():
    sc = load_scenario("arm-position-step", ["arm.tcp_start_xyz=[2.5, 0.0, 0.5]"])
    with pytest.raises(ValueError, match="unreachable pose"):
        MakeGrindingCell(sc)


def test_unreachable_path_stops_the_run_with_a_clear_error_and_keeps_samples():
    sc = load_scenario("arm-reorient", [
        "sweep.angle_deg=110", "sweep.start_time=0.1", "sweep.duration=1.0",
        "surface.radius=1.5", "duration=1.5", "compensation.mode=model"])
    r = simulate_cell(sc)
    assert not r.completed
    assert "robot interface" in r.error and "out of reach or at a singularity" in r.error
    assert r.t.size > 100  # what was computed before is kept


def test_diagram_is_named_and_exports_ports(tmp_path):
    from drake_grind.cell.grinding_cell import diagram_graphviz

    cell = MakeGrindingCell(load_scenario("arm-position-step", ["compensation.mode=model"]))
    names = {s.get_name() for s in cell.diagram.GetSystems()}
    assert {"plant", "ft_sensor", "compensator", "controller", "target", "robot_interface",
            "environment", "ft_noise"} <= names
    for port in ("normal_force", "force_measured", "wrench_measured", "position_command"):
        assert cell.diagram.HasOutputPort(port)
    files = diagram_graphviz(cell.diagram, tmp_path / "cell")
    text = files[0].read_text()
    assert text.startswith("digraph") and "robot_interface" in text
    # readable without Graphviz: each input port and what feeds it
    ports = (tmp_path / "cell_ports.txt").read_text()
    assert "supervisor (SafetySupervisor)" in ports
    assert "in  force_measured               <- supervisor.force_filtered" in ports
    assert "in  position_command             <- supervisor.position_command" in ports


def test_surface_step_schedule_is_validated():
    with pytest.raises(ValueError, match=r"surface.x_e_steps\[1\].time must be >="):
        SurfaceConfig(x_e_steps=[Step(2.0, 0.01), Step(1.0, 0.009)]).validate()
