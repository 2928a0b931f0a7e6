"""The adaptive impedance controller compiled to C++ (``CompiledLaw``) against its
plain-Python LeafSystem, the reference law."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import Linearize

from drake_grind.config import ControllerConfig
from drake_grind.models.impedance import discrete_coefficients
from drake_grind.systems.adaptive_impedance import (
    AdaptiveImpedanceController,
    CompiledAdaptiveImpedanceController,
)
from drake_grind.systems.compiled_law import CompiledLaw, law_expressions
from drake_grind.systems.force_controller import (
    COMPILED_SYSTEMS,
    CONTROLLER_SYSTEMS,
    MakeForceController,
    check_force_controller,
)
from drake_grind.systems.pi_force import CompiledPiForceController
from drake_grind.systems.rls_impedance import RlsImpedanceController

OUTPUTS = ("position_command", "estimates", "reference")
T = 1e-3


def _inputs(n: int, seed: int = 7):
    """A long input sequence: the force crosses the contact gate (0 N) both ways, the tool
    moves, the supervisor disengages twice; noise from a fixed seed."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    f = 4.0 + 6.0 * np.sin(2 * np.pi * k / 700.0) + rng.normal(0.0, 0.5, n)
    x = 0.0105 + 1e-3 * np.sin(2 * np.pi * k / 450.0) + rng.normal(0.0, 1e-5, n)
    offset = 2e-4 * np.sin(2 * np.pi * k / 300.0)
    engaged = np.ones(n)
    engaged[400:520] = 0.0
    engaged[1500:1502] = 0.0  # two samples: a retract's blip
    f[1800:2300], x[1800:2300] = 0.5, 0.03  # deep in, little force: k^_e must fall
    return f, x, offset, engaged


def _run(system, inputs, connected):
    """Step ``system`` sample by sample (inputs fixed before each), the outputs after each
    event and the state; returns dict port -> (n, size)."""
    f, x, offset, engaged = inputs
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    ports = {"force_measured": f, "position_measured": x, "reference_offset": offset,
             "engaged": engaged}
    fixed = {k: system.GetInputPort(k) for k in ports
             if k in connected or k in ("force_measured", "position_measured")}
    names = [k for k in OUTPUTS if system.HasOutputPort(k)]
    out = {k: [] for k in names}
    for k, port in fixed.items():
        port.FixValue(ctx, [ports[k][0]])
    first = {k: system.GetOutputPort(k).Eval(ctx).copy() for k in names}
    for i in range(f.size):
        for k, port in fixed.items():
            port.FixValue(ctx, [ports[k][i]])
        sim.AdvanceTo((i + 1) * T)  # handles the event at i T with these inputs
        for k in names:
            out[k].append(system.GetOutputPort(k).Eval(ctx).copy())
    return first, {k: np.array(v) for k, v in out.items()}


CASES = {
    "adaptive, at rest": (dict(), ("engaged",)),
    "adaptive, static": (dict(initialisation="static"), ("engaged",)),
    "adaptive, all inputs": (dict(), ("engaged", "reference_offset")),
    "adaptive, no supervisor": (dict(), ()),
    "adaptive, ungated, floor": (dict(), ("engaged",)),
    "fixed, offset": (dict(kind="fixed"), ("engaged", "reference_offset")),
    "fixed, static, printed Eq. 38": (dict(kind="fixed", initialisation="static",
                                           discretisation="printed"), ("engaged",)),
    "pi-force, offset": (dict(kind="pi-force"), ("engaged", "reference_offset")),
    "pi-force, no supervisor": (dict(kind="pi-force"), ()),
}


def _config(case):
    cfg = ControllerConfig(**CASES[case][0])
    if case == "adaptive, ungated, floor":
        cfg.adaptation.gate_on_contact = False
        cfg.adaptation.r1, cfg.adaptation.k_e_hat0 = 1e4, 300.0  # k^_e onto its floor
        cfg.adaptation.k_e_min = 250.0
    elif cfg.resolved_kind == "pi-force":
        cfg.pi_force.max_lead = 2e-4  # the anti-windup clamp acts in the sequence
    elif cfg.resolved_kind != "fixed":
        cfg.adaptation.r1 = 500.0  # the estimates move by tens of N/m and mm
    return cfg


