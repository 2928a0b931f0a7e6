"""RobotInterface: the closed-form differential-IK step against Drake's QP, the fallback to
the QP near a joint limit and a singularity, the set-point ramp, and the error paths."""

import math
import warnings

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from drake_grind.cell.robot_models import add_grinding_arm, home_joint_positions
from drake_grind.systems.robot_interface import (
    CLOSED_FORM_MAX_CONDITION,
    RobotInterface,
    closed_form_joint_velocities,
)

DT = 0.004  # s, the KUKA RSI cycle
#: |closed form - QP| allowed, rad/s: the QP (an LP here, solved by CLP) returns its vertex
#: to machine precision when no limit is active (measured 3.4e-16 rad/s over a job).
TOL_V = 1e-12


@pytest.fixture(scope="module")
def arm():
    plant = MultibodyPlant(time_step=1e-3)
    model = add_grinding_arm(plant)
    plant.Finalize()
    return plant, model


def _limits(plant):
    return ((plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()),
            (plant.GetVelocityLowerLimits(), plant.GetVelocityUpperLimits()))


def _kinematics(plant, model, q):
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    W = plant.world_frame()
    X = plant.CalcRelativeTransform(ctx, W, model.tcp_frame)
    J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, model.tcp_frame,
                                          np.zeros(3), W, W)
    return X, J


def _qp(plant, q, V, J):
    n = len(q)
    (lo_q, hi_q), (lo_v, hi_v) = _limits(plant)
    params = DifferentialInverseKinematicsParameters(n, n)
    params.set_time_step(DT)
    params.set_joint_position_limits((lo_q, hi_q))
    params.set_joint_velocity_limits((lo_v, hi_v))
    params.set_joint_centering_gain(np.zeros((n, n)))
    return np.asarray(DoDifferentialInverseKinematics(q, np.zeros(n), V, J,
                                                      params).joint_velocities).ravel()


def _condition(J):
    sv = np.linalg.svd(J, compute_uv=False)
    return sv[0] / sv[-1]


def _interface(plant, model, q0, limit_m=5e-3):
    return RobotInterface(plant, model.arm, model.tcp_frame, q0, period=DT,
                          max_correction_m=5e-5, max_acceleration=1.0,
                          tracking_error_limit_m=limit_m)


def _step(robot, X_nominal, correction=(0.0, 0.0, 0.0)):
    """One update of ``robot`` from its initial state: returns (q_cmd, v_next)."""
    ctx = robot.CreateDefaultContext()
    robot.get_X_WT_nominal_input_port().FixValue(ctx, X_nominal)
    robot.get_correction_T_input_port().FixValue(ctx, np.asarray(correction, dtype=float))
    ctx.SetDiscreteState(robot.EvalUniquePeriodicDiscreteUpdate(ctx))
    ctx.SetTime(DT)  # the end of the ramp: desired_state = [q_cmd, v_next]
    x = robot.get_desired_state_output_port().Eval(ctx)
    n = len(x) // 2
    return x[:n], x[n:]


def _V_towards(plant, model, q, X_target):
    """The interface's desired spatial velocity from q to X_target (its documented law)."""
    X, _ = _kinematics(plant, model, q)
    aa = (X_target.rotation() @ X.rotation().inverse()).ToAngleAxis()
    return np.concatenate([aa.axis() * aa.angle() / DT,
                           (X_target.translation() - X.translation()) / DT])


# ------------------------------------------------------------------------------------
# The closed form where it applies.
# ------------------------------------------------------------------------------------

WELL_CONDITIONED = [
    np.zeros(6),
    np.radians([20.0, 5.0, -10.0, 30.0, -15.0, 40.0]),
    np.radians([-35.0, -10.0, 15.0, -60.0, 25.0, -90.0]),
]


