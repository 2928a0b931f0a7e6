"""Tests of drake_grind.analysis.symbolic: derivations vs closed forms and numeric code."""

import numpy as np
import pytest
import sympy as sp

from drake_grind.analysis import symbolic
from drake_grind.analysis.symbolic import SYM
from drake_grind.models import adaptive, impedance

# Table 1 of the paper, exact so that sympy can give exact poles.
M, B, KD = 3, 500, 20000
T_S = sp.Rational(1, 1000)
TABLE1 = {SYM.m_d: M, SYM.b_d: B, SYM.k_d: KD, SYM.T: T_S}

# (f_d N, k_e N/m, x_d m, x_e m): Section 3.4 values and an off-nominal case.
STEADY_CASES = [
    (5.0, 15000.0, 0.01025, 0.010),
    (5.0, 10000.0, 0.0105, 0.009),
    (16.0, 2.5e5, 0.002, -0.003),
]


def _is_zero(expr):
    return sp.simplify(expr) == 0


def _num(expr, values):
    return float(expr.subs(values))


# ----------------------------------------------------------------- Sections 3.1-3.2

def test_closed_loop_error_satisfies_equations_md():
    S = SYM
    E = symbolic.closed_loop_error_transform()
    Z = S.m_d * S.s**2 + S.b_d * S.s + S.k_d
    w = S.f_d + S.k_e * (S.x_e - S.x_d)
    assert _is_zero((Z + S.k_e) * E - Z * w / S.s)


def test_steady_state_error_fvt_equals_closed_form():
    S = SYM
    closed = symbolic.steady_state_closed_form()
    e_ss = symbolic.steady_state_error_fvt()
    assert _is_zero(e_ss - closed.e_ss)
    assert _is_zero(e_ss - S.k_d / (S.k_d + S.k_e) * (S.f_d + S.k_e * (S.x_e - S.x_d)))
    assert _is_zero(closed.k_eq - S.k_e * S.k_d / (S.k_e + S.k_d))


def test_steady_state_force_fvt_equals_closed_form():
    assert _is_zero(symbolic.steady_state_force_fvt() - symbolic.steady_state_closed_form().f_ss)


def test_free_space_offset_is_fd_over_kd():
    # Free space (k_e -> 0): f = 0, e = f_d, and the impedance settles at x_p = f_d / k_d.
    S = SYM
    e_ss = symbolic.steady_state_error_fvt()
    assert _is_zero(sp.limit(e_ss, S.k_e, 0) - S.f_d)
    dc = symbolic._impedance_polynomial().subs(S.s, 0)
    assert _is_zero(dc - S.k_d)


@pytest.mark.parametrize("f_d, k_e, x_d, x_e", STEADY_CASES)
def test_steady_state_matches_numeric(f_d, k_e, x_d, x_e):
    values = {SYM.f_d: f_d, SYM.k_d: KD, SYM.k_e: k_e, SYM.x_d: x_d, SYM.x_e: x_e}
    np.testing.assert_allclose(_num(symbolic.steady_state_error_fvt(), values),
                               impedance.steady_state_error(f_d, KD, k_e, x_d, x_e), rtol=1e-12)
    np.testing.assert_allclose(_num(symbolic.steady_state_force_fvt(), values),
                               impedance.steady_state_force(f_d, KD, k_e, x_d, x_e), rtol=1e-12)


def test_steady_state_error_value():
    # Table 1 / Section 3.4: k_eq = 15000*20000/35000 N/m, x_d - x_e = 0.25 mm.
    values = {SYM.f_d: 5, SYM.k_d: KD, SYM.k_e: 15000, SYM.x_d: 0.01025, SYM.x_e: 0.010}
    np.testing.assert_allclose(_num(symbolic.steady_state_error_fvt(), values), 5.0 / 7.0,
                               rtol=1e-12)


@pytest.mark.parametrize("f_d, k_e, x_d, x_e", STEADY_CASES)
def test_zero_error_reference(f_d, k_e, x_d, x_e):
    S = SYM
    x_d_star = symbolic.zero_error_reference()
    assert _is_zero(x_d_star - (S.x_e + S.f_d / S.k_e))
    assert _is_zero(symbolic.steady_state_error_fvt().subs(S.x_d, x_d_star))
    np.testing.assert_allclose(_num(x_d_star, {S.f_d: f_d, S.k_e: k_e, S.x_e: x_e}),
                               impedance.zero_error_reference(f_d, k_e, x_e), rtol=1e-12)