@pytest.mark.parametrize("case", CASES)
def test_compiled_controller_equals_the_python_law(case):
    cfg, connected = _config(case), CASES[case][1]
    inputs = _inputs(2500)
    reference = MakeForceController(cfg, 0.004)  # the LeafSystem
    compiled = MakeForceController(cfg, 0.004, connected_inputs=connected)
    assert isinstance(compiled, COMPILED_SYSTEMS[cfg.resolved_kind])
    first_r, ref = _run(reference, inputs, connected)
    first_c, got = _run(compiled, inputs, connected)
    assert set(got) == set(ref)
    for k in ref:
        # Same start (t = 0, before the first event) ...
        np.testing.assert_allclose(first_c[k], first_r[k], rtol=1e-12, atol=1e-15, err_msg=k)
        # ... and every sample after.
        scale = np.abs(ref[k]).max()
        np.testing.assert_allclose(got[k], ref[k], rtol=1e-12, atol=1e-12 * scale, err_msg=k)
    if case.startswith("pi-force"):
        # The clamp acted: the command sat max_lead from the tool at some samples.
        lead = np.abs(ref["position_command"][1:, 0] - inputs[1][:-1])
        assert np.isclose(lead, cfg.pi_force.max_lead, rtol=1e-9).sum() > 10
        return
    k_e = ref["estimates"][:, 0]
    if case.startswith("adaptive"):
        assert np.ptp(k_e) > 10.0, "the estimator never moved: the sequence tests nothing"
    if case == "adaptive, ungated, floor":
        assert k_e.min() == cfg.adaptation.k_e_min  # the projection acted


def test_compiled_state_is_the_laws_state():
    cfg = ControllerConfig()
    compiled = CompiledAdaptiveImpedanceController(cfg, 0.002)
    ctx = compiled.CreateDefaultContext()
    # at_rest: both offsets put the first command where the tool is (Eq. 39 is 'static').
    np.testing.assert_allclose(compiled.discrete_state_value(ctx),
                               AdaptiveImpedanceController(cfg, 0.002).CreateDefaultContext()
                               .get_discrete_state_vector().CopyToVector(), rtol=0, atol=0)
    np.testing.assert_allclose(compiled.get_position_command_output_port().Eval(ctx), [0.002],
                               rtol=0, atol=1e-18)
    static = CompiledAdaptiveImpedanceController(
        ControllerConfig(initialisation="static"), 0.002)
    np.testing.assert_allclose(static.discrete_state_value(static.CreateDefaultContext())[:2],
                               [5.0 / 2e4] * 2, rtol=1e-15)
    assert compiled.discrete_state_names() == ["x_p1", "x_p2", "k_e_hat", "x_e_hat", "started"]
    assert ctx.get_discrete_state_vector().size() == 5


def test_compiled_events_fire_at_zero_and_every_period():
    c = CompiledAdaptiveImpedanceController(ControllerConfig(), 0.0, connected_inputs=())
    sim = Simulator(c)
    ctx = sim.get_mutable_context()
    c.get_force_measured_input_port().FixValue(ctx, [0.0])
    c.get_position_measured_input_port().FixValue(ctx, [0.0])
    q = discrete_coefficients(3.0, 500.0, 2e4, T)
    x_p = [c.discrete_state_value(ctx)[0]] * 2  # at rest at 0: x_p0 = -x^_d(0)
    for k in range(3):  # events at t = 0, T, 2T: one each by (k + 1/2) T
        sim.AdvanceTo((k + 0.5) * T)
        x_p = [q.a1 * x_p[0] + q.a2 * x_p[1] + q.b0 * 5.0, x_p[0]]
        np.testing.assert_allclose(c.discrete_state_value(ctx)[:2], x_p, rtol=1e-12)
    sim.AdvanceTo(2.0)
    # In free space the offset settles at x_p = f_d / k_d.
    np.testing.assert_allclose(c.discrete_state_value(ctx)[0], 5.0 / 2e4, rtol=1e-6)


def test_compiled_ports_and_feedthrough():
    adaptive = CompiledAdaptiveImpedanceController(ControllerConfig())
    fixed = CompiledAdaptiveImpedanceController(ControllerConfig(kind="fixed"))
    alone = CompiledAdaptiveImpedanceController(ControllerConfig(), connected_inputs=())
    for c in (adaptive, fixed, alone):
        check_force_controller(c)  # names, sizes, no feedthrough from the measurements
        assert c.get_name() == "AdaptiveImpedanceController"
        assert [c.get_output_port(i).get_name() for i in range(3)] == list(OUTPUTS)
    assert [adaptive.get_input_port(i).get_name() for i in range(4)] == [
        "force_measured", "position_measured", "reference_offset", "engaged"]
    assert not alone.HasInputPort("engaged") and not alone.HasInputPort("reference_offset")
    offset = fixed.get_reference_offset_input_port().get_index()
    command = fixed.get_position_command_output_port().get_index()
    assert fixed.HasDirectFeedthrough(offset, command)  # x_c = x_d + offset + x_p(k-1)
    assert not adaptive.HasDirectFeedthrough(offset, command)  # the estimate is the offset
    # The adaptive law does not read the offset: its port may stay unconnected.
    ctx = adaptive.CreateDefaultContext()
    adaptive.get_engaged_input_port().FixValue(ctx, [1.0])
    adaptive.get_force_measured_input_port().FixValue(ctx, [1.0])
    adaptive.get_position_measured_input_port().FixValue(ctx, [0.0])
    adaptive.EvalUniquePeriodicDiscreteUpdate(ctx)


