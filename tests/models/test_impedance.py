"""drake_grind.models.impedance: closed forms, discretisation, the formula against a simulation."""

import numpy as np
import pytest

from drake_grind.line.simulation import simulate_line
from drake_grind.models import impedance as imp
from drake_grind.scenarios import load_scenario

M, B, K, T = 3.0, 500.0, 2.0e4, 1.0e-3  # Table 1


def test_steady_state_error_and_force_sum_to_f_d():
    for x_d in (0.0100, 0.0102, 0.0105):
        e = imp.steady_state_error(5.0, K, 15000.0, x_d, 0.010)
        f = imp.steady_state_force(5.0, K, 15000.0, x_d, 0.010)
        np.testing.assert_allclose(e + f, 5.0, rtol=0, atol=1e-12)


def test_steady_state_error_closed_form_value():
    # k_eq = 15000*20000/35000; e = k_eq (5/15000 + 0.010 - 0.0105)
    k_eq = 15000.0 * 20000.0 / 35000.0
    expected = k_eq * (5.0 / 15000.0 - 0.0005)
    np.testing.assert_allclose(imp.steady_state_error(5.0, K, 15000.0, 0.0105, 0.010),
                               expected, rtol=1e-14)
    np.testing.assert_allclose(expected, -1.4285714285714, rtol=1e-12)


def test_zero_error_reference_zeroes_the_error():
    x_d = imp.zero_error_reference(5.0, 15000.0, 0.010)
    np.testing.assert_allclose(x_d, 0.010 + 5.0 / 15000.0, rtol=1e-15)
    np.testing.assert_allclose(imp.steady_state_error(5.0, K, 15000.0, x_d, 0.010), 0.0,
                               atol=1e-12)


@pytest.mark.parametrize("x_d", [0.0101, 0.01025, 0.0104])
def test_steady_state_error_matches_plain_impedance_simulation(x_d):
    scenario = load_scenario("position-step", [
        "controller.adaptation.enabled=false", f"controller.x_d={x_d}",
        "environment.x_e_steps=[]", "duration=1.5"])
    result = simulate_line(scenario)
    e_sim = scenario.controller.f_d - result.force[-1]
    e_formula = imp.steady_state_error(5.0, K, 15000.0, x_d, 0.010)
    np.testing.assert_allclose(e_sim, e_formula, rtol=1e-6, atol=1e-9)


def test_corrected_discretisation_table1_values():
    c = imp.discrete_coefficients(M, B, K, T)
    np.testing.assert_allclose([c.a1, c.a2, c.b0], [6.5 / 3.52, -3.0 / 3.52, 1e-6 / 3.52],
                               rtol=1e-14)
    np.testing.assert_allclose(c.dc_gain, 1.0 / K, rtol=1e-12)
    np.testing.assert_allclose(sorted(c.poles().real), [1.0 / 1.1, 0.9375], rtol=1e-12)


def test_printed_eq38_has_same_dc_gain_but_near_static_poles():
    c = imp.printed_eq38_coefficients(M, B, K)
    np.testing.assert_allclose(c.dc_gain, 1.0 / K, rtol=1e-12)
    # (m+b+k) z^2 - (2m+b) z + m: roots tiny compared with the corrected 0.94
    assert np.abs(c.poles()).max() < 0.03


def test_stability_limits():
    np.testing.assert_allclose(imp.printed_eq38_stability_limit(M, B, K), 21012.0, rtol=1e-15)
    np.testing.assert_allclose(imp.corrected_stability_limit(M, B, K, T), 1.302e7, rtol=1e-12)


def test_discrete_update_reaches_static_offset():
    x1 = x2 = 0.0
    for _ in range(5000):
        x1, x2 = imp.discrete_update(x1, x2, 5.0, M, B, K, T), x1
    np.testing.assert_allclose(x1, 5.0 / K, rtol=1e-9)


def test_transfer_function_dc_gain():
    G = imp.impedance_transfer_function(M, B, K)
    np.testing.assert_allclose(G.dcgain(), 1.0 / K, rtol=1e-12)


@pytest.mark.parametrize("call, match", [
    (lambda: imp.steady_state_error(5, -1.0, 15000, 0.01, 0.01), "k_d must be > 0"),
    (lambda: imp.steady_state_error(5, K, 0.0, 0.01, 0.01), "k_e must be > 0"),
    (lambda: imp.discrete_coefficients(-3.0, B, K, T), "m_d must be > 0"),
    (lambda: imp.discrete_coefficients(M, B, K, 0.0), "T must be > 0"),
    (lambda: imp.discrete_coefficients(M, B, K, -1e-3), "T must be > 0"),
    (lambda: imp.discrete_update(0, 0, float("nan"), M, B, K, T), "e is NaN"),
    (lambda: imp.zero_error_reference(5.0, 15000.0, float("nan")), "x_e is NaN"),
])
def test_bad_input_raises(call, match):
    with pytest.raises(ValueError, match=match):
        call()
