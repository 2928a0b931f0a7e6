"""The plain-Python reference loop against the Drake diagram, sample by sample."""

import numpy as np
import pytest

from drake_grind.line.reference import sample_count, simulate_line_reference
from drake_grind.line.simulation import simulate_line
from drake_grind.scenarios import load_scenario

ATOL_FORCE = 1e-9  # N
ATOL_POSITION = 1e-12  # m
ATOL_STIFFNESS = 1e-9  # N/m

CASES = {
    "position-step": ("position-step", []),
    "stiffness-step": ("stiffness-step", []),
    "plain-impedance": ("position-step", ["controller.adaptation.enabled=false"]),
    "plain-impedance-stiffness": ("stiffness-step", ["controller.adaptation.enabled=false",
                                                     "duration=3.0"]),
    # The supervisor stops these three (a 13 mm command step; a 52 N and a 22.6 N impact);
    # the reference models the paper's loop, so they run without it.
    "printed-eq38": ("stiffness-step", ["controller.discretisation=printed", "duration=0.5",
                                        "safety.enabled=false"]),
    "printed-eq38-position": ("position-step", ["controller.discretisation=printed",
                                                "duration=0.5", "safety.enabled=false"]),
    "static-init": ("position-step", ["controller.initialisation=static", "duration=1.0",
                                      "safety.enabled=false"]),
    "delay": ("position-step", ["robot.model=delay", "robot.delay_samples=3",
                                "duration=1.0"]),
    "second-order": ("stiffness-step", ["robot.model=second_order", "duration=1.0",
                                        "safety.enabled=false"]),
    "contact-damping": ("position-step", ["environment.b_e=50", "duration=1.0"]),
    # Damping with the robot models whose velocity is their own (the second-order state,
    # the delayed command's difference), not the ideal robot's command difference.
    "second-order-damping": ("stiffness-step", ["robot.model=second_order",
                                                "environment.b_e=50", "duration=1.0",
                                                "safety.enabled=false"]),
    "delay-damping": ("position-step", ["robot.model=delay", "robot.delay_samples=3",
                                        "environment.b_e=50", "duration=1.0"]),
    "ungated": ("position-step", ["controller.adaptation.gate_on_contact=false",
                                  "robot.x0=0.009", "duration=1.0"]),
}


def _assert_same(drake, ref):
    assert drake.completed, drake.error
    assert drake.t.shape == ref["t"].shape
    np.testing.assert_array_equal(drake.t, ref["t"])
    np.testing.assert_allclose(ref["force"], drake.force, rtol=0, atol=ATOL_FORCE)
    for name in ("position", "command", "reference", "x_e_hat", "x_e"):
        np.testing.assert_allclose(ref[name], getattr(drake, name), rtol=0,
                                   atol=ATOL_POSITION, err_msg=name)
    for name in ("k_e_hat", "k_e"):
        np.testing.assert_allclose(ref[name], getattr(drake, name), rtol=0,
                                   atol=ATOL_STIFFNESS, err_msg=name)


@pytest.mark.parametrize("case", list(CASES))
def test_reference_matches_drake(case):
    name, overrides = CASES[case]
    scenario = load_scenario(name, overrides)
    _assert_same(simulate_line(scenario), simulate_line_reference(scenario))


@pytest.mark.parametrize("robot", [["robot.model=second_order", "safety.enabled=false"],
                                   ["robot.model=delay", "robot.delay_samples=3"]])
def test_contact_damping_acts_while_moving_and_not_at_rest(robot):
    """b_e adds b_e v while in contact: the force differs while the tool moves into the
    part, and not once it is at rest (f -> f_d either way)."""
    base = load_scenario("position-step", robot + ["duration=1.5"])
    damped = load_scenario("position-step", robot + ["duration=1.5", "environment.b_e=50"])
    a, b = simulate_line_reference(base), simulate_line_reference(damped)
    np.testing.assert_allclose([a["force"][-1], b["force"][-1]], 5.0, atol=1e-3)
    x, f = b["position"], b["force"]
    spring = b["k_e"] * (x - b["x_e"])
    touch = (spring > 0.0) & (f > 0.0)
    assert touch.sum() > 1000
    if robot[0] == "robot.model=delay":
        # The delayed robot's velocity is the difference of its positions: exactly
        # f = k_e (x - x_e) + b_e (x(k) - x(k-1)) / T.
        v = np.diff(x, prepend=x[0]) / 1e-3
        np.testing.assert_allclose(f[touch], spring[touch] + 50.0 * v[touch], rtol=0,
                                   atol=1e-9)
    # Pressing in (the impact), damping pushes back harder than the spring alone.
    assert (f - spring)[touch].max() > 0.05
    assert np.abs(b["force"] - a["force"]).max() > 0.05