# ----------------------------------------------------------------- Section 3.3

def test_lyapunov_derivative_is_minus_two_error_squared():
    S = SYM
    f_err = (S.k_e_hat * S.x - S.k_x_hat) - (S.k_e * S.x - S.k_x)
    V_dot = symbolic.lyapunov_derivative()
    assert _is_zero(V_dot + 2 * f_err**2)
    assert sp.expand(V_dot + 2 * f_err**2) == 0
    assert V_dot.is_nonpositive


def test_x_e_hat_law_follows_from_quotient_rule():
    S = SYM
    f_err = S.k_e_hat * (S.x - S.x_e_hat) - S.f
    stated = f_err * (S.r1 * S.x * S.x_e_hat + S.r2) / S.k_e_hat
    assert _is_zero(symbolic.x_e_hat_derivative() - stated)


def test_x_e_hat_law_matches_adaptive_module():
    k_e_hat, x_e_hat, x, f, r1, r2 = 2e4, 0.013, 0.0105, 7.5, 10.0, 20.0
    values = {SYM.k_e_hat: k_e_hat, SYM.x_e_hat: x_e_hat, SYM.x: x, SYM.f: f,
              SYM.r1: r1, SYM.r2: r2}
    _, dx = adaptive.estimator_derivatives(k_e_hat, x_e_hat, x, f, r1, r2)
    np.testing.assert_allclose(_num(symbolic.x_e_hat_derivative(), values), dx, rtol=1e-12)


# ----------------------------------------------------------------- Section 4.2

def _numeric_coefficients(form):
    if form == "corrected":
        return impedance.discrete_coefficients(M, B, KD, float(T_S))
    return impedance.printed_eq38_coefficients(M, B, KD)


def _stated_residual(form):
    """EQUATIONS.md Section 4.2 written out: D x(k) - (2m + bT) x(k-1) + m x(k-2) - T^2 e(k)."""
    S = SYM
    T = S.T if form == "corrected" else 1
    D = S.m_d + S.b_d * T + S.k_d * T**2
    return (D * S.x_p_k - (2 * S.m_d + S.b_d * T) * S.x_p_k1 + S.m_d * S.x_p_k2
            - T**2 * S.e_k)


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_discrete_difference_equation_matches_equations_md(form):
    S = SYM
    d = symbolic.discrete_impedance(form)
    (x_k,) = sp.solve(_stated_residual(form), S.x_p_k)
    assert _is_zero(d.difference_equation.rhs - x_k)
    assert d.difference_equation.lhs == S.x_p_k


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_discrete_coefficients_match_numeric(form):
    d = symbolic.discrete_impedance(form)
    c = _numeric_coefficients(form)
    np.testing.assert_allclose([_num(a, TABLE1) for a in d.coefficients], [c.a1, c.a2, c.b0],
                               rtol=1e-12)


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_discrete_dc_gain_is_inverse_kd(form):
    d = symbolic.discrete_impedance(form)
    assert _is_zero(d.dc_gain - 1 / SYM.k_d)
    np.testing.assert_allclose(_num(d.dc_gain, TABLE1), _numeric_coefficients(form).dc_gain,
                               rtol=1e-12)


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_discrete_transfer_function_matches_coefficients(form):
    d = symbolic.discrete_impedance(form)
    c = _numeric_coefficients(form)
    for z in (0.3 + 0.4j, -1.7, 2.0j):
        expected = c.b0 * z**2 / (z**2 - c.a1 * z - c.a2)
        got = complex(d.transfer_function.subs(TABLE1).subs(SYM.z, z))
        np.testing.assert_allclose(got, expected, rtol=1e-12)


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_discrete_poles_match_numeric(form):
    d = symbolic.discrete_impedance(form)
    got = np.sort_complex(np.array([complex(p.subs(TABLE1)) for p in d.poles]))
    expected = np.sort_complex(_numeric_coefficients(form).poles().astype(complex))
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_corrected_poles_at_table1():
    d = symbolic.discrete_impedance("corrected")
    poles = sorted((sp.nsimplify(p.subs(TABLE1)) for p in d.poles), key=float)
    assert poles == [sp.Rational(10, 11), sp.Rational(15, 16)]
    np.testing.assert_allclose([float(p) for p in poles], [0.9090909090909091, 0.9375],
                               rtol=1e-12)
    # Difference equation of EQUATIONS.md: [6.5 x(k-1) - 3 x(k-2) + 1e-6 e(k)] / 3.52.
    np.testing.assert_allclose([_num(a, TABLE1) for a in d.coefficients],
                               [6.5 / 3.52, -3 / 3.52, 1e-6 / 3.52], rtol=1e-12)


