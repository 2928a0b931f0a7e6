"""The force laws of controller.kind, one system at a time: the first steps of each new law
against a hand computation, the contract (ports, no feedthrough, bumpless transfer), and
the kinds' mapping."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from drake_grind.config import CONTROLLER_KINDS, ControllerConfig
from drake_grind.systems.adaptive_impedance import AdaptiveImpedanceController
from drake_grind.systems.force_controller import (
    CONTROLLER_SYSTEMS,
    MakeForceController,
    check_force_controller,
)
from drake_grind.systems.pi_force import PiForceController
from drake_grind.systems.rls_impedance import RlsImpedanceController
from drake_grind.systems.variable_impedance import VariableImpedanceController

T = 1e-3


def _steps(system, f, x, n, engaged=None):
    """Fix the inputs, take ``n`` periodic updates; the states after each."""
    ctx = system.CreateDefaultContext()
    system.GetInputPort("force_measured").FixValue(ctx, [f])
    system.GetInputPort("position_measured").FixValue(ctx, [x])
    if engaged is not None:
        system.GetInputPort("engaged").FixValue(ctx, [engaged])
    states = []
    for _ in range(n):
        upd = system.EvalUniquePeriodicDiscreteUpdate(ctx)
        ctx.SetDiscreteState(upd.get_vector().CopyToVector())
        states.append(ctx.get_discrete_state_vector().CopyToVector())
    return ctx, states


def test_each_kind_builds_its_law():
    assert tuple(CONTROLLER_SYSTEMS) == CONTROLLER_KINDS
    for kind in CONTROLLER_KINDS:
        c = MakeForceController(ControllerConfig(kind=kind))
        assert isinstance(c, CONTROLLER_SYSTEMS[kind])
        check_force_controller(c)
    assert isinstance(MakeForceController(ControllerConfig()), AdaptiveImpedanceController)


def test_variable_impedance_first_steps_by_hand():
    # m = 3 kg, b = 500 N s/m, T = 1 ms, sigma = 0.01, x_d = 10.25 mm, start at x0 = 10.5 mm
    # (x_p0 = 0.25 mm); f = 7.5 N, so e = -2.5 N; the tool measured where it started.
    c = VariableImpedanceController(ControllerConfig(kind="variable-impedance"), 0.0105)
    ctx, s = _steps(c, 7.5, 0.0105, 2)
    x_p0 = 0.0105 - 0.01025
    # x_p(k) = [(2m + bT) x_p(k-1) - m x_p(k-2) + T^2 (e + b Phi)] / (m + bT); Phi(0) = 0
    x_p1 = (6.5 * x_p0 - 3.0 * x_p0 + 1e-6 * (-2.5 + 0.0)) / 3.5
    phi1 = 0.0 + 0.01 * (-2.5) / 500.0  # -5e-5 m/s
    x_p2 = (6.5 * x_p1 - 3.0 * x_p0 + 1e-6 * (-2.5 + 500.0 * phi1)) / 3.5
    phi2 = phi1 + 0.01 * (-2.5) / 500.0
    np.testing.assert_allclose(s[0], [x_p1, x_p0, phi1], rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(s[1], [x_p2, x_p1, phi2], rtol=1e-13, atol=1e-18)
    np.testing.assert_allclose(c.get_position_command_output_port().Eval(ctx),
                               [0.01025 + x_p2], rtol=1e-15)


def test_variable_impedance_freezes_phi_out_of_contact():
    c = VariableImpedanceController(ControllerConfig(kind="variable-impedance"), 0.0)
    _, s = _steps(c, 0.0, 0.0, 3)
    assert s[-1][2] == 0.0
    # the free-space approach is m x'' + b x' = f_d: x_p moves into the part
    assert s[-1][0] > s[-1][1] > -0.01025


def test_pi_force_first_steps_by_hand():
    cfg = ControllerConfig(kind="pi-force")
    k_p, k_i = cfg.pi_force.k_p, cfg.pi_force.k_i
    alpha = 1.0 - math.exp(-2.0 * math.pi * 5.0 * 1e-3)
    c = PiForceController(cfg, 0.0105)
    ctx, s = _steps(c, 3.0, 0.0105, 2)  # e = 2 N
    ef1 = 0.0 + alpha * (2.0 - 0.0)
    i1 = (0.0105 - 0.01025) + k_i * 1e-3 * ef1
    ef2 = ef1 + alpha * (2.0 - ef1)
    i2 = i1 + k_i * 1e-3 * ef2
    np.testing.assert_allclose(s[0], [ef1, i1], rtol=1e-13)
    np.testing.assert_allclose(s[1], [ef2, i2], rtol=1e-13)
    np.testing.assert_allclose(c.get_position_command_output_port().Eval(ctx),
                               [0.01025 + k_p * ef2 + i2], rtol=1e-14)


def test_integral_laws_keep_their_command_within_max_lead_of_the_tool():
    # The tool does not move (a saturated robot) while the error persists: the command
    # stops max_lead (0.2 mm) ahead of it, and Phi stops adapting there.
    for kind in ("pi-force", "variable-impedance"):
        cfg = ControllerConfig(kind=kind)
        c = MakeForceController(cfg, 0.0105)
        ctx, s = _steps(c, 1.0, 0.0105, 600)
        cmd = c.get_position_command_output_port().Eval(ctx)[0]
        # within the lead (for pi-force up to the P part of the last filtered error)
        assert 0.0105 + 2e-4 - 1e-9 <= cmd <= 0.0105 + 2e-4 + cfg.pi_force.k_p * 4.0, kind
        if kind == "variable-impedance":
            np.testing.assert_allclose(s[-1][2], s[-2][2], rtol=0)


def test_rls_first_step_by_hand():
    cfg = ControllerConfig(kind="rls")
    c = RlsImpedanceController(cfg, 0.0105)
    P0 = c.initial_covariance
    _, (s1,) = _steps(c, 7.5, 0.0105, 1)
    # RLS from theta0 = [2e4, 260] with one sample (10.5 mm, 7.5 N): see tests/models/test_rls
    x, f = 0.0105, 7.5
    eps = f - (2e4 * x - 260.0)
    g1, g2 = P0[0] * x, -P0[2]
    r = x * g1 - g2
    k_e, k_x = 2e4 + g1 / (1 + r) * eps, 260.0 + g2 / (1 + r) * eps
    # not yet identified: the reference keeps k^_e0 and puts the surface where the force
    # says, x_a = x - f / k_a
    x_a = x - f / 2e4
    x_d = x_a + 5.0 / 2e4
    # x_c = [(2m + bT) x_c1 - m x_c2 + T^2 (e + k_d x^_d)] / (m + bT + k_d T^2)
    x_c = (6.5 * x - 3.0 * x + 1e-6 * (5.0 - 7.5 + 2e4 * x_d)) / 3.52
    np.testing.assert_allclose(s1[[0, 1, 2, 3]], [x_c, x, k_e, k_x], rtol=1e-12)
    np.testing.assert_allclose(s1[[7, 8]], [2e4, x_a], rtol=1e-12)


@pytest.mark.parametrize("kind", CONTROLLER_KINDS)
def test_not_engaged_the_command_tracks_the_tool(kind):
    """Bumpless transfer, the contract: while engaged is 0 the next command is where the
    tool is, whatever the force, and the law's state is at rest there."""
    c = MakeForceController(ControllerConfig(kind=kind), 0.0)
    ctx, _ = _steps(c, 2.0, 0.0123, 2, engaged=0.0)
    np.testing.assert_allclose(c.get_position_command_output_port().Eval(ctx), [0.0123],
                               rtol=1e-12, atol=1e-15)
    # and engaging from there moves the command by a sample's worth (here 11 um at most),
    # not a jump (a tenth of the supervisor's 1 mm step limit; from x0 it would be 12 mm)
    c.get_engaged_input_port().FixValue(ctx, [1.0])
    upd = c.EvalUniquePeriodicDiscreteUpdate(ctx)
    ctx.SetDiscreteState(upd.get_vector().CopyToVector())
    step = abs(c.get_position_command_output_port().Eval(ctx)[0] - 0.0123)
    assert step < 1e-4, step


