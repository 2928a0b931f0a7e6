"""Every controller.kind linearised: poles against each law's characteristic polynomial,
the stability range in k_e against the polynomial's, the PI tuning against its
specification, and the surface-offset-to-force response against closed forms."""

import math

import numpy as np
import pytest

from drake_grind.analysis.frequency import (
    loop_margins,
    mark_frequency,
    offset_to_force_response,
    tune_pi_force,
)
from drake_grind.analysis.linear import (
    at_rest_in_contact,
    linearize_line_loop,
    loop_poles,
    printed_eq38_margin_sweep,
    stability_margin_sweep,
    stable_k_e_range,
)
from drake_grind.config import CONTROLLER_KINDS, PiForceConfig
from drake_grind.models.impedance import corrected_stability_limit, printed_eq38_stability_limit
from drake_grind.scenarios import load_scenario

M, B, KD, T = 3.0, 500.0, 2.0e4, 1.0e-3
PI = PiForceConfig()
ALPHA = 1.0 - math.exp(-2.0 * math.pi * PI.lowpass_hz * T)
SIGMA = 0.01


def _scenario(kind):
    return load_scenario("position-step", [f"controller.kind={kind}"])


def _vic_polynomial(k_e):
    # (z^2 - a1 z - a2)(z - 1) + b0 k_e z (z - 1 + sigma), a's and b0 of m x'' + b x' = u
    d = M + B * T
    a1, a2, b0 = (2 * M + B * T) / d, -M / d, T * T / d
    return np.polysub(np.polymul([1, -a1, -a2], [1, -1]),
                      np.polymul([-b0 * k_e, 0], [1, -1 + SIGMA]))


def _pi_polynomial(k_e):
    # (z - (1 - alpha))(z - 1) + k_e alpha (k_p (z - 1) + k_i T z)
    return np.polyadd(np.polymul([1, -(1 - ALPHA)], [1, -1]),
                      k_e * ALPHA * np.array([PI.k_p + PI.k_i * T, -PI.k_p]))


def _impedance_polynomial(k_e):
    # the corrected law's: D z^2 - (2m + bT - k_e T^2) z + m (EQUATIONS.md 4.2)
    d = M + B * T + KD * T * T
    return np.array([d, -(2 * M + B * T - k_e * T * T), M]) / d


POLYNOMIALS = {"variable-impedance": _vic_polynomial, "pi-force": _pi_polynomial,
               "rls": _impedance_polynomial, "fixed": _impedance_polynomial}


def _sort(z):
    z = np.asarray(z)
    return z[np.lexsort((np.round(z.imag, 9), np.round(z.real, 9)))]


@pytest.mark.parametrize("kind", sorted(POLYNOMIALS))
@pytest.mark.parametrize("k_e", [1500.0, 15000.0, 150000.0])
def test_linearised_poles_are_the_roots_of_the_law(kind, k_e):
    lin = linearize_line_loop(at_rest_in_contact(_scenario(kind), k_e), t_lin=0.0)
    poles = loop_poles(lin)
    # the ideal robot's state and the identified RLS's copies of its estimate: poles at 0
    nonzero = poles[np.abs(poles) > 1e-9]
    np.testing.assert_allclose(_sort(nonzero), _sort(np.roots(POLYNOMIALS[kind](k_e))),
                               rtol=1e-8, atol=1e-10)


def _polynomial_limit(poly, lo, hi):
    """Largest k_e in [lo, hi] with all roots inside the unit circle (bisection)."""
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if np.abs(np.roots(poly(mid))).max() <= 1.0 else (lo, mid)
    return lo


@pytest.mark.parametrize("kind", ["variable-impedance", "pi-force"])
def test_stable_range_is_the_polynomials(kind):
    k_min, k_max = stable_k_e_range(_scenario(kind))
    assert k_min is None  # stable down to 100 N/m
    expected = _polynomial_limit(POLYNOMIALS[kind], 1.5e4, 1e9)
    np.testing.assert_allclose(k_max, expected, rtol=2e-3)


