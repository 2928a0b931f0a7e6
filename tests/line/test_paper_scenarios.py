"""The paper's Section 3.4 claims, reproduced in the Drake diagram."""

import numpy as np
import pytest

from drake_grind.line.simulation import simulate_line
from drake_grind.scenarios import load_scenario

REQUIREMENT_S = 0.5  # paper Section 3.4: back at F_d within 0.5 s


@pytest.fixture(scope="module", params=["position-step", "stiffness-step"])
def run(request):
    return simulate_line(load_scenario(request.param))


def test_force_settles_within_requirement(run):
    m = run.metrics
    assert m["completed"]
    assert m["t_first_contact_s"] > 0.0, "must start in free space and hit the surface"
    assert m["settling_time_contact_s"] is not None
    assert m["settling_time_contact_s"] <= REQUIREMENT_S
    assert m["settling_time_step_s"] is not None
    assert m["settling_time_step_s"] <= REQUIREMENT_S
    assert abs(m["steady_state_error_N"]) < 1e-3
    assert not m["contact_lost"]


def test_impact_is_simulated(run):
    # The tool starts 10 mm away at rest: contact after a finite approach, with an
    # impact overshoot well above F_d (the paper reports about 15 N).
    m = run.metrics
    assert 0.01 < m["t_first_contact_s"] < 0.2
    assert 10.0 < m["peak_force_N"] < 30.0


def test_force_is_f_d_and_estimate_on_equilibrium_line(run):
    # f -> f_d, and (EQUATIONS.md 3.3) the estimates settle on k^_e x* - k^_x = f_d,
    # i.e. x^_e = x* - f_d / k^_e, not at the true x_e.
    x_star = run.position[-1]
    np.testing.assert_allclose(run.force[-1], 5.0, atol=1e-3)
    np.testing.assert_allclose(run.x_e_hat[-1], x_star - 5.0 / run.k_e_hat[-1], atol=1e-9)
    # r1 x^2 ~ 1e-3 1/s: the stiffness estimate barely moves from 2e4 N/m.
    np.testing.assert_allclose(run.k_e_hat[-1], 2e4, rtol=1e-3)


def test_without_contact_gate_there_is_no_impact():
    s = load_scenario("position-step", ["controller.adaptation.gate_on_contact=false",
                                        "duration=2.0"])
    r = simulate_line(s)
    # x^_e follows the robot through free space, so contact is gentle (no overshoot).
    assert r.metrics["peak_force_N"] < 5.0 * 1.05


def test_plain_impedance_misses_f_d_by_the_formula():
    from drake_grind.models.impedance import steady_state_error

    s = load_scenario("stiffness-step", ["controller.adaptation.enabled=false",
                                         "controller.x_d=0.0102"])
    r = simulate_line(s)
    # After the step k_e = 10000 N/m.
    np.testing.assert_allclose(5.0 - r.force[-1],
                               steady_state_error(5.0, 2e4, 1e4, 0.0102, 0.010), rtol=1e-6)


def test_interrupted_run_keeps_samples(interrupt_third_advance):
    r = simulate_line(load_scenario("position-step"), chunk_s=0.25)
    assert not r.completed and "interrupted" in r.error
    # Two chunks of 0.25 s ran: samples 0..500 (t = 0 .. 0.5 s) are kept.
    assert r.t.size == 501
    np.testing.assert_allclose(r.t[-1], 0.5, atol=1e-12)
    assert r.metrics["completed"] is False