@pytest.mark.parametrize("kind", CONTROLLER_KINDS)
def test_the_first_command_is_the_initial_position(kind):
    c = MakeForceController(ControllerConfig(kind=kind), 0.0042)
    np.testing.assert_allclose(
        c.get_position_command_output_port().Eval(c.CreateDefaultContext()), [0.0042],
        rtol=1e-15)


@pytest.mark.parametrize("kind", ["rls", "variable-impedance", "pi-force"])
def test_new_laws_convert_to_autodiff_and_symbolic(kind):
    c = MakeForceController(ControllerConfig(kind=kind), 0.0)
    for other in (c.ToAutoDiffXd(), c.ToSymbolic()):
        ctx = other.CreateDefaultContext()
        other.GetInputPort("force_measured").FixValue(ctx, [4.0])
        other.GetInputPort("position_measured").FixValue(ctx, [1e-5])
        upd = other.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().CopyToVector()
        assert upd.size == ctx.get_discrete_state_vector().size()


class _NoCommand(LeafSystem):
    def __init__(self):
        super().__init__()
        self.DeclareVectorInputPort("force_measured", 1)
        self.DeclareVectorInputPort("position_measured", 1)


class _Feedthrough(_NoCommand):
    def __init__(self, size=1):
        super().__init__()
        self.DeclareVectorOutputPort("position_command", size,
                                     lambda ctx, out: out.SetAtIndex(0, 0.0))


def test_the_contract_check_names_what_is_wrong():
    with pytest.raises(ValueError, match="no output port 'position_command'"):
        check_force_controller(_NoCommand())
    with pytest.raises(ValueError, match="depends directly on force_measured"):
        check_force_controller(_Feedthrough())
    with pytest.raises(ValueError, match="'position_command' has size 2, the contract's is 1"):
        check_force_controller(_Feedthrough(2))


def test_laws_refuse_what_they_do_not_implement():
    with pytest.raises(ValueError, match="controller.discretisation must be 'corrected'"):
        PiForceController(ControllerConfig(kind="pi-force", discretisation="printed"))
    with pytest.raises(ValueError, match="controller.initialisation 'at_rest'"):
        VariableImpedanceController(ControllerConfig(kind="variable-impedance",
                                                     initialisation="static"))
    with pytest.raises(ValueError, match="runs controller.kind 'fixed' or 'paper-adaptive'"):
        AdaptiveImpedanceController(ControllerConfig(kind="rls"))
