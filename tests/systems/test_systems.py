"""The Drake systems, one at a time, against closed-form updates."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from drake_grind.analysis.linear import linearize_discrete
from drake_grind.config import (
    ControllerConfig,
    EnvironmentConfig,
    ForceSensorConfig,
    RobotLoopConfig,
    Step,
)
from drake_grind.models.adaptive import estimator_step
from drake_grind.models.impedance import discrete_coefficients
from drake_grind.systems.adaptive_impedance import AdaptiveImpedanceController
from drake_grind.systems.environment_spring import EnvironmentSpring
from drake_grind.systems.force_sensor import ForceSensor
from drake_grind.systems.robot_position_loop import RobotPositionLoop


def _controller_after_one_update(cfg, f, x, x0=0.0):
    c = AdaptiveImpedanceController(cfg, x0)
    ctx = c.CreateDefaultContext()
    c.get_force_measured_input_port().FixValue(ctx, [f])
    c.get_position_measured_input_port().FixValue(ctx, [x])
    x_before = ctx.get_discrete_state_vector().CopyToVector()
    upd = c.EvalUniquePeriodicDiscreteUpdate(ctx)
    ctx.SetDiscreteState(upd.get_vector().CopyToVector())
    return c, ctx, x_before


def test_controller_initial_command_is_robot_position_at_rest():
    c = AdaptiveImpedanceController(ControllerConfig(), 0.002)
    ctx = c.CreateDefaultContext()
    np.testing.assert_allclose(c.get_position_command_output_port().Eval(ctx), [0.002],
                               atol=1e-15)
    np.testing.assert_allclose(c.get_reference_output_port().Eval(ctx), [0.013 + 5.0 / 2e4],
                               rtol=1e-15)


def test_controller_static_initialisation_uses_eq39():
    cfg = ControllerConfig(initialisation="static")
    c = AdaptiveImpedanceController(cfg, 0.0)
    ctx = c.CreateDefaultContext()
    x = ctx.get_discrete_state_vector().CopyToVector()
    np.testing.assert_allclose(x[:2], [5.0 / 2e4] * 2, rtol=1e-15)


def test_controller_update_matches_closed_form():
    cfg = ControllerConfig()
    f, x = 7.5, 0.0105
    c, ctx, x_before = _controller_after_one_update(cfg, f, x)
    coeff = discrete_coefficients(3.0, 500.0, 2e4, 1e-3)
    x_p = coeff.a1 * x_before[0] + coeff.a2 * x_before[1] + coeff.b0 * (5.0 - f)
    k, xe = estimator_step(2e4, 0.013, x, f, r1=10.0, r2=20.0, T=1e-3, k_e_min=100.0,
                           contact_force_threshold=0.0)
    np.testing.assert_allclose(ctx.get_discrete_state_vector().CopyToVector(),
                               [x_p, x_before[0], k, xe], rtol=1e-14)
    # The estimate moved the way the sign convention says: f^ = 2e4 (0.0105 - 0.013) < f,
    # so x^_e decreases.
    assert xe < 0.013
    np.testing.assert_allclose(c.get_position_command_output_port().Eval(ctx),
                               [xe + 5.0 / k + x_p], rtol=1e-14)


def test_controller_gates_estimation_out_of_contact():
    cfg = ControllerConfig()
    _, ctx, _ = _controller_after_one_update(cfg, 0.0, 0.001)
    np.testing.assert_allclose(ctx.get_discrete_state_vector().CopyToVector()[2:],
                               [2e4, 0.013], rtol=0)
    cfg.adaptation.gate_on_contact = False
    _, ctx, _ = _controller_after_one_update(cfg, 0.0, 0.001)
    assert ctx.get_discrete_state_vector().CopyToVector()[3] < 0.013


def test_controller_projection_keeps_stiffness_estimate_positive():
    cfg = ControllerConfig()
    cfg.adaptation.r1 = 1e9  # absurd gain: the raw Euler step would go negative
    _, ctx, _ = _controller_after_one_update(cfg, 0.1, 0.02)
    np.testing.assert_allclose(ctx.get_discrete_state_vector().CopyToVector()[2], 100.0)


def test_plain_controller_uses_fixed_reference():
    cfg = ControllerConfig(x_d=0.0111)
    cfg.adaptation.enabled = False
    c = AdaptiveImpedanceController(cfg, 0.0)
    ctx = c.CreateDefaultContext()
    np.testing.assert_allclose(c.get_reference_output_port().Eval(ctx), [0.0111])


def test_controller_rejects_nan_force():
    c = AdaptiveImpedanceController(ControllerConfig(), 0.0)
    ctx = c.CreateDefaultContext()
    c.get_force_measured_input_port().FixValue(ctx, [float("nan")])
    c.get_position_measured_input_port().FixValue(ctx, [0.0])
    with pytest.raises(ValueError, match="force_measured.*nan.*must be finite"):
        c.EvalUniquePeriodicDiscreteUpdate(ctx)


def test_drake_linearize_agrees_with_autodiff_expansion_on_the_controller():
    # The controller alone (its position input held by a constant source) is a
    # single-group difference-equation system, which Drake's Linearize accepts;
    # our own expansion of the whole loop must agree with it there.
    builder = DiagramBuilder()
    c = builder.AddSystem(AdaptiveImpedanceController(ControllerConfig(), 0.0))
    x_src = builder.AddSystem(ConstantVectorSource([0.0104]))
    builder.Connect(x_src.get_output_port(), c.get_position_measured_input_port())
    builder.ExportInput(c.get_force_measured_input_port(), "force_measured")
    builder.ExportOutput(c.get_position_command_output_port(), "position_command")
    d = builder.Build()
    ctx = d.CreateDefaultContext()
    d.GetInputPort("force_measured").FixValue(ctx, [6.0])
    lin = Linearize(d, ctx, equilibrium_check_tolerance=1.0)
    A, B, C, D = linearize_discrete(d, ctx, ["force_measured"], ["position_command"],
                                    equilibrium_tolerance=1.0)
    assert lin.time_period() == 1e-3
    np.testing.assert_allclose(A, lin.A(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(B, lin.B(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(C, lin.C(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(D, lin.D(), rtol=1e-12, atol=1e-15)
    # And the impedance block of A is the companion matrix of the corrected law.
    coeff = discrete_coefficients(3.0, 500.0, 2e4, 1e-3)
    np.testing.assert_allclose(A[:2, :2], [[coeff.a1, coeff.a2], [1.0, 0.0]], rtol=1e-14)


@pytest.mark.parametrize("x, expected", [(0.009, 0.0), (0.010, 0.0), (0.0105, 7.5)])
def test_spring_is_unilateral(x, expected):
    env = EnvironmentSpring(EnvironmentConfig(k_e=15000.0, x_e=0.010))
    ctx = env.CreateDefaultContext()
    env.get_position_input_port().FixValue(ctx, [x])
    env.get_velocity_input_port().FixValue(ctx, [0.0])
    np.testing.assert_allclose(env.get_force_output_port().Eval(ctx), [expected], atol=1e-12)


def test_spring_schedules_and_damping():
    cfg = EnvironmentConfig(k_e=15000.0, x_e=0.010, b_e=100.0,
                            k_e_steps=[Step(2.5, 10000.0)], x_e_steps=[Step(1.0, 0.009)])
    env = EnvironmentSpring(cfg)
    ctx = env.CreateDefaultContext()
    env.get_position_input_port().FixValue(ctx, [0.0105])
    env.get_velocity_input_port().FixValue(ctx, [0.01])
    for t, k_e, x_e in [(0.5, 15000.0, 0.010), (1.0, 15000.0, 0.009), (3.0, 10000.0, 0.009)]:
        ctx.SetTime(t)
        np.testing.assert_allclose(env.get_surface_output_port().Eval(ctx), [k_e, x_e])
        np.testing.assert_allclose(env.get_force_output_port().Eval(ctx),
                                   [k_e * (0.0105 - x_e) + 100.0 * 0.01], rtol=1e-12)
    # Damping never pulls: retracting fast while barely in contact gives 0, not < 0.
    env.get_velocity_input_port().FixValue(ctx, [-10.0])
    assert env.get_force_output_port().Eval(ctx)[0] == 0.0


@pytest.mark.parametrize("f, noise, expected", [
    (4.98, 0.0, 5.0),        # to the nearest 0.25 N step: 4.98 + 0.1 bias = 5.08 -> 5.0
    (5.20, 0.0, 5.25),       # 5.30 -> 5.25
    (4.93, -1.0, 4.75),      # 4.93 + 0.1 - 0.2 = 4.83 -> 4.75
    (-0.32, 0.0, -0.25),     # -0.22 -> -0.25
])
def test_force_sensor_quantises_to_the_nearest_step(f, noise, expected):
    cfg = ForceSensorConfig(force_bias_N=0.1, force_noise_std_N=0.2, force_resolution_N=0.25)
    s = ForceSensor(cfg, period=1e-3)
    ctx = s.CreateDefaultContext()
    s.get_force_true_input_port().FixValue(ctx, [f])
    s.get_noise_input_port().FixValue(ctx, [noise])
    np.testing.assert_allclose(s.get_force_measured_output_port().Eval(ctx), [expected],
                               rtol=0, atol=1e-12)
    assert s.get_saturated_output_port().Eval(ctx)[0] == 0.0


def test_force_sensor_saturates_after_quantising():
    cfg = ForceSensorConfig(force_resolution_N=0.5, force_range_N=20.0)
    s = ForceSensor(cfg, period=1e-3)
    ctx = s.CreateDefaultContext()
    s.get_noise_input_port().FixValue(ctx, [0.0])
    # clipped: flagged with the code of its one channel, the normal force (7)
    for f, out, sat in [(19.8, 20.0, 0.0), (20.3, 20.0, 7.0), (-25.0, -20.0, 7.0)]:
        s.get_force_true_input_port().FixValue(ctx, [f])
        np.testing.assert_allclose(s.get_force_measured_output_port().Eval(ctx), [out],
                                   rtol=0, atol=1e-12)
        assert s.get_saturated_output_port().Eval(ctx)[0] == sat


def _run_robot(cfg, commands, period=1e-3):
    r = RobotPositionLoop(cfg, period)
    ctx = r.CreateDefaultContext()
    out = []
    for u in commands:
        r.get_position_command_input_port().FixValue(ctx, [u])
        out.append(r.get_position_output_port().Eval(ctx)[0])
        upd = r.EvalUniquePeriodicDiscreteUpdate(ctx)
        ctx.SetDiscreteState(upd.get_vector().CopyToVector())
    return np.array(out)


def test_robot_delay_shifts_by_n_samples():
    u = np.arange(1.0, 8.0)
    y = _run_robot(RobotLoopConfig(model="delay", delay_samples=3, x0=0.0), u)
    np.testing.assert_array_equal(y, [0, 0, 0, 1, 2, 3, 4])


def test_robot_ideal_is_feedthrough():
    u = np.array([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(_run_robot(RobotLoopConfig(model="ideal"), u), u)


def test_robot_second_order_matches_continuous_step_response():
    # Critically damped: x(t) = 1 - (1 + w t) e^{-w t} for a unit step, exact at samples.
    cfg = RobotLoopConfig(model="second_order", bandwidth_hz=20.0, damping_ratio=1.0)
    n = 200
    y = _run_robot(cfg, np.ones(n))
    t = np.arange(n) * 1e-3
    w = 2 * np.pi * 20.0
    np.testing.assert_allclose(y, 1 - (1 + w * t) * np.exp(-w * t), atol=1e-12)


@pytest.mark.parametrize("build, match", [
    (lambda: RobotPositionLoop(RobotLoopConfig(model="second_order", bandwidth_hz=600.0),
                               1e-3), "bandwidth_hz must be below the Nyquist"),
    (lambda: RobotPositionLoop(RobotLoopConfig(model="warp"), 1e-3), "robot.model"),
    (lambda: EnvironmentSpring(EnvironmentConfig(k_e=0.0)), "environment.k_e must be > 0"),
    (lambda: EnvironmentSpring(EnvironmentConfig(k_e_steps=[Step(1.0, -5.0)])),
     r"k_e_steps\[0\].value must be > 0"),
    (lambda: AdaptiveImpedanceController(ControllerConfig(period=0.0)),
     r"controller.period must be in \(0.0, 1.0\]"),
    (lambda: AdaptiveImpedanceController(ControllerConfig(f_d=float("nan"))),
     "controller.f_d is NaN"),
])
def test_bad_parameters_raise(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_systems_convert_to_symbolic():
    c = AdaptiveImpedanceController(ControllerConfig(), 0.0).ToSymbolic()
    env = EnvironmentSpring(EnvironmentConfig()).ToSymbolic()
    r = RobotPositionLoop(RobotLoopConfig(model="second_order"), 1e-3).ToSymbolic()
    assert c.num_input_ports() == 4 and env.num_output_ports() == 2  # with engaged
    assert r.get_position_output_port().size() == 1


def test_simulator_runs_controller_periodically():
    c = AdaptiveImpedanceController(ControllerConfig(), 0.0)
    sim = Simulator(c)
    ctx = sim.get_mutable_context()
    c.get_force_measured_input_port().FixValue(ctx, [0.0])
    c.get_position_measured_input_port().FixValue(ctx, [0.0])
    sim.AdvanceTo(2.0)
    # In free space the offset settles at x_p = f_d / k_d from its at-rest start.
    x = ctx.get_discrete_state_vector().CopyToVector()
    np.testing.assert_allclose(x[0], 5.0 / 2e4, rtol=1e-6)