@pytest.mark.parametrize("offset", WELL_CONDITIONED, ids=["home", "turned", "other"])
def test_closed_form_step_equals_the_qp_on_a_well_conditioned_configuration(arm, offset):
    plant, model = arm
    q = home_joint_positions() + offset
    X, J = _kinematics(plant, model, q)
    assert _condition(J) < 100.0
    (pos, vel) = _limits(plant)
    rng = np.random.default_rng(5)
    for _ in range(20):
        # A cycle's worth of target motion: up to 50 um and 2 mrad, as the interface sees.
        V = np.concatenate([rng.normal(size=3) * 2e-3, rng.normal(size=3) * 50e-6]) / DT
        v_cf = closed_form_joint_velocities(J, V, q, DT, pos, vel)
        assert v_cf is not None
        v_qp = _qp(plant, q, V, J)
        np.testing.assert_allclose(v_cf, v_qp, rtol=0, atol=TOL_V)
        np.testing.assert_allclose(J @ v_cf, V, rtol=0, atol=1e-12)
        X_cf, _ = _kinematics(plant, model, q + DT * v_cf)
        X_qp, _ = _kinematics(plant, model, q + DT * v_qp)
        np.testing.assert_allclose(X_cf.translation(), X_qp.translation(), rtol=0, atol=1e-14)


def test_interface_update_equals_the_qp_step_where_the_closed_form_applies(arm):
    plant, model = arm
    q0 = home_joint_positions() + WELL_CONDITIONED[1]
    robot = _interface(plant, model, q0)
    X0, J = _kinematics(plant, model, q0)
    X_target = X0 @ RigidTransform(RotationMatrix.MakeZRotation(1e-3), [30e-6, -20e-6, 40e-6])
    q_cmd, v_next = _step(robot, X_target)
    v_qp = _qp(plant, q0, _V_towards(plant, model, q0, X_target), J)
    np.testing.assert_allclose(v_next, v_qp, rtol=0, atol=TOL_V)
    np.testing.assert_allclose(q_cmd, q0 + DT * v_qp, rtol=0, atol=DT * TOL_V)


# ------------------------------------------------------------------------------------
# The QP where the closed form does not apply.
# ------------------------------------------------------------------------------------

def test_qp_is_used_near_a_joint_limit(arm):
    plant, model = arm
    (pos, vel) = _limits(plant)
    q = home_joint_positions()
    q[1] = pos[1][1] - 1e-4  # A2 0.1 mrad below its upper limit
    X, J = _kinematics(plant, model, q)
    assert _condition(J) < CLOSED_FORM_MAX_CONDITION  # well conditioned: the limit decides
    v_want = np.zeros(6)
    v_want[1] = 0.1  # rad/s towards the limit: 0.4 mrad in the cycle
    V = J @ v_want
    assert closed_form_joint_velocities(J, V, q, DT, pos, vel) is None
    v_qp = _qp(plant, q, V, J)
    # The QP scales the motion down to stop at the limit: alpha = 1e-4 / 4e-4.
    np.testing.assert_allclose(v_qp, 0.25 * v_want, rtol=0, atol=1e-9)
    # The interface takes that step.
    X_target, _ = _kinematics(plant, model, q + DT * v_want)
    robot = _interface(plant, model, q)
    q_cmd, v_next = _step(robot, X_target)
    np.testing.assert_allclose(v_next, _qp(plant, q, _V_towards(plant, model, q, X_target), J),
                               rtol=0, atol=TOL_V)
    assert q_cmd[1] <= pos[1][1] + 1e-12


def test_qp_is_used_near_the_wrist_singularity(arm):
    plant, model = arm
    (pos, vel) = _limits(plant)
    q = home_joint_positions()
    q[4] = 1e-6  # A5 straight: A4 and A6 line up
    X, J = _kinematics(plant, model, q)
    assert _condition(J) > CLOSED_FORM_MAX_CONDITION
    V = np.array([0.0, 0.0, 0.0, 5e-6, -3e-6, 2e-6]) / DT
    assert closed_form_joint_velocities(J, V, q, DT, pos, vel) is None
    X_target = RigidTransform(X.rotation(), X.translation() + DT * V[3:])
    robot = _interface(plant, model, q)
    _, v_next = _step(robot, X_target)
    np.testing.assert_allclose(v_next, _qp(plant, q, _V_towards(plant, model, q, X_target), J),
                               rtol=0, atol=TOL_V)