def test_fixed_range_is_the_corrected_laws_limit_and_the_sweep_the_printed_one():
    _, k_max = stable_k_e_range(_scenario("fixed"))
    np.testing.assert_allclose(k_max, corrected_stability_limit(M, B, KD, T), rtol=2e-3)
    # the generalised sweep reproduces the printed-Eq. 38 one for the fixed law
    base = load_scenario("position-step", ["controller.discretisation=printed",
                                           "controller.kind=fixed"])
    limit = printed_eq38_stability_limit(M, B, KD)
    ks = [0.99 * limit, 1.01 * limit]
    np.testing.assert_allclose(stability_margin_sweep(base, ks)["margin"],
                               printed_eq38_margin_sweep(base, ks)["margin"], rtol=1e-9)


def test_the_paper_adaptive_loop_is_marginal_not_unstable_at_rest():
    sweep = stability_margin_sweep(_scenario("paper-adaptive"), [15000.0])
    np.testing.assert_allclose(sweep["max_abs_pole"], [1.0], atol=1e-9)  # EQUATIONS.md 3.3
    assert sweep["max_abs_pole_excluding_one"][0] < 1.0


def test_shipped_pi_gains_are_the_tuning_for_the_stated_specification():
    tuned = tune_pi_force(load_scenario("position-step"))
    np.testing.assert_allclose([tuned.k_p, tuned.k_i], [PI.k_p, PI.k_i], rtol=5e-4)
    m = loop_margins(_scenario("pi-force"))
    np.testing.assert_allclose(m["crossover_hz"], 5.0, rtol=1e-3)
    np.testing.assert_allclose(m["phase_margin_deg"], 60.0, atol=0.1)
    # the docstring's figures at ten times the stiffness it was tuned for
    m10 = loop_margins(_scenario("pi-force"), k_e=1.5e5)
    np.testing.assert_allclose([m10["crossover_hz"], m10["phase_margin_deg"]], [23.6, 61.1],
                               atol=0.3)


def test_pi_tuning_refuses_a_margin_it_cannot_give():
    # with the filter off, a 60 deg margin needs more lag than an integrator gives
    with pytest.raises(ValueError, match="k_p would be negative"):
        tune_pi_force(load_scenario("position-step"), lowpass_hz=0.0)


@pytest.fixture(scope="module")
def responses():
    w_m = mark_frequency(0.09, 0.002)
    out = {}
    for kind in CONTROLLER_KINDS:
        lin = linearize_line_loop(_scenario(kind))
        out[kind] = offset_to_force_response(lin, [0.1, w_m])[0]
    return out


def test_offset_to_force_at_dc_is_each_laws_closed_form(responses):
    # fixed impedance: the series stiffness k_eq = k_e k_d / (k_e + k_d); pi-force:
    # |S| = omega / (k_e k_i) below crossover, so |F/D| = omega / k_i; variable impedance:
    # |F/D| = b omega^2 T / sigma (two integrators: x_p' from e, and Phi)
    np.testing.assert_allclose(responses["fixed"][0], 15000 * KD / (15000 + KD), rtol=1e-3)
    np.testing.assert_allclose(responses["pi-force"][0], 0.1 / PI.k_i, rtol=0.02)
    np.testing.assert_allclose(responses["variable-impedance"][0], B * 0.1**2 * T / SIGMA,
                               rtol=0.02)


def test_no_law_rejects_the_milling_marks(responses):
    # At 283 rad/s (90 mm/s over 2 mm marks) every loop passes the surface to the force as
    # the bare spring does: within 6 % of k_e = 15000 N/m.
    for kind, (_, at_mark) in responses.items():
        np.testing.assert_allclose(at_mark, 15000.0, rtol=0.06, err_msg=kind)
