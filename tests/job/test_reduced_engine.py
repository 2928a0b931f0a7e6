"""The reduced job engine: its servo at known values, and the engine against the arm's."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.analysis import Simulator

from drake_grind.config import FTSensorConfig
from drake_grind.models.gravity import ToolGravityModel
from drake_grind.systems.ft_sensor import FTSensor
from drake_grind.systems.tool_pose_servo import ToolPoseServo

T = 0.004
R_DOWN = RotationMatrix.MakeXRotation(math.pi)  # tool z pointing down (-z of W)
X_WT0 = RigidTransform(R_DOWN, [0.5, 0.0, 0.3])
X_ST = RigidTransform([0.0, 0.0, 0.2])  # TCP 0.2 m along S's z
D0 = np.array([0.0, 0.0, -0.001])  # 1 mm stand-off


def _servo():
    return ToolPoseServo(X_WT0, X_ST, tool_body_index=2, measuring_joint_index=1,
                         num_bodies=4, num_joints=3,
                         gravity=ToolGravityModel(weight=20.0, com_S=(0.0, 0.0, 0.1)),
                         period=T, max_correction_m=5e-5, max_acceleration=1.0,
                         initial_correction=D0)


def _context(servo, request, applied=()):
    ctx = servo.CreateDefaultContext()
    servo.get_X_WT_nominal_input_port().FixValue(ctx, X_WT0)
    servo.get_correction_T_input_port().FixValue(ctx, np.asarray(request, dtype=float))
    servo.get_applied_spatial_force_input_port().FixValue(ctx, list(applied))
    return ctx


def test_servo_starts_at_rest_at_the_stand_off():
    servo = _servo()
    ctx = _context(servo, D0)
    poses = servo.get_body_poses_output_port().Eval(ctx)
    assert len(poses) == 4
    # p_WS = p_WT0 + R (d0 - p_ST): the tool flipped, S 0.201 m above the TCP's nominal
    np.testing.assert_allclose(poses[2].translation(), [0.5, 0.0, 0.501], rtol=0, atol=1e-15)
    np.testing.assert_allclose(poses[2].rotation().matrix(), R_DOWN.matrix(), atol=1e-15)
    np.testing.assert_allclose(poses[0].GetAsMatrix4(), np.eye(4), atol=0)
    V = servo.get_body_spatial_velocities_output_port().Eval(ctx)[2]
    np.testing.assert_allclose(V.get_coeffs(), np.zeros(6), atol=0)


def test_servo_ramps_to_the_corrected_target_over_a_cycle():
    servo = _servo()
    ctx = _context(servo, D0 + [0.0, 0.0, 1e-5])  # inside both limits: not limited
    sim = Simulator(servo, ctx)
    for t, z in ((0.001, 0.501 - 0.25e-5), (0.002, 0.501 - 0.5e-5), (0.0039, 0.501 - 0.975e-5)):
        sim.AdvanceTo(t)
        p = servo.get_body_poses_output_port().Eval(ctx)[2].translation()
        np.testing.assert_allclose(p, [0.5, 0.0, z], rtol=0, atol=1e-14)
        # 1e-5 m over the 4 ms cycle along the tool's z (world -z), held to its end
        V = servo.get_body_spatial_velocities_output_port().Eval(ctx)[2]
        np.testing.assert_allclose(V.translational(), [0.0, 0.0, -2.5e-3], atol=1e-12)
        np.testing.assert_allclose(V.rotational(), np.zeros(3), atol=1e-15)
    assert servo.get_limited_cycles_output_port().Eval(ctx)[0] == 0.0
    np.testing.assert_allclose(servo.get_correction_applied_output_port().Eval(ctx),
                               D0 + [0.0, 0.0, 1e-5], atol=1e-18)


def test_servo_limits_the_correction_as_the_robot_interface_does():
    servo = _servo()
    ctx = _context(servo, D0 + [0.0, 0.0, 1e-3])  # 1 mm at once: far over both limits
    Simulator(servo, ctx).AdvanceTo(0.001)
    # from rest, the rate may change by a_max T = 4e-3 m/s: a 1.6e-5 m step this cycle
    np.testing.assert_allclose(servo.get_correction_applied_output_port().Eval(ctx),
                               D0 + [0.0, 0.0, 1.6e-5], rtol=0, atol=1e-15)
    assert servo.get_limited_cycles_output_port().Eval(ctx)[0] == 1.0


def test_servo_rotates_the_tool_along_the_nominal():
    servo = _servo()
    ctx = _context(servo, D0)
    R_new = RotationMatrix.MakeXRotation(0.004) @ R_DOWN  # 4 mrad about world x
    servo.get_X_WT_nominal_input_port().FixValue(ctx, RigidTransform(R_new, [0.5, 0, 0.3]))
    sim = Simulator(servo, ctx)
    sim.AdvanceTo(0.002)
    X_WS = servo.get_body_poses_output_port().Eval(ctx)[2]
    half = RotationMatrix.MakeXRotation(0.002) @ R_DOWN
    np.testing.assert_allclose(X_WS.rotation().matrix(), half.matrix(), atol=1e-15)
    V = servo.get_body_spatial_velocities_output_port().Eval(ctx)[2]
    np.testing.assert_allclose(V.rotational(), [1.0, 0.0, 0.0], atol=1e-12)  # 4e-3 rad / T
    # the corrected TCP, 1 mm up the tool axis from the nominal, moves on the chord
    # (R_new - R) d0 / T; S, 0.2 m further up, swings with it: v_S = v_T + w x r,
    # r = R(t) [0, 0, -0.2]
    v_T = (R_new.matrix() - R_DOWN.matrix()) @ D0 / T
    r = half.matrix() @ [0.0, 0.0, -0.2]
    np.testing.assert_allclose(V.translational(), v_T + np.cross([1.0, 0.0, 0.0], r),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(V.translational()[1], -0.201, rtol=0, atol=1e-6)


def test_reaction_holds_the_weight_and_the_contact_force():
    servo = _servo()
    push = ExternallyAppliedSpatialForce()
    push.body_index = BodyIndex(2)
    push.p_BoBq_B = np.array([0.01, 0.0, 0.2])  # at the wheel, 1 cm off the axis
    push.F_Bq_W = SpatialForce(np.zeros(3), np.array([0.0, 0.0, 10.0]))  # 10 N up
    ctx = _context(servo, D0, [push])
    F = servo.get_reaction_forces_output_port().Eval(ctx)
    assert len(F) == 3
    # on the tool, in S (z down): contact [0, 0, -10] N with (0.01, 0, 0.2) x F = (0, 0.1, 0)
    # N m; weight [0, 0, 20] N at the centre of mass on the axis (no torque). The reaction
    # is minus their sum.
    np.testing.assert_allclose(F[1].translational(), [0.0, 0.0, -10.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(F[1].rotational(), [0.0, -0.1, 0.0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(F[0].get_coeffs(), np.zeros(6), atol=0)
    # ... which the F/T sensor reads as the tool's load on it, [F; tau]
    sensor = FTSensor(FTSensorConfig(), 1)
    sctx = sensor.CreateDefaultContext()
    sensor.get_reaction_forces_input_port().FixValue(sctx, F)
    sensor.get_noise_input_port().FixValue(sctx, np.zeros(6))
    np.testing.assert_allclose(sensor.get_wrench_true_output_port().Eval(sctx),
                               [0.0, 0.0, 10.0, 0.0, 0.1, 0.0], rtol=0, atol=1e-12)


def test_servo_outputs_follow_the_state_at_the_same_time():
    # The motion is computed once a step and kept while the time and the state stay: a
    # new state at the same time (another context, a reset) gives the new pose, velocity
    # and reaction.
    servo = _servo()
    ctx = _context(servo, D0)
    ports = (servo.get_body_poses_output_port(), servo.get_body_spatial_velocities_output_port(),
             servo.get_reaction_forces_output_port())
    before = [p.Eval(ctx) for p in ports]
    np.testing.assert_allclose(before[0][2].translation(), [0.5, 0.0, 0.501], atol=1e-15)
    x = ctx.get_discrete_state(0).CopyToVector()
    x[3:6] += [0.0, 0.004, 0.0]  # the target 4 mm along y; the ramp at its start (t = t_k)
    x[6:15] = RotationMatrix.MakeZRotation(0.5).matrix().ravel()  # R_{k-1}: 0.5 rad about z
    x[19] = -0.5 * T
    ctx.SetDiscreteState(x)
    X_WS = ports[0].Eval(ctx)[2]
    R = RotationMatrix.MakeZRotation(0.5).matrix()
    # half-way along the ramp (t - t_k = T / 2), S 0.2 m up the tool's z from the TCP
    np.testing.assert_allclose(X_WS.translation(),
                               [0.5, 0.002, 0.301] - R @ [0.0, 0.0, 0.2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(X_WS.rotation().matrix(), R, atol=0)
    np.testing.assert_allclose(ports[1].Eval(ctx)[2].translational(), [0.0, 1.0, 0.0],
                               rtol=0, atol=1e-13)  # 4 mm over T = 4 ms
    # the weight in the turned sensor frame: still along its z (a turn about z)
    np.testing.assert_allclose(ports[2].Eval(ctx)[1].translational(), [0.0, 0.0, 20.0],
                               rtol=0, atol=1e-12)
    ctx.SetDiscreteState(servo.CreateDefaultContext().get_discrete_state(0).CopyToVector())
    np.testing.assert_allclose(ports[0].Eval(ctx)[2].translation(), [0.5, 0.0, 0.501],
                               atol=1e-15)


def test_engine_names_are_checked():
    from drake_grind.job.grinding_job import MakeGrindingJob
    from drake_grind.scenarios import load_scenario

    sc = load_scenario("blade-patch", ["workpiece.patch_mm=[800,300,60,40]"])
    with pytest.raises(ValueError, match="engine must be one of arm, reduced, got 'fast'"):
        MakeGrindingJob(sc, engine="fast")


def test_cli_run_takes_the_engine():
    from drake_grind.cli.parser import build_parser

    args = build_parser().parse_args(["run", "--engine", "reduced"])
    assert args.engine == "reduced"
    assert build_parser().parse_args(["run"]).engine == "arm"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["run", "--engine", "fast"])


# -- against the arm engine ---------------------------------------------------------

PATCH = ["workpiece.patch_mm=[800,300,60,40]", "compensation.mode=model"]


@pytest.fixture(scope="module")
def both():
    from drake_grind.job.run import run_job
    from drake_grind.scenarios import load_scenario

    sc = load_scenario("blade-patch", PATCH)
    return run_job(sc, engine="arm"), run_job(sc, engine="reduced")


def test_reduced_engine_grinds_as_the_arm(both):
    arm, red = both
    assert arm.completed and red.completed
    assert red.metrics["engine"] == "reduced" and arm.metrics["engine"] == "arm"
    ma, mr = arm.metrics, red.metrics
    # Tolerances measured on this patch (README, Performance): the reduced engine lacks the
    # arm's servo vibration, so its force is smoother; its mean and its removal agree.
    assert abs(mr["force_mean_N"] - ma["force_mean_N"]) <= 0.2
    assert abs(mr["force_error_rms_N"] - ma["force_error_rms_N"]) <= 0.1
    assert abs(mr["force_fluctuation_max_N"] - ma["force_fluctuation_max_N"]) <= 0.6
    assert abs(mr["t_first_contact_s"] - ma["t_first_contact_s"]) <= 0.002
    assert abs(mr["impact_peak_N"] - ma["impact_peak_N"]) <= 0.2
    np.testing.assert_allclose(mr["removed_volume_mm3"], ma["removed_volume_mm3"], rtol=0.1)
    n = min(len(arm.t), len(red.t))
    np.testing.assert_allclose(red.t[:n], arm.t[:n], atol=1e-12)
    np.testing.assert_allclose(red.tcp_position[:n], arm.tcp_position[:n], rtol=0, atol=5e-4)
    da, dr = arm.removal_map.removal_depth, red.removal_map.removal_depth
    rms = float(np.sqrt(np.mean((dr - da) ** 2)))
    assert rms <= 0.25 * float(da[da > 0].mean())


def test_run_jobs_takes_the_engine(both):
    """A job sweep's runner runs the reduced engine: the samples of run_job's."""
    from drake_grind.job.run import run_jobs
    from drake_grind.scenarios import load_scenario

    [r] = run_jobs([load_scenario("blade-patch", PATCH)], jobs=1, engine="reduced")
    assert r.metrics["engine"] == "reduced"
    np.testing.assert_array_equal(r.force, both[1].force)
    np.testing.assert_array_equal(r.tcp_position, both[1].tcp_position)


def test_print_validation(both, capsys):  # the README's numbers (-s to see them)
    arm, red = both
    da, dr = arm.removal_map.removal_depth, red.removal_map.removal_depth
    with capsys.disabled():
        for k in ("force_mean_N", "force_error_rms_N", "force_fluctuation_max_N",
                  "impact_peak_N", "t_first_contact_s", "removed_volume_mm3",
                  "removal_depth_mean_um", "residual_mark_height_um", "wall_time_s"):
            print(f"\n{k}: arm {arm.metrics[k]:.4f} reduced {red.metrics[k]:.4f}", end="")
        rms = float(np.sqrt(np.mean((dr - da) ** 2)))
        print(f"\nremoval map rms diff {1e6 * rms:.3f} um of mean {1e6 * da[da > 0].mean():.3f}")
        n = min(len(arm.t), len(red.t))
        print("tcp max diff mm", 1e3 * np.abs(red.tcp_position[:n] - arm.tcp_position[:n]).max())
