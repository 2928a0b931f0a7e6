"""Linearisation of the closed loop against the analytic characteristic polynomial."""

import numpy as np
import pytest

from drake_grind.analysis.linear import (
    linear_step_settling_time,
    linearize_line_loop,
    loop_poles,
    plain_impedance_at_rest,
    printed_eq38_margin_sweep,
)
from drake_grind.line.simulation import simulate_line
from drake_grind.models.impedance import corrected_stability_limit, printed_eq38_stability_limit
from drake_grind.scenarios import load_scenario

M, B, K, T = 3.0, 500.0, 2.0e4, 1.0e-3


def _analytic_roots(form, k_e):
    if form == "corrected":
        D = M + B * T + K * T * T
        return np.roots([D, -(2 * M + B * T - k_e * T * T), M])
    return np.roots([M + B + K, -(2 * M + B - k_e), M])


def _sort(z):
    z = np.asarray(z)
    return z[np.lexsort((z.imag, z.real))]


@pytest.mark.parametrize("form", ["corrected", "printed"])
@pytest.mark.parametrize("k_e", [5000.0, 15000.0, 20000.0])
def test_plain_loop_poles_are_the_analytic_roots(form, k_e):
    base = load_scenario("position-step")
    sweep_input = printed_eq38_margin_sweep(base, [k_e], discretisation=form)
    lin = linearize_line_loop(plain_impedance_at_rest(base, form, k_e), t_lin=0.0)
    poles = loop_poles(lin)
    # Ideal robot: the extra state x_c_prev only feeds the (zero) damping: a pole at 0.
    nonzero = poles[np.abs(poles) > 1e-12]
    np.testing.assert_allclose(_sort(nonzero), _sort(_analytic_roots(form, k_e)),
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sweep_input["max_abs_pole"][0],
                               np.abs(_analytic_roots(form, k_e)).max(), rtol=1e-9)


def test_state_space_is_discrete_and_named():
    lin = linearize_line_loop(load_scenario("position-step"))
    sys = lin.sys
    assert sys.dt == pytest.approx(1e-3)
    assert list(sys.input_labels) == ["surface_offset"]
    assert list(sys.output_labels) == ["force", "position"]
    assert lin.state_names[:4] == ["controller.x_p1", "controller.x_p2",
                                   "controller.k_e_hat", "controller.x_e_hat"]
    # Direct feedthrough of a surface step to the force: -k_e (N per m).
    np.testing.assert_allclose(np.asarray(sys.D)[0, 0], -15000.0, rtol=1e-12)


def test_adaptive_loop_has_a_pole_at_exactly_one():
    # EQUATIONS.md 3.3: no persistent excitation -> a line of equilibria -> z = 1.
    lin = linearize_line_loop(load_scenario("position-step"))
    poles = loop_poles(lin)
    np.testing.assert_allclose(np.abs(poles - 1.0).min(), 0.0, atol=1e-9)
    others = poles[np.abs(poles - 1.0) > 1e-6]
    assert np.abs(others).max() < 1.0
    # Its eigenvector moves (k^_e, k^_x) along the equilibrium line k^_e x* - k^_x = f_d
    # and leaves the force unchanged.
    A = np.asarray(lin.sys.A)
    C = np.asarray(lin.sys.C)
    w, V = np.linalg.eig(A)
    v = np.real(V[:, np.argmin(np.abs(w - 1.0))])
    np.testing.assert_allclose(C[0] @ v, 0.0, atol=1e-9 * np.abs(v).max() * 1.5e4)


def test_linearised_settling_matches_nonlinear_simulation():
    scenario = load_scenario("position-step")
    lin = linearize_line_loop(scenario)
    t_lin = linear_step_settling_time(lin, -0.001, 5.0)
    t_sim = simulate_line(scenario).metrics["settling_time_step_s"]
    np.testing.assert_allclose(t_lin, t_sim, atol=2e-3)


def test_printed_eq38_goes_unstable_at_the_stated_limit():
    base = load_scenario("position-step")
    limit = printed_eq38_stability_limit(M, B, K)  # 21012 N/m (EQUATIONS.md 4.2)
    sweep = printed_eq38_margin_sweep(base, [0.99 * limit, 1.01 * limit])
    assert sweep["margin"][0] > 0.0 > sweep["margin"][1]


def test_corrected_form_is_stable_far_beyond_the_printed_limit():
    base = load_scenario("position-step")
    limit = corrected_stability_limit(M, B, K, T)  # about 1.3e7 N/m
    sweep = printed_eq38_margin_sweep(base, [1e5, 1e6, 0.99 * limit, 1.01 * limit],
                                      discretisation="corrected")
    assert np.all(sweep["margin"][:3] > 0.0) and sweep["margin"][3] < 0.0


def test_step_info_of_plain_loop():
    import control

    plain = plain_impedance_at_rest(load_scenario("position-step"), "corrected", 15000.0)
    lin = linearize_line_loop(plain, t_lin=0.0)
    info = control.step_info(lin.sys[0, 0])
    # Final value of the force after a unit surface step (m): -k_eq = -k_e k_d / (k_e + k_d).
    np.testing.assert_allclose(control.dcgain(lin.sys[0, 0]), -15000 * 2e4 / 35000,
                               rtol=1e-9)
    assert 0.0 < info["SettlingTime"] < 0.2