def test_make_force_controller_compiles_when_told_the_wiring():
    cfg = ControllerConfig()
    assert isinstance(MakeForceController(cfg), CONTROLLER_SYSTEMS["paper-adaptive"])
    c = MakeForceController(cfg, 0.001, connected_inputs={"engaged"})
    assert isinstance(c, CompiledAdaptiveImpedanceController)
    assert c.HasInputPort("engaged") and not c.HasInputPort("reference_offset")
    # A kind without a compiled form stays the LeafSystem.
    assert isinstance(MakeForceController(ControllerConfig(kind="rls"),
                                          connected_inputs=()), RlsImpedanceController)
    pi = MakeForceController(ControllerConfig(kind="pi-force"), connected_inputs=())
    assert isinstance(pi, CompiledPiForceController) and pi.get_name() == "PiForceController"
    check_force_controller(pi)
    with pytest.raises(ValueError, match=r"connected_inputs: \['engagd'\] is not an optional"):
        CompiledAdaptiveImpedanceController(cfg, connected_inputs=("engagd",))


def test_compiled_controller_linearises_like_the_python_law():
    cfg = ControllerConfig()
    for compiled, reference in (
            (CompiledAdaptiveImpedanceController(cfg, 0.01, connected_inputs=()),
             AdaptiveImpedanceController(cfg, 0.01)),
            (CompiledAdaptiveImpedanceController(ControllerConfig(kind="fixed"), 0.01,
                                                 connected_inputs=()),
             AdaptiveImpedanceController(ControllerConfig(kind="fixed"), 0.01))):
        lin = []
        for system in (compiled, reference):
            ctx = system.CreateDefaultContext()
            system.get_force_measured_input_port().FixValue(ctx, [4.0])
            system.get_position_measured_input_port().FixValue(ctx, [0.0102])
            if system is compiled:  # past its first event: the law's own state, started
                ctx.SetDiscreteState(np.append(system.discrete_state_value(ctx), 1.0))
            if system is reference:
                system.get_engaged_input_port().FixValue(ctx, [1.0])
                system.get_reference_offset_input_port().FixValue(ctx, [0.0])
            lin.append(Linearize(system, ctx,
                                 input_port_index=system.GetInputPort("force_measured")
                                 .get_index(),
                                 output_port_index=system.GetOutputPort("position_command")
                                 .get_index(),
                                 equilibrium_check_tolerance=1e9))
        # The compiled law's last state is its flag 'started' (1 here): no dynamics.
        A, B, C = lin[0].A(), lin[0].B(), lin[0].C()
        np.testing.assert_array_equal(A[4], [0.0, 0.0, 0.0, 0.0, 1.0])  # held
        np.testing.assert_array_equal(A[:4, 4], 0.0)
        np.testing.assert_array_equal(C[:, 4], 0.0)
        for m, got in (("A", A[:4, :4]), ("B", B[:4]), ("C", C[:, :4]), ("D", lin[0].D())):
            np.testing.assert_allclose(got, getattr(lin[1], m)(), rtol=1e-12, atol=1e-15,
                                       err_msg=m)
        assert lin[1].A()[0, 0] == pytest.approx(1.8465909090909092, rel=1e-15)


def test_law_expressions_reject_what_cannot_compile():
    cfg = ControllerConfig()
    with pytest.raises(ValueError, match=r"has no input port \['offset'\]"):
        law_expressions(AdaptiveImpedanceController(cfg), {"offset": [0.0]})
    law = law_expressions(AdaptiveImpedanceController(cfg), {"engaged": [1.0]})
    assert set(law["u"]) == {"force_measured", "position_measured", "reference_offset"}
    assert law["period"] == T
    with pytest.raises(ValueError, match="one discrete-state group"):
        from drake_grind.config import EnvironmentConfig
        from drake_grind.systems.environment_spring import EnvironmentSpring

        CompiledLaw(EnvironmentSpring(EnvironmentConfig()))


@pytest.mark.parametrize("kind", ["paper-adaptive", "fixed"])
def test_the_line_loop_linearised_with_the_compiled_law_is_the_same(kind):
    from drake_grind.analysis.linear import linearize_line_loop, loop_poles
    from drake_grind.scenarios import load_scenario

    sc = load_scenario("position-step", [f"controller.kind={kind}"])
    ours = linearize_line_loop(sc, controller=CompiledAdaptiveImpedanceController(
        sc.controller, sc.robot.x0, connected_inputs=()))
    ref = linearize_line_loop(sc)
    # The flag 'started' is a constant state: dropped like the fixed law's estimates.
    assert list(ours.sys.state_labels) == list(ref.sys.state_labels)
    for m in ("A", "B", "C", "D"):
        np.testing.assert_allclose(getattr(ours.sys, m), getattr(ref.sys, m), rtol=1e-12,
                                   atol=1e-12, err_msg=m)
    np.testing.assert_allclose(np.abs(loop_poles(ours)), np.abs(loop_poles(ref)), rtol=1e-9)
