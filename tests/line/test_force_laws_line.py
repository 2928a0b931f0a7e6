"""The force laws in the closed 1-D loop: RLS identifies the environment after the paper's
steps, the integral laws hold F_d on stiffnesses they were not tuned for, and a user's
controller runs through the open loop."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_grind.controller_comparison import comparison_scenario
from drake_grind.line.loop import MakeLineLoop
from drake_grind.line.simulation import simulate_line
from drake_grind.models.impedance import steady_state_error
from drake_grind.scenarios import load_scenario
from drake_grind.systems.force_controller import ConnectController, MakeForceController


@pytest.fixture(scope="module")
def rls_runs():
    return {name: simulate_line(load_scenario(name, ["controller.kind=rls"]))
            for name in ("position-step", "stiffness-step")}


@pytest.mark.parametrize("name, k_e, x_e", [("position-step", 15000.0, 0.009),
                                            ("stiffness-step", 10000.0, 0.010)])
def test_rls_identifies_the_environment_after_the_papers_steps(rls_runs, name, k_e, x_e):
    """Noise-free 1-D loop: k_e within 0.5 % and x_e within 2 um of the values after the
    step (the paper's law stays at k^_e = 2e4 N/m, EQUATIONS.md 3.3); force back at F_d."""
    m = rls_runs[name].metrics
    np.testing.assert_allclose(m["k_e_hat_final_N_per_m"], k_e, rtol=5e-3)
    np.testing.assert_allclose(m["x_e_hat_final_m"], x_e, atol=2e-6)
    assert abs(m["steady_state_error_N"]) < 1e-3
    assert m["settling_time_step_s"] < 0.5  # the paper's requirement


@pytest.fixture(scope="module")
def off_tuning():
    # (variable-impedance on the soft surface settles too, but at 1.4 1/s: 10 s of run)
    runs = [("k_e-x10", "variable-impedance"), ("k_e-x10", "pi-force"),
            ("k_e-div10", "pi-force"), ("k_e-div10", "fixed")]
    out = {}
    for name, kind in runs:
        sc = comparison_scenario(name, kind)
        out[(name, kind)] = (sc, simulate_line(sc))
    return out


@pytest.mark.parametrize("name, kind", [("k_e-x10", "variable-impedance"),
                                        ("k_e-x10", "pi-force"), ("k_e-div10", "pi-force")])
def test_integral_laws_have_no_steady_state_error_off_their_tuning(off_tuning, name, kind):
    _, r = off_tuning[(name, kind)]
    assert r.metrics["status"] == "completed"
    assert abs(r.metrics["steady_state_error_N"]) < 1e-3


def test_the_fixed_law_keeps_its_closed_form_error_off_its_tuning(off_tuning):
    # on the soft surface the fixed reference x_d = 10.25 mm leaves e_ss = k_eq (f_d/k_e +
    # x_e - x_d) after the step to x_e = 9 mm (EQUATIONS.md 3.2): 2.91 N
    sc, r = off_tuning[("k_e-div10", "fixed")]
    c, env = sc.controller, sc.environment
    expected = steady_state_error(c.f_d, c.impedance.k_d, env.k_e, c.x_d,
                                  env.x_e_steps[0].value)
    np.testing.assert_allclose(r.metrics["steady_state_error_N"], expected, rtol=1e-6)
    assert expected > 2.9


def test_the_open_loop_with_its_controller_wired_in_is_the_closed_loop():
    sc = load_scenario("position-step", ["controller.kind=pi-force", "duration=1.0"])
    closed = simulate_line(sc)
    builder = DiagramBuilder()
    loop = builder.AddSystem(MakeLineLoop(sc, open_loop=True, logging=False))
    ctrl = builder.AddSystem(MakeForceController(sc.controller, sc.robot.x0))
    ConnectController(builder, loop, ctrl)
    log = LogVectorOutput(loop.GetOutputPort("force"), builder, sc.controller.period)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    f = log.FindLog(sim.get_context()).data()[0]
    np.testing.assert_array_equal(f[: closed.force.size], closed.force[: f.size])
    assert {"controller.force_measured", "controller.position_measured",
            "controller.engaged"} <= {loop.get_output_port(i).get_name()
                                      for i in range(loop.num_output_ports())}


class _IntegralForce(LeafSystem):
    """A user's controller: x_c(k+1) = x_c(k) + g T (f_d - f(k)), tracking while not
    engaged (plain Python; not linearisable)."""

    def __init__(self, f_d, x0, gain=2e-3, period=1e-3):
        super().__init__()
        self._f = self.DeclareVectorInputPort("force_measured", 1)
        self._x = self.DeclareVectorInputPort("position_measured", 1)
        self._engaged = self.DeclareVectorInputPort("engaged", 1)
        self._s = self.DeclareDiscreteState([x0])
        self._fd, self._g, self._T = f_d, gain, period
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("position_command", self._s)

    def _update(self, context, state):
        x_c = context.get_discrete_state(self._s).GetAtIndex(0)
        if self._engaged.HasValue(context) and self._engaged.Eval(context)[0] < 0.5:
            x_c = self._x.Eval(context)[0]
        else:
            x_c += self._g * self._T * (self._fd - self._f.Eval(context)[0])
        state.get_mutable_vector(self._s).SetAtIndex(0, x_c)


def test_a_users_controller_through_the_loop_reaches_f_d():
    sc = load_scenario("stiffness-step", ["duration=3.0"])
    r = simulate_line(sc, controller=_IntegralForce(sc.controller.f_d, sc.robot.x0))
    m = r.metrics
    assert abs(m["steady_state_error_N"]) < 1e-3
    assert m["k_e_hat_final_N_per_m"] is None  # it estimates nothing: NaN, written null
    assert np.isnan(r.k_e_hat).all()
