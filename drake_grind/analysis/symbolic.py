"""Symbolic (sympy) derivations of the paper's control laws (EQUATIONS.md 3.1-3.3, 4.2).

Every result here is DERIVED from the model it rests on (the impedance ODE,
the spring environment, the gradient law, backward differences), not typed
in; the tests compare the derivations with the closed forms of EQUATIONS.md
and with the numeric functions of :mod:`drake_grind.models.impedance` and
:mod:`drake_grind.models.adaptive`.

Sign convention (EQUATIONS.md): ``x`` is the tool position along the contact
normal, positive INTO the workpiece; ``f = k_e max(x - x_e, 0)``;
``e = f_d - f``; the outer loop is ``m_d x_p'' + b_d x_p' + k_d x_p = e`` with
``x_p = x - x_d``. The derivations assume the tool stays in contact
(``f = k_e (x - x_e)``) and, for the continuous results, an ideal inner
position loop (``x`` equals the commanded ``x_d + x_p``).

All symbols are those of :data:`SYM`; substitute numbers with
``expr.subs({SYM.m_d: 3.0, ...})``. Physical parameters are declared
positive, which is what lets sympy decide the Jury conditions. Results are
cached (sympy expressions are immutable, so sharing them is safe).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import sympy as sp

__all__ = [
    "Symbols",
    "SYM",
    "FORMS",
    "closed_loop_error_transform",
    "steady_state_error_fvt",
    "steady_state_force_fvt",
    "SteadyStateClosedForm",
    "steady_state_closed_form",
    "zero_error_reference",
    "lyapunov_derivative",
    "x_e_hat_derivative",
    "DiscreteImpedance",
    "discrete_impedance",
    "discrete_closed_loop_polynomial",
    "stability_limit",
]

#: The two discretisations: ``"corrected"`` keeps the sample time ``T``,
#: ``"printed"`` is the paper's Eq. 38 (the ``T = 1 s`` case).
FORMS = ("corrected", "printed")


@dataclass(frozen=True)
class Symbols:
    """The sympy symbols used by every derivation in this module.

    Attributes
    ----------
    m_d, b_d, k_d : sympy.Symbol
        Target mass (kg), damping (N s/m), stiffness (N/m); positive.
    k_e : sympy.Symbol
        Environment stiffness, N/m; positive.
    k_x : sympy.Symbol
        ``k_e x_e``, N (environment written as ``f = k_e x - k_x``).
    f_d, x_d, x_e : sympy.Symbol
        Desired force (N), reference position (m), environment position (m); real.
    x, f : sympy.Symbol
        Measured tool position (m) and contact force (N); real.
    k_e_hat, k_x_hat, x_e_hat : sympy.Symbol
        Estimates of ``k_e`` (N/m, positive), ``k_x`` (N), ``x_e`` (m).
    r1, r2 : sympy.Symbol
        Adaptation gains; positive.
    T : sympy.Symbol
        Sample time, s; positive.
    s, z : sympy.Symbol
        Laplace and z-transform variables.
    x_p_k, x_p_k1, x_p_k2, e_k : sympy.Symbol
        ``x_p(k)``, ``x_p(k-1)``, ``x_p(k-2)`` (m) and ``e(k)`` (N) of the difference equation.
    """

    m_d: sp.Symbol = sp.Symbol("m_d", positive=True)
    b_d: sp.Symbol = sp.Symbol("b_d", positive=True)
    k_d: sp.Symbol = sp.Symbol("k_d", positive=True)
    k_e: sp.Symbol = sp.Symbol("k_e", positive=True)
    k_x: sp.Symbol = sp.Symbol("k_x", real=True)
    f_d: sp.Symbol = sp.Symbol("f_d", real=True)
    x_d: sp.Symbol = sp.Symbol("x_d", real=True)
    x_e: sp.Symbol = sp.Symbol("x_e", real=True)
    x: sp.Symbol = sp.Symbol("x", real=True)
    f: sp.Symbol = sp.Symbol("f", real=True)
    k_e_hat: sp.Symbol = sp.Symbol("k_e_hat", positive=True)
    k_x_hat: sp.Symbol = sp.Symbol("k_x_hat", real=True)
    x_e_hat: sp.Symbol = sp.Symbol("x_e_hat", real=True)
    r1: sp.Symbol = sp.Symbol("r1", positive=True)
    r2: sp.Symbol = sp.Symbol("r2", positive=True)
    T: sp.Symbol = sp.Symbol("T", positive=True)
    s: sp.Symbol = sp.Symbol("s")
    z: sp.Symbol = sp.Symbol("z")
    x_p_k: sp.Symbol = sp.Symbol("x_p_k", real=True)
    x_p_k1: sp.Symbol = sp.Symbol("x_p_k1", real=True)
    x_p_k2: sp.Symbol = sp.Symbol("x_p_k2", real=True)
    e_k: sp.Symbol = sp.Symbol("e_k", real=True)


#: The module's symbols; use them to substitute numbers into the results.
SYM = Symbols()

_t = sp.Symbol("t", positive=True)


def _check_form(form: str) -> str:
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    return form


# --------------------------------------------------------------------------------------
# Sections 3.1-3.2: continuous impedance and its steady-state error
# --------------------------------------------------------------------------------------

@cache
def _impedance_polynomial() -> sp.Expr:
    """``Z(s) = E(s) / X_p(s)`` from the Laplace transform of the impedance ODE (zero ICs)."""
    S = SYM
    x_p = sp.Function("x_p")(_t)
    e = sp.Function("e")(_t)
    ode = S.m_d * x_p.diff(_t, 2) + S.b_d * x_p.diff(_t) + S.k_d * x_p - e
    X, E = sp.symbols("X_p E")
    L = sp.laplace_transform(ode, _t, S.s, noconds=True)
    L = L.subs({sp.LaplaceTransform(x_p, _t, S.s): X, sp.LaplaceTransform(e, _t, S.s): E})
    L = L.subs({x_p.diff(_t).subs(_t, 0): 0}).subs({x_p.subs(_t, 0): 0})
    (X_sol,) = sp.solve(L, X)
    return sp.expand(sp.cancel(E / X_sol))


@cache
def closed_loop_error_transform() -> sp.Expr:
    """Force error ``E(s)`` in contact, for steps of ``f_d``, ``x_d``, ``x_e`` at t = 0.

    Derived from the Laplace transform of the impedance ODE (zero initial
    conditions), ``e = f_d - k_e (x - x_e)`` and the ideal inner loop
    ``x = x_d + x_p``. The result satisfies EQUATIONS.md Section 3.2::

        [m s^2 + b s + k_d + k_e] E(s) = (m s^2 + b s + k_d) [f_d + k_e (x_e - x_d)] / s

    Returns
    -------
    sympy.Expr
        ``E(s)`` in N s, a rational function of :attr:`Symbols.s`.
    """
    S = SYM
    Z = _impedance_polynomial()
    X_p, E = sp.symbols("X_p E")
    # Unilateral transforms of the constant inputs: steps applied at t = 0.
    F_d, X_d, X_e = (sp.laplace_transform(v, _t, S.s, noconds=True) for v in (S.f_d, S.x_d, S.x_e))
    X = X_d + X_p                                   # ideal inner position loop
    eqs = [sp.Eq(E, F_d - S.k_e * (X - X_e)),       # e = f_d - f, f = k_e (x - x_e)
           sp.Eq(Z * X_p, E)]                       # impedance
    sol = sp.solve(eqs, [E, X_p], dict=True)[0]
    return sp.factor(sp.cancel(sol[E]), S.s)


@cache
def steady_state_error_fvt() -> sp.Expr:
    """Steady-state force error by the final value theorem, ``lim_{s->0} s E(s)``.

    The theorem is applied only after checking that ``s E(s)`` has all its
    poles in the open left half-plane (a second-order denominator with
    positive coefficients).

    Returns
    -------
    sympy.Expr
        ``e_ss`` in N; equals ``k_eq (f_d / k_e + x_e - x_d)``.

    Examples
    --------
    >>> e = steady_state_error_fvt()
    >>> round(float(e.subs({SYM.f_d: 5, SYM.k_d: 2e4, SYM.k_e: 1.5e4,
    ...                     SYM.x_d: 0.01025, SYM.x_e: 0.010})), 9)
    0.714285714
    """
    S = SYM
    sE = sp.cancel(S.s * closed_loop_error_transform())
    _, den = sp.fraction(sE)
    coeffs = sp.Poly(den, S.s).all_coeffs()
    if len(coeffs) != 3 or not all((c * coeffs[0]).is_positive for c in coeffs):
        raise RuntimeError(f"final value theorem does not apply: denominator {den}")
    return sp.simplify(sp.limit(sE, S.s, 0))


def steady_state_force_fvt() -> sp.Expr:
    """Steady-state contact force ``f_ss = f_d - e_ss`` from :func:`steady_state_error_fvt`, N."""
    return sp.simplify(SYM.f_d - steady_state_error_fvt())


class SteadyStateClosedForm(NamedTuple):
    """Closed forms of EQUATIONS.md Section 3.2 (all sympy expressions)."""

    e_ss: sp.Expr
    """``k_eq (f_d / k_e + x_e - x_d)``, N."""
    f_ss: sp.Expr
    """``k_eq (f_d / k_d + x_d - x_e)``, N."""
    k_eq: sp.Expr
    """``k_e k_d / (k_e + k_d)``, N/m."""


def steady_state_closed_form() -> SteadyStateClosedForm:
    """The closed forms stated in EQUATIONS.md Section 3.2, to compare derivations with.

    Returns
    -------
    SteadyStateClosedForm
        ``(e_ss, f_ss, k_eq)`` with ``k_eq = k_e k_d / (k_e + k_d)``.
    """
    S = SYM
    k_eq = S.k_e * S.k_d / (S.k_e + S.k_d)
    return SteadyStateClosedForm(e_ss=k_eq * (S.f_d / S.k_e + S.x_e - S.x_d),
                                 f_ss=k_eq * (S.f_d / S.k_d + S.x_d - S.x_e),
                                 k_eq=k_eq)


def zero_error_reference() -> sp.Expr:
    """Reference ``x_d`` that zeroes :func:`steady_state_error_fvt`.

    Returns
    -------
    sympy.Expr
        The unique solution of ``e_ss = 0`` for ``x_d``: ``x_e + f_d / k_e``, m.
    """
    sols = sp.solve(sp.Eq(steady_state_error_fvt(), 0), SYM.x_d)
    if len(sols) != 1:
        raise RuntimeError(f"expected one solution of e_ss = 0, got {sols}")
    return sp.simplify(sols[0])


# --------------------------------------------------------------------------------------
# Section 3.3: adaptive estimation
# --------------------------------------------------------------------------------------

def _estimator_functions():
    """Time-varying estimates and measured position as sympy functions of ``t``."""
    k_e_hat = sp.Function("k_e_hat", positive=True)(_t)
    k_x_hat = sp.Function("k_x_hat", real=True)(_t)
    x = sp.Function("x", real=True)(_t)
    back = {k_e_hat: SYM.k_e_hat, k_x_hat: SYM.k_x_hat, x: SYM.x}
    return k_e_hat, k_x_hat, x, back


@cache
def lyapunov_derivative() -> sp.Expr:
    """``V'`` along the gradient law, with ``V = Phi^T Gamma^-1 Phi``.

    ``Phi = [k^_e - k_e, k^_x - k_x]`` (true ``k_e``, ``k_x`` constant),
    ``Gamma = diag(r1, r2)``, ``f^ - f = [x, -1] . Phi`` (checked against
    ``f^ = k^_e x - k^_x``, ``f = k_e x - k_x``), and the law
    ``Phi' = -Gamma [x, -1]^T (f^ - f)``, i.e. ``k^_e' = -r1 x (f^ - f)``,
    ``k^_x' = r2 (f^ - f)``.

    Returns
    -------
    sympy.Expr
        ``V'`` simplified and factored, in terms of :attr:`Symbols.k_e_hat`,
        :attr:`Symbols.k_x_hat`, :attr:`Symbols.k_e`, :attr:`Symbols.k_x`,
        :attr:`Symbols.x`; equal to ``-2 (f^ - f)^2``.
    """
    S = SYM
    k_e_hat, k_x_hat, x, back = _estimator_functions()
    Phi = sp.Matrix([k_e_hat - S.k_e, k_x_hat - S.k_x])
    regressor = sp.Matrix([x, -1])
    Gamma = sp.diag(S.r1, S.r2)
    err = (regressor.T * Phi)[0]
    err_model = (k_e_hat * x - k_x_hat) - (S.k_e * x - S.k_x)
    if sp.expand(err - err_model) != 0:
        raise RuntimeError("f^ - f != [x, -1] . Phi")
    Phi_dot = -Gamma * regressor * err
    V = (Phi.T * Gamma.inv() * Phi)[0]
    V_dot = V.diff(_t).subs({k_e_hat.diff(_t): Phi_dot[0], k_x_hat.diff(_t): Phi_dot[1]})
    return sp.factor(sp.simplify(V_dot.subs(back)))


@cache
def x_e_hat_derivative() -> sp.Expr:
    """``x^_e'`` from ``x^_e = k^_x / k^_e`` by the quotient rule and the gradient law.

    ``f^ - f`` is written with the measured force ``f``:
    ``f^ - f = k^_e x - k^_x - f``; after differentiating, ``k^_x`` is
    replaced by ``k^_e x^_e``.

    Returns
    -------
    sympy.Expr
        ``x^_e'`` in m/s, in terms of :attr:`Symbols.k_e_hat`, :attr:`Symbols.x_e_hat`,
        :attr:`Symbols.x`, :attr:`Symbols.f`, :attr:`Symbols.r1`, :attr:`Symbols.r2`;
        equal to ``(f^ - f) (r1 x x^_e + r2) / k^_e`` (EQUATIONS.md Section 3.3).
    """
    S = SYM
    k_e_hat, k_x_hat, x, back = _estimator_functions()
    err = k_e_hat * x - k_x_hat - S.f
    law = {k_e_hat.diff(_t): -S.r1 * x * err, k_x_hat.diff(_t): S.r2 * err}
    x_e_hat_dot = (k_x_hat / k_e_hat).diff(_t).subs(law).subs(back)
    return sp.factor(sp.simplify(x_e_hat_dot.subs(S.k_x_hat, S.x_e_hat * S.k_e_hat)))


# --------------------------------------------------------------------------------------
# Section 4.2: discretised impedance
# --------------------------------------------------------------------------------------

@cache
def _difference_residual(form: str) -> sp.Expr:
    """``T^2`` times the backward-difference impedance equation, ``= 0``; ``T = 1`` if printed."""
    S = SYM
    _check_form(form)
    acc = (S.x_p_k - 2 * S.x_p_k1 + S.x_p_k2) / S.T**2
    vel = (S.x_p_k - S.x_p_k1) / S.T
    residual = sp.expand(S.T**2 * (S.m_d * acc + S.b_d * vel + S.k_d * S.x_p_k - S.e_k))
    if form == "printed":
        residual = residual.subs(S.T, 1)           # Eq. 38 is the T = 1 s case
    return residual


class DiscreteImpedance(NamedTuple):
    """Discrete impedance ``x_p(k) = a1 x_p(k-1) + a2 x_p(k-2) + b0 e(k)``."""

    difference_equation: sp.Eq
    """``Eq(x_p_k, a1 x_p_k1 + a2 x_p_k2 + b0 e_k)``."""
    coefficients: tuple[sp.Expr, sp.Expr, sp.Expr]
    """``(a1, a2, b0)``; ``b0`` in m/N."""
    transfer_function: sp.Expr
    """Pulse transfer function ``X_p(z) / E(z)``, m/N."""
    dc_gain: sp.Expr
    """``X_p(1) / E(1)``, m/N."""
    poles: tuple[sp.Expr, ...]
    """Roots of the denominator of ``transfer_function`` in ``z``."""


@cache
def discrete_impedance(form: str) -> DiscreteImpedance:
    """Difference equation and pulse transfer function of the discretised impedance.

    ``"corrected"``: backward differences ``x'' ~ (x(k) - 2 x(k-1) + x(k-2)) / T^2``,
    ``x' ~ (x(k) - x(k-1)) / T`` in ``m x_p'' + b x_p' + k_d x_p = e``, giving
    ``x_p(k) = [(2m + bT) x_p(k-1) - m x_p(k-2) + T^2 e(k)] / (m + bT + k_d T^2)``.
    ``"printed"``: the same with ``T = 1`` (the paper's Eq. 38,
    ``(m + b + k_d) x(k) = (2m + b) x(k-1) - m x(k-2) + e(k)``).

    Parameters
    ----------
    form : {"corrected", "printed"}
        Which discretisation.

    Returns
    -------
    DiscreteImpedance
        Difference equation, ``(a1, a2, b0)``, ``X_p(z)/E(z)``, its DC gain and poles.

    Raises
    ------
    ValueError
        If ``form`` is not one of :data:`FORMS`.

    Examples
    --------
    >>> d = discrete_impedance("corrected")
    >>> table1 = {SYM.m_d: 3, SYM.b_d: 500, SYM.k_d: 20000, SYM.T: sp.Rational(1, 1000)}
    >>> sorted(d.poles, key=lambda p: float(p.subs(table1)))[-1].subs(table1)
    15/16
    """
    S = SYM
    residual = _difference_residual(form)
    (x_k,) = sp.solve(residual, S.x_p_k)
    x_k = sp.expand(x_k)
    a1, a2, b0 = (sp.simplify(x_k.coeff(v)) for v in (S.x_p_k1, S.x_p_k2, S.e_k))
    if sp.simplify(x_k - (a1 * S.x_p_k1 + a2 * S.x_p_k2 + b0 * S.e_k)) != 0:
        raise RuntimeError(f"difference equation is not linear in the samples: {x_k}")
    # z-transform with zero initial conditions: x_p(k-i) -> z^-i X_p(z).
    X, E = sp.symbols("X_p E")
    shifted = residual.subs({S.x_p_k: X, S.x_p_k1: X / S.z, S.x_p_k2: X / S.z**2, S.e_k: E})
    (X_sol,) = sp.solve(shifted, X)
    tf = sp.cancel(X_sol / E)
    _, den = sp.fraction(tf)
    den_poly = sp.Poly(den, S.z)
    poles = tuple(r for r, mult in sp.roots(den_poly).items() for _ in range(mult))
    if len(poles) != den_poly.degree():
        raise RuntimeError(f"could not find all roots of {den}")
    return DiscreteImpedance(
        difference_equation=sp.Eq(S.x_p_k, a1 * S.x_p_k1 + a2 * S.x_p_k2 + b0 * S.e_k),
        coefficients=(a1, a2, b0),
        transfer_function=tf,
        dc_gain=sp.simplify(tf.subs(S.z, 1)),
        poles=poles,
    )


@cache
def discrete_closed_loop_polynomial(form: str) -> sp.Expr:
    """Characteristic polynomial of the discrete impedance on a spring environment.

    The loop has ONE sample of delay: ``e(k) = w - k_e x_p(k-1)`` with the
    constant ``w = f_d + k_e (x_e - x_d)`` (ideal inner loop, in contact).
    Substituting into the difference equation of :func:`discrete_impedance`
    (scaled so that ``x_p(k-2)`` has weight ``m``) gives

    * corrected: ``D z^2 - (2m + bT - k_e T^2) z + m``, ``D = m + bT + k_d T^2``;
    * printed: ``(m + b + k_d) z^2 - (2m + b - k_e) z + m``.

    Parameters
    ----------
    form : {"corrected", "printed"}
        Which discretisation.

    Returns
    -------
    sympy.Expr
        Expanded polynomial in :attr:`Symbols.z`.
    """
    S = SYM
    residual = _difference_residual(form)
    w = sp.Symbol("w", real=True)
    closed = sp.expand(residual.subs(S.e_k, w - S.k_e * S.x_p_k1))
    samples = (S.x_p_k, S.x_p_k1, S.x_p_k2)
    # Homogeneous part: x_p(k - i) -> z^(2 - i).
    return sp.expand(sum(closed.coeff(v) * S.z ** (2 - i) for i, v in enumerate(samples)))


@cache
def stability_limit(form: str) -> sp.Expr:
    """Largest environment stiffness for which the delayed discrete loop is stable, N/m.

    Jury's test for ``P(z) = a2 z^2 + a1 z + a0`` (``a2 > 0``): Schur stable
    iff ``P(1) > 0``, ``P(-1) > 0`` and ``|a0| < a2``. For
    :func:`discrete_closed_loop_polynomial` with positive parameters every
    condition but one holds identically; that one, ``P(-1) > 0``, bounds
    ``k_e`` from above.

    Parameters
    ----------
    form : {"corrected", "printed"}
        Which discretisation.

    Returns
    -------
    sympy.Expr
        ``4m + 2b + k_d`` (printed) or ``4m/T^2 + 2b/T + k_d`` (corrected).

    Examples
    --------
    >>> stability_limit("printed").subs({SYM.m_d: 3, SYM.b_d: 500, SYM.k_d: 20000})
    21012
    """
    S = SYM
    P = sp.Poly(discrete_closed_loop_polynomial(form), S.z)
    a2, a1, a0 = P.all_coeffs()
    conditions = [a2, P.eval(1), P.eval(-1), a2 - a0, a2 + a0]   # each must be > 0
    open_conditions = [c for c in map(sp.expand, conditions) if not c.is_positive]
    if len(open_conditions) != 1:
        raise RuntimeError(f"expected one k_e-dependent Jury condition, got {open_conditions}")
    (cond,) = open_conditions
    slope = sp.diff(cond, S.k_e)
    if not (-slope).is_positive or sp.diff(slope, S.k_e) != 0:
        raise RuntimeError(f"Jury condition {cond} > 0 is not an upper bound on k_e")
    (limit,) = sp.solve(cond, S.k_e)
    return sp.expand(limit)