def _stated_closed_loop(form):
    S = SYM
    if form == "corrected":
        D = S.m_d + S.b_d * S.T + S.k_d * S.T**2
        return D * S.z**2 - (2 * S.m_d + S.b_d * S.T - S.k_e * S.T**2) * S.z + S.m_d
    return ((S.m_d + S.b_d + S.k_d) * S.z**2 - (2 * S.m_d + S.b_d - S.k_e) * S.z + S.m_d)


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_closed_loop_polynomial_matches_equations_md(form):
    assert _is_zero(symbolic.discrete_closed_loop_polynomial(form) - _stated_closed_loop(form))


@pytest.mark.parametrize("form, stated, numeric, value", [
    ("printed", 4 * SYM.m_d + 2 * SYM.b_d + SYM.k_d,
     impedance.printed_eq38_stability_limit(M, B, KD), 21012.0),
    ("corrected", 4 * SYM.m_d / SYM.T**2 + 2 * SYM.b_d / SYM.T + SYM.k_d,
     impedance.corrected_stability_limit(M, B, KD, float(T_S)), 1.302e7),
])
def test_stability_limit(form, stated, numeric, value):
    limit = symbolic.stability_limit(form)
    assert _is_zero(limit - stated)
    np.testing.assert_allclose(_num(limit, TABLE1), numeric, rtol=1e-12)
    np.testing.assert_allclose(_num(limit, TABLE1), value, rtol=1e-12)


@pytest.mark.parametrize("form", symbolic.FORMS)
def test_closed_loop_roots_cross_unit_circle_at_limit(form):
    S = SYM
    k_lim = _num(symbolic.stability_limit(form), TABLE1)
    poly = sp.Poly(symbolic.discrete_closed_loop_polynomial(form).subs(TABLE1), S.z)

    def max_root_modulus(k_e):
        coeffs = [float(c.subs(S.k_e, k_e)) for c in poly.all_coeffs()]
        return np.max(np.abs(np.roots(coeffs)))

    assert max_root_modulus(0.999 * k_lim) < 1.0
    assert max_root_modulus(1.001 * k_lim) > 1.0
    # At the limit a root sits on z = -1 (the P(-1) > 0 condition is the active one).
    np.testing.assert_allclose(max_root_modulus(k_lim), 1.0, rtol=1e-9)
    coeffs = [float(c.subs(S.k_e, k_lim)) for c in poly.all_coeffs()]
    np.testing.assert_allclose(np.polyval(coeffs, -1.0), 0.0, atol=1e-6 * abs(coeffs[0]))


def test_printed_form_is_unstable_on_stiff_workpiece():
    # A steel-like contact (1e6 N/m) is far beyond the printed law's limit, well within the
    # corrected one's.
    S = SYM
    for form, stable in (("printed", False), ("corrected", True)):
        poly = symbolic.discrete_closed_loop_polynomial(form).subs(TABLE1).subs(S.k_e, 1e6)
        coeffs = [float(c) for c in sp.Poly(poly, S.z).all_coeffs()]
        assert (np.max(np.abs(np.roots(coeffs))) < 1.0) == stable


@pytest.mark.parametrize("func", [symbolic.discrete_impedance,
                                  symbolic.discrete_closed_loop_polynomial,
                                  symbolic.stability_limit])
def test_unknown_form_raises(func):
    with pytest.raises(ValueError, match="form must be one of"):
        func("tustin")
