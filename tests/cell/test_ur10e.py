"""The second arm: the UR10e-class URDF against Universal Robots' published DH table, and any
six-revolute URDF in the cell."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant

from drake_grind.cell.robot_models import add_grinding_arm
from drake_grind.scenarios import ScenarioError, load_scenario

UR10E_URL = "package://drake_grind/ur10e/ur10e.urdf"

# Universal Robots, "DH parameters for calculations of kinematics and dynamics", UR10e (standard
# DH: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)); typed here from the table, not read from
# the URDF.
DH_A = [0.0, -0.6127, -0.57155, 0.0, 0.0, 0.0]
DH_D = [0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655]
DH_ALPHA = [math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0]
MASS = [7.369, 13.051, 3.989, 2.1, 1.98, 0.615]
COM_DH = [(0.021, 0.0, 0.027), (0.38, 0.0, 0.158), (0.24, 0.0, 0.068), (0.0, 0.007, 0.018),
          (0.0, 0.007, 0.018), (0.0, 0.0, -0.026)]
LINKS = ["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link",
         "wrist_3_link"]


def _dh_frames(q):
    """DH frames 1..6 in the base frame (4 x 4 each)."""
    T, out = np.eye(4), []
    for i in range(6):
        c, s = math.cos(q[i]), math.sin(q[i])
        ca, sa = math.cos(DH_ALPHA[i]), math.sin(DH_ALPHA[i])
        T = T @ np.array([[c, -s * ca, s * sa, DH_A[i] * c],
                          [s, c * ca, -c * sa, DH_A[i] * s],
                          [0.0, sa, ca, DH_D[i]],
                          [0.0, 0.0, 0.0, 1.0]])
        out.append(T)
    return out


@pytest.fixture(scope="module")
def ur10e():
    plant = MultibodyPlant(1e-3)
    arm = add_grinding_arm(plant, model=UR10E_URL, q_home=np.zeros(6))
    plant.Finalize()
    return plant, arm


CONFIGS = [np.zeros(6), np.radians([165, -94, 111, -107, -90, 75]),
           *np.random.default_rng(20).uniform(-math.pi, math.pi, (4, 6))]


@pytest.mark.parametrize("q", CONFIGS, ids=[f"q{i}" for i in range(len(CONFIGS))])
def test_flange_pose_is_the_dh_table_forward_kinematics(ur10e, q):
    plant, arm = ur10e
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    X = plant.CalcRelativeTransform(ctx, plant.GetFrameByName("base_link"), arm.flange_frame)
    T = _dh_frames(q)[-1]
    np.testing.assert_allclose(X.translation(), T[:3, 3], atol=1e-9)
    np.testing.assert_allclose(X.rotation().matrix(), T[:3, :3], atol=1e-9)


@pytest.mark.parametrize("q", CONFIGS[:3], ids=["q0", "q1", "q2"])
def test_link_masses_and_centres_of_mass_are_the_published_ones(ur10e, q):
    plant, arm = ur10e
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    frames = _dh_frames(q)
    for i, name in enumerate(LINKS):
        body = plant.GetBodyByName(name, arm.arm)
        assert body.default_mass() == pytest.approx(MASS[i], rel=1e-12)
        p_W = plant.EvalBodyPoseInWorld(ctx, body).multiply(body.default_com())
        p_dh = frames[i][:3, :3] @ np.asarray(COM_DH[i]) + frames[i][:3, 3]
        np.testing.assert_allclose(p_W, p_dh, atol=1e-9, err_msg=name)


def test_joint_limits_are_read_from_the_model(ur10e):
    plant, arm = ur10e
    assert arm.joint_names == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    np.testing.assert_allclose(plant.GetPositionUpperLimits(), 2 * math.pi, rtol=1e-12)
    np.testing.assert_allclose(plant.GetPositionLowerLimits(), -2 * math.pi, rtol=1e-12)
    np.testing.assert_allclose(np.degrees(plant.GetVelocityUpperLimits()),
                               [120, 120, 180, 180, 180, 180], rtol=1e-12)
    np.testing.assert_allclose(plant.GetEffortUpperLimits(), [330, 330, 150, 56, 56, 56],
                               rtol=1e-12)
    # The project's grinder hangs beyond the sensor at the flange (3.5 kg).
    assert arm.tool_mass == pytest.approx(3.5, rel=1e-9)


def test_a_model_that_is_not_a_six_axis_arm_is_named(tmp_path):
    five = tmp_path / "five.urdf"
    from drake_grind.validation import check_model_file

    src = check_model_file("m", UR10E_URL, (".urdf",)).read_text()
    start = src.index('  <joint name="wrist_3_joint"')
    end = src.index("</transmission>", start) + len("</transmission>")
    five.write_text(src[:start] + src[end:].replace(
        '<parent link="wrist_3_link"/>', '<parent link="wrist_2_link"/>').replace(
        '  <link name="wrist_3_link">', '  <link name="unused_wrist_3_link">'))
    plant = MultibodyPlant(1e-3)
    with pytest.raises(ValueError, match="five.urdf: a grinding arm has six revolute joints; "
                       "this model has 5 revolute of 5 moving joints"):
        add_grinding_arm(plant, model=str(five))
    plant = MultibodyPlant(1e-3)
    with pytest.raises(ValueError, match="ur10e.urdf: arm.flange_frame 'tool0' is not a frame "
                       "of the arm; its frames: .*flange"):
        add_grinding_arm(plant, model=UR10E_URL, flange_frame="tool0")


def test_arm_keys_are_checked_where_the_scenario_is_loaded():
    with pytest.raises(ScenarioError, match="arm.start_joint_deg must be given"):
        load_scenario("arm-position-step", [f"arm.model={UR10E_URL}"])
    with pytest.raises(ScenarioError, match="arm.model: no such file 'robot.urdf'"):
        load_scenario("arm-position-step", ["arm.model=robot.urdf"])
    with pytest.raises(ScenarioError, match=r"arm.model must end in one of .urdf, .sdf"):
        load_scenario("arm-position-step", ["arm.model=robot.xacro"])
    with pytest.raises(ScenarioError, match=r"arm.base_pose must be \[x, y, z \(m\), roll"):
        load_scenario("arm-position-step", ["arm.base_pose=[0, 0, 0]"])
    with pytest.raises(ScenarioError, match=r"arm.start_joint_deg must have 6 entries"):
        load_scenario("blade-patch-ur10e", ["arm.start_joint_deg=[0, 0]"])


def test_base_pose_places_the_arm(ur10e):
    # The pedestal of blade-patch-ur10e: the base 0.3 m ahead and 0.3 m up, turned 30 deg.
    plant = MultibodyPlant(1e-3)
    X_WB = RigidTransform(RollPitchYaw(0.0, 0.0, math.radians(30.0)), [0.3, 0.0, 0.3])
    arm = add_grinding_arm(plant, X_WB=X_WB, model=UR10E_URL, q_home=np.zeros(6))
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    q = CONFIGS[1]
    plant.SetPositions(ctx, q)
    X = plant.CalcRelativeTransform(ctx, plant.world_frame(), arm.flange_frame)
    T = X_WB.GetAsMatrix4() @ _dh_frames(q)[-1]
    np.testing.assert_allclose(X.GetAsMatrix4(), T, atol=1e-9)


# The second arm as blade-patch-ur10e sets it up (model, pedestal, home, servo gains).
_UR = load_scenario("blade-patch-ur10e").arm
UR_ARM = [f"arm.{k}={getattr(_UR, k)}"
          for k in ("model", "base_pose", "start_joint_deg", "joint_kp", "joint_kd")]


def test_arm_position_step_runs_on_the_ur10e():
    # The paper's Fig. 14 case through the second arm (the tool model known, so that the
    # run is short): the adaptive law finds the plate where it is after its 1 mm step, and
    # the compensated reading equals the spring's force in free space (zero) and in contact.
    from drake_grind.cell.simulation import simulate_cell

    r = simulate_cell(load_scenario("arm-position-step", UR_ARM + ["compensation.mode=model"]))
    m = r.metrics
    assert r.completed and m["status"] == "completed" and m["sensor_saturated_samples"] == 0
    # Measured: force error RMS 0.22 N over the last 0.5 s before the step and the end,
    # x^_e 9.08 mm (the KR 16: 0.053 N, 9.08 mm; the UR's servos are 0.3 x as stiff, those of
    # blade-patch-ur10e).
    assert m["force_error_rms_N"] < 0.35
    np.testing.assert_allclose(r.x_e_hat[-1], 0.009, atol=2e-4)
    assert m["gravity_residual_max_N"] < 0.01
    assert abs(m["measured_force_error_N"]) < 0.2


def test_blade_job_on_the_ur10e_reaches_every_taught_point():
    # MakeGrindingJob solves the start and checks the reach of every taught point of the
    # paper's 200 x 300 mm patch (inverse kinematics within the URDF's joint limits).
    from drake_grind.job.grinding_job import MakeGrindingJob

    cell, plan = MakeGrindingJob(load_scenario("blade-patch-ur10e"), logging=False)
    assert cell.arm_model.joint_names[0] == "shoulder_pan_joint"
    assert len(plan.X_WT_all) == 143
    lo, hi = cell.plant.GetPositionLowerLimits(), cell.plant.GetPositionUpperLimits()
    assert np.all((cell.q0 > lo) & (cell.q0 < hi))
