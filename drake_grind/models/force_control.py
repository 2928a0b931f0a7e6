"""Discrete force laws beyond the paper's: adaptive variable impedance and PI force control.

Sign convention (EQUATIONS.md): ``x`` along the tool axis, positive INTO the workpiece;
``e = f_d - f``; a positive error moves the command into the part. SI units.

Adaptive variable impedance (Jung, Hsia and Bonitz, "Force tracking impedance control of
robot manipulators under unknown environment", IEEE Trans. Control Systems Technology
12(3):474-483, 2004; in the discrete form used for robotic grinding and polishing by Duan,
Gan, Chen and Dai, "Adaptive variable impedance control for dynamic contact force tracking
in uncertain environment", Robotics and Autonomous Systems 102:54-65, 2018): the target
stiffness along the force direction is zero and the damping is adapted from the force
error, ``b -> b + b Phi / x_p'``, which makes the impedance::

    m x_p'' + b (x_p' - Phi) = e,        Phi(k) = Phi(k-1) + sigma e(k-1) / b

(Jung et al. write ``e`` for the position error of the opposite sign; here ``x_p`` is the
command's offset from the reference, so ``Phi`` enters with a minus and a persistent
positive error pushes the tool in). With backward differences over the sample time ``T``::

    x_p(k) = [(2m + bT) x_p(k-1) - m x_p(k-2) + T^2 (e(k) + b Phi(k))] / (m + bT)

At rest ``Phi`` stops changing only at ``e = 0``, whatever ``k_e`` and ``x_e``: zero
steady-state error without estimating the environment, and ``Phi`` tracks a surface moving
at a constant speed (a ramp, which plain k = 0 impedance follows with an error ``b v``).
The continuous loop on a spring ``k_e`` is ``m s^3 + b s^2 + k_e s + (sigma / T) k_e``:
stable for ``sigma < b T / m`` for every ``k_e`` (Routh).

PI force control (integral force control with a proportional term: Volpe and Khosla, "A
theoretical and experimental investigation of explicit force control strategies for
manipulators", IEEE Trans. Automatic Control 38(11):1634-1650, 1993; Wilfinger, Wen and
Murphy, "Integral force control with robustness enhancement", IEEE Control Systems
Magazine 14(1):31-40, 1994): the admittance ``X / E = k_p + k_i / s`` on a position-
controlled robot, with a first-order filter on the force error::

    e_f(k) = e_f(k-1) + alpha (e(k) - e_f(k-1)),    alpha = 1 - exp(-2 pi f_lp T)
    I(k)   = I(k-1) + k_i T e_f(k)
    x_c(k) = x_r + k_p e_f(k) + I(k)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_grind.validation import check_nonnegative, check_positive

__all__ = ["VariableImpedanceCoefficients", "variable_impedance_coefficients",
           "lowpass_alpha", "pi_gains_for_crossover"]


@dataclass(frozen=True)
class VariableImpedanceCoefficients:
    """``x_p(k) = a1 x_p(k-1) + a2 x_p(k-2) + b0 (e(k) + b Phi(k))``."""

    a1: float
    a2: float
    b0: float


def variable_impedance_coefficients(m_d: float, b_d: float, T: float
                                    ) -> VariableImpedanceCoefficients:
    """Backward-difference coefficients of ``m x_p'' + b x_p' = u`` over ``T`` (k = 0).

    Examples
    --------
    >>> c = variable_impedance_coefficients(3.0, 500.0, 1e-3)
    >>> round(c.a1, 6), round(c.a2, 6), round(c.b0 * 1e7, 6)
    (1.857143, -0.857143, 2.857143)
    """
    m = check_positive("m_d", m_d, "kg")
    b = check_nonnegative("b_d", b_d, "N s/m")
    T = check_positive("T", T, "s")
    d = m + b * T
    return VariableImpedanceCoefficients((2.0 * m + b * T) / d, -m / d, T * T / d)


def lowpass_alpha(cutoff_hz: float, T: float) -> float:
    """Gain ``alpha = 1 - exp(-2 pi f T)`` of the first-order filter
    ``y(k) = y(k-1) + alpha (u(k) - y(k-1))`` (its pole is the sampled continuous one);
    1 (no filter) for a cut-off of 0.

    Examples
    --------
    >>> round(lowpass_alpha(5.0, 1e-3), 8)
    0.03092757
    >>> lowpass_alpha(0.0, 1e-3)
    1.0
    """
    f = check_nonnegative("cutoff_hz", cutoff_hz, "Hz")
    if f == 0.0:
        return 1.0
    return 1.0 - math.exp(-2.0 * math.pi * f * check_positive("T", T, "s"))


def pi_gains_for_crossover(plant_response: complex, omega_c: float, phase_margin_deg: float,
                           T: float, lowpass_hz: float) -> tuple[float, float]:
    """``(k_p, k_i)`` that put the loop's gain crossover at ``omega_c`` with the margin.

    The loop is ``L(z) = P(z) F(z) (k_p + k_i T z / (z - 1))`` with ``F`` the force-error
    filter (:func:`lowpass_alpha`) and ``P(e^{j omega_c T}) = plant_response`` the plant
    from the position command to the measured force (N/m; from a linearisation). At
    ``z = e^{j theta}`` the integrator ``T z / (z - 1) = T/2 - j (T/2) cot(theta/2)``, so
    ``|L| = 1`` and ``arg L = -180 deg + margin`` fix ``k_i`` by the imaginary part and
    ``k_p`` by the real part of the required ``C = e^{j(margin - pi)} / (P F)``.

    Raises
    ------
    ValueError
        If the specification needs a negative gain (a PI cannot add the phase lag, or
        lead, it asks for); the message says which.
    """
    th = check_positive("omega_c", omega_c, "rad/s") * check_positive("T", T, "s")
    if not th < math.pi:
        raise ValueError(f"omega_c = {omega_c:g} rad/s is above the Nyquist frequency "
                         f"{math.pi / T:g} rad/s")
    z = np.exp(1j * th)
    a = lowpass_alpha(lowpass_hz, T)
    F = a * z / (z - (1.0 - a))
    c = np.exp(1j * (math.radians(phase_margin_deg) - math.pi)) / (complex(plant_response) * F)
    k_i = -2.0 * c.imag * math.tan(th / 2.0) / T
    k_p = c.real - k_i * T / 2.0
    if k_i <= 0.0:
        raise ValueError(f"a {phase_margin_deg:g} deg margin at {omega_c:g} rad/s needs phase "
                         "lead, which a PI cannot give (k_i would be negative); lower the "
                         "crossover or the margin")
    if k_p < 0.0:
        raise ValueError(f"a {phase_margin_deg:g} deg margin at {omega_c:g} rad/s needs more "
                         "lag than an integrator (k_p would be negative); raise the margin "
                         "or filter the force error lower (lowpass_hz)")
    return float(k_p), float(k_i)