def test_closed_form_declines_velocity_limits_and_bad_jacobians(arm):
    plant, model = arm
    (pos, vel) = _limits(plant)
    q = home_joint_positions()
    _, J = _kinematics(plant, model, q)
    v_want = np.zeros(6)
    v_want[5] = 1.01 * vel[1][5]  # A6 just above its speed limit
    assert closed_form_joint_velocities(J, J @ (0.99 * v_want / 1.01), q, DT, pos,
                                        vel) is not None
    assert closed_form_joint_velocities(J, J @ v_want, q, DT, pos, vel) is None
    V = np.full(6, 1e-3)
    assert closed_form_joint_velocities(J[:, :5], V, q, DT, pos, vel) is None  # not square
    assert closed_form_joint_velocities(np.zeros((6, 6)), V, q, DT, pos, vel) is None
    bad = J.copy()
    bad[2, 3] = np.nan
    assert closed_form_joint_velocities(bad, V, q, DT, pos, vel) is None
    assert closed_form_joint_velocities(J, V * np.nan, q, DT, pos, vel) is None


# ------------------------------------------------------------------------------------
# The set-point ramp, the state outputs and the error paths.
# ------------------------------------------------------------------------------------

def test_desired_state_ramps_within_the_cycle_as_before(arm):
    plant, model = arm
    q0 = home_joint_positions()
    robot = _interface(plant, model, q0)
    ctx = robot.CreateDefaultContext()
    X0, _ = _kinematics(plant, model, q0)
    robot.get_X_WT_nominal_input_port().FixValue(
        ctx, X0 @ RigidTransform([20e-6, 10e-6, -30e-6]))
    robot.get_correction_T_input_port().FixValue(ctx, np.zeros(3))
    ctx.SetDiscreteState(robot.EvalUniquePeriodicDiscreteUpdate(ctx))  # the update at t = 0
    ctx.SetTime(DT)
    x_end = robot.get_desired_state_output_port().Eval(ctx).copy()
    q, v = x_end[:6], x_end[6:]
    assert np.abs(v).max() > 0.0
    for t in (-0.001, 0.0, 0.001, 0.0025, 0.004, 0.006, 0.0039999):
        ctx.SetTime(t)
        # The previous computation: q - (1 - frac) dt v with frac clipped to [0, 1].
        frac = min(max((t - 0.0) / DT, 0.0), 1.0)
        expected = np.concatenate([q - (1.0 - frac) * DT * v, v])
        np.testing.assert_array_equal(robot.get_desired_state_output_port().Eval(ctx), expected,
                                      err_msg=f"t = {t}")