def test_plain_impedance_holds_fixed_reference():
    scenario = load_scenario("position-step", ["controller.adaptation.enabled=false",
                                               "duration=0.2"])
    ref = simulate_line_reference(scenario)
    np.testing.assert_array_equal(ref["reference"], scenario.controller.x_d)
    np.testing.assert_array_equal(ref["k_e_hat"], scenario.controller.adaptation.k_e_hat0)


def test_log_holds_values_before_the_update():
    # Ideal robot: the position at t_k is the command the controller issued at t_{k-1}.
    ref = simulate_line_reference(load_scenario("position-step", ["duration=0.2"]))
    np.testing.assert_array_equal(ref["position"], ref["command"])
    assert ref["position"][0] == 0.0 and ref["force"][0] == 0.0


@pytest.mark.parametrize("duration, period, expected", [
    (5.0, 1e-3, 5001), (0.5, 1e-3, 501), (0.7, 1e-3, 701), (0.0035, 1e-3, 4),
])
def test_sample_count_matches_drake_event_times(duration, period, expected):
    assert sample_count(duration, period) == expected


def test_sample_count_when_k_times_period_overshoots_duration():
    # 700 * 0.001 = 0.7000000000000001 > 0.7: the run's small end-time slack still
    # reaches that event, so a 0.7 s run ends with a sample at 0.7 s.
    scenario = load_scenario("position-step", ["duration=0.7"])
    drake = simulate_line(scenario)
    ref = simulate_line_reference(scenario)
    assert drake.t.size == ref["t"].size == 701
    np.testing.assert_allclose(drake.t[-1], 0.7, rtol=1e-12)
    _assert_same(drake, ref)


def test_converges_to_desired_force():
    scenario = load_scenario("stiffness-step")
    ref = simulate_line_reference(scenario)
    assert abs(ref["force"][-1] - scenario.controller.f_d) < 1e-6


LINEARISE_CASES = {
    "position-step": ("position-step", []),
    "stiffness-step": ("stiffness-step", []),
    # Other gains, a softer part with contact damping (the x_c_prev column), and the
    # plain law (its constant estimates left out, as analysis.linear does).
    "changed-damped": ("position-step", ["controller.impedance.b_d=800",
                                         "controller.adaptation.r2=40",
                                         "environment.k_e=12000", "environment.b_e=30"]),
    "plain": ("position-step", ["controller.adaptation.enabled=false",
                                "environment.x_e_steps=[]", "duration=1.0"]),
}


@pytest.mark.parametrize("case", list(LINEARISE_CASES))
def test_linearise_reference_matches_drake_autodiff(case):
    """The plain-Python linearisation (complex steps through the reference's law) against
    Drake's (AutoDiffXd through the diagram): the same A, B, C, D and state. Both are exact
    derivatives of the same floating-point law, so they agree to rounding (measured
    4.4e-16 on entries up to 4.4); 1e-12 relative to the largest entry is far tighter than
    any error a wrong term would make (the smallest entries that matter are ~1e-10)."""
    from drake_grind.analysis.linear import linearize_line_loop
    from drake_grind.line.reference import linearise_reference, reference_state

    name, overrides = LINEARISE_CASES[case]
    scenario = load_scenario(name, overrides)
    lin = linearize_line_loop(scenario)
    k = int(round(lin.t_lin / scenario.controller.period))
    ref = simulate_line_reference(scenario)
    state = reference_state(ref, k)
    A, B, C, D, names = linearise_reference(scenario, state, t=lin.t_lin)
    assert names == lin.state_names
    keep = [i for i, n in enumerate(("controller.x_p1", "controller.x_p2",
                                     "controller.k_e_hat", "controller.x_e_hat",
                                     "robot.x_c_prev")) if n in names]
    np.testing.assert_allclose(state[keep], lin.x0, rtol=0, atol=1e-15)
    for mine, theirs in ((A, lin.sys.A), (B, lin.sys.B), (C, lin.sys.C), (D, lin.sys.D)):
        theirs = np.asarray(theirs)
        np.testing.assert_allclose(mine, theirs, rtol=0,
                                   atol=1e-12 * np.abs(theirs).max())


def test_linearise_reference_refuses_other_robots():
    from drake_grind.line.reference import linearise_reference

    scenario = load_scenario("position-step", ["robot.model=delay"])
    with pytest.raises(ValueError, match="ideal robot"):
        linearise_reference(scenario, np.zeros(5))