def test_interface_state_outputs(arm):
    plant, model = arm
    q0 = home_joint_positions()
    robot = RobotInterface(plant, model.arm, model.tcp_frame, q0, period=DT,
                           max_correction_m=5e-5, max_acceleration=1.0,
                           tracking_error_limit_m=5e-3, initial_correction=(0.0, 0.0, -0.01))
    ctx = robot.CreateDefaultContext()
    X0, _ = _kinematics(plant, model, q0)
    robot.get_X_WT_nominal_input_port().FixValue(ctx, X0 @ RigidTransform([0.0, 0.0, 0.01]))
    np.testing.assert_array_equal(robot.get_correction_applied_output_port().Eval(ctx),
                                  [0.0, 0.0, -0.01])
    robot.get_correction_T_input_port().FixValue(ctx, [0.0, 0.0, 0.0])  # 10 mm: limited
    ctx.SetDiscreteState(robot.EvalUniquePeriodicDiscreteUpdate(ctx))
    d = robot.get_correction_applied_output_port().Eval(ctx)
    # The first cycle from rest: the acceleration limit, a_max dt^2 = 1.6e-5 m.
    np.testing.assert_allclose(d, [0.0, 0.0, -0.01 + 1.0 * DT * DT], rtol=0, atol=1e-15)
    assert robot.get_limited_cycles_output_port().Eval(ctx)[0] == 1.0
    ctx.SetTime(DT)  # the end of the ramp: the command itself
    ctx_p = plant.CreateDefaultContext()
    plant.SetPositions(ctx_p, robot.get_desired_state_output_port().Eval(ctx)[:6])
    np.testing.assert_allclose(robot.get_actuation_feedforward_output_port().Eval(ctx),
                               -plant.CalcGravityGeneralizedForces(ctx_p), rtol=0, atol=1e-12)
    for y in (robot.get_correction_applied_output_port(), robot.get_limited_cycles_output_port(),
              robot.get_actuation_feedforward_output_port()):
        for u in range(robot.num_input_ports()):
            assert not robot.HasDirectFeedthrough(u, y.get_index())


def test_a_huge_finite_correction_is_approached_like_any_far_one(arm):
    # 1e200 m squares to inf: the interface must still move towards it under its limits
    # (the first cycle from rest: a_max dt^2 along the step), not stand still, and not warn
    plant, model = arm
    q0 = home_joint_positions()
    robot = RobotInterface(plant, model.arm, model.tcp_frame, q0, period=DT,
                           max_correction_m=5e-5, max_acceleration=1.0,
                           tracking_error_limit_m=5e-3, initial_correction=(0.0, 0.0, 0.0))
    ctx = robot.CreateDefaultContext()
    X0, _ = _kinematics(plant, model, q0)
    robot.get_X_WT_nominal_input_port().FixValue(ctx, X0)
    robot.get_correction_T_input_port().FixValue(ctx, [0.0, 0.0, 1e200])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ctx.SetDiscreteState(robot.EvalUniquePeriodicDiscreteUpdate(ctx))
    d = robot.get_correction_applied_output_port().Eval(ctx)
    np.testing.assert_allclose(d, [0.0, 0.0, 1.0 * DT * DT], rtol=1e-12, atol=0)
    assert robot.get_limited_cycles_output_port().Eval(ctx)[0] == 1.0


def test_interface_errors_are_unchanged(arm):
    plant, model = arm
    q0 = home_joint_positions()
    X0, _ = _kinematics(plant, model, q0)
    robot = _interface(plant, model, q0)
    with pytest.raises(RuntimeError, match=r"robot interface: the requested correction is not "
                                           r"finite at t = 0.000 s \(\[0.0, nan, 0.0\] m\)"):
        _step(robot, X0, correction=(0.0, math.nan, 0.0))
    # Half a metre in one cycle: the speed limits hold the joints back, the TCP lags.
    with pytest.raises(RuntimeError, match=r"robot interface: the TCP cannot follow its target "
                                           r"at t = 0.000 s \(lag \d+\.\d mm > 5.0 mm; target"):
        _step(robot, X0 @ RigidTransform([0.5, 0.0, 0.0]))
    # Started beyond a joint limit: no joint motion satisfies the limits.
    q_out = q0.copy()
    q_out[1] = plant.GetPositionUpperLimits()[1] + 0.2
    robot = _interface(plant, model, q_out)
    X_out, _ = _kinematics(plant, model, q_out)
    with pytest.raises(RuntimeError, match=r"robot interface: no joint motion reaches the TCP "
                                           r"target at t = 0.000 s \(target p = .* m; smallest "
                                           r"singular value of the Jacobian .*\): the target is "
                                           r"out of reach or at a singularity"):
        _step(robot, X_out)
