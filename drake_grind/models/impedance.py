"""Position-based impedance control along the contact normal (paper Sections 3.1, 3.2, 4.2).

Sign convention (EQUATIONS.md): ``x`` is the tool position along the contact
normal, positive INTO the workpiece; the contact force is
``f = k_e * max(x - x_e, 0)`` (compression positive); the force error is
``e = f_d - f``. The outer impedance loop acts on the position offset
``x_p = x - x_d``::

    m_d x_p'' + b_d x_p' + k_d x_p = e = f_d - f

so an excess of force (``e < 0``) makes the robot retract.

All quantities are SI: m, N, s, kg, N/m, N s/m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_grind.validation import check_finite, check_nonnegative, check_positive

__all__ = [
    "steady_state_error",
    "steady_state_force",
    "zero_error_reference",
    "equivalent_stiffness",
    "impedance_transfer_function",
    "DiscreteImpedanceCoefficients",
    "discrete_coefficients",
    "printed_eq38_coefficients",
    "discrete_update",
    "printed_eq38_update",
    "static_initial_offset",
    "printed_eq38_stability_limit",
    "corrected_stability_limit",
]


def equivalent_stiffness(k_d: float, k_e: float) -> float:
    """Series stiffness ``k_eq = k_e k_d / (k_e + k_d)`` in N/m.

    Parameters
    ----------
    k_d : float
        Target (impedance) stiffness, N/m, > 0.
    k_e : float
        Environment stiffness, N/m, > 0.
    """
    k_d = check_positive("k_d", k_d, "N/m")
    k_e = check_positive("k_e", k_e, "N/m")
    return k_e * k_d / (k_e + k_d)


def steady_state_error(f_d: float, k_d: float, k_e: float, x_d: float, x_e: float) -> float:
    """Steady-state force error of plain impedance control (EQUATIONS.md Section 3.2).

    ``e_ss = k_d / (k_d + k_e) * [f_d + k_e (x_e - x_d)] = k_eq (f_d / k_e + x_e - x_d)``,
    for an ideal inner position loop while the tool stays in contact. The contact is
    unilateral: when the reference leaves the tool short of the surface (``x_d + f_d / k_d
    <= x_e``, where the formula would give a pulling force) it settles in free space, and
    ``e_ss = f_d`` (``f_ss = 0``) is returned.

    Parameters
    ----------
    f_d : float
        Desired contact force, N.
    k_d : float
        Target stiffness of the impedance, N/m, > 0.
    k_e : float
        Environment stiffness, N/m, > 0.
    x_d : float
        Reference position along the normal (into the workpiece), m.
    x_e : float
        Environment (surface) position along the normal, m.

    Returns
    -------
    float
        ``f_d - f_ss`` in N.

    Examples
    --------
    >>> round(steady_state_error(5.0, 2e4, 1.5e4, 0.01025, 0.010), 9)
    0.714285714
    """
    return f_d - steady_state_force(f_d, k_d, k_e, x_d, x_e)


def steady_state_force(f_d: float, k_d: float, k_e: float, x_d: float, x_e: float) -> float:
    """Steady-state contact force ``f_ss = k_eq (f_d / k_d + x_d - x_e)`` in N, or 0 when
    that is not positive (the tool settles in free space, ``x_d + f_d / k_d <= x_e``).

    Same arguments as :func:`steady_state_error`; ``f_ss = f_d - e_ss``.

    Examples
    --------
    >>> round(steady_state_force(5.0, 2e4, 1.5e4, 0.01025, 0.010), 9)
    4.285714286
    >>> steady_state_force(5.0, 2e4, 1.5e4, 0.009, 0.010)  # 0.75 mm short of the surface
    0.0
    """
    f_d = check_finite("f_d", f_d)
    x_d = check_finite("x_d", x_d)
    x_e = check_finite("x_e", x_e)
    k_eq = equivalent_stiffness(k_d, k_e)
    return max(k_eq * (f_d / k_d + x_d - x_e), 0.0)


def zero_error_reference(f_d: float, k_e: float, x_e: float) -> float:
    """Reference that zeroes the steady-state error: ``x_d = x_e + f_d / k_e`` in m.

    Parameters
    ----------
    f_d : float
        Desired contact force, N.
    k_e : float
        Environment stiffness, N/m, > 0.
    x_e : float
        Environment position, m.
    """
    f_d = check_finite("f_d", f_d)
    k_e = check_positive("k_e", k_e, "N/m")
    x_e = check_finite("x_e", x_e)
    return x_e + f_d / k_e


def impedance_transfer_function(m_d: float, b_d: float, k_d: float):
    """Continuous impedance ``X_p(s) / E(s) = 1 / (m_d s^2 + b_d s + k_d)``.

    Parameters
    ----------
    m_d : float
        Target mass, kg, > 0.
    b_d : float
        Target damping, N s/m, >= 0.
    k_d : float
        Target stiffness, N/m, > 0.

    Returns
    -------
    control.TransferFunction
        Input ``e`` (force error, N), output ``x_p`` (position offset, m).
    """
    import control

    m_d = check_positive("m_d", m_d, "kg")
    b_d = check_nonnegative("b_d", b_d, "N s/m")
    k_d = check_positive("k_d", k_d, "N/m")
    return control.tf([1.0], [m_d, b_d, k_d], inputs="e", outputs="x_p", name="impedance")


@dataclass(frozen=True)
class DiscreteImpedanceCoefficients:
    """``x_p(k) = a1 x_p(k-1) + a2 x_p(k-2) + b0 e(k)``.

    Attributes
    ----------
    a1 : float
        Weight of ``x_p(k-1)``, dimensionless.
    a2 : float
        Weight of ``x_p(k-2)``, dimensionless.
    b0 : float
        Weight of ``e(k)``, m/N.
    """

    a1: float
    a2: float
    b0: float

    @property
    def dc_gain(self) -> float:
        """Static gain ``x_p / e`` at z = 1, m/N."""
        return self.b0 / (1.0 - self.a1 - self.a2)

    def poles(self) -> np.ndarray:
        """Roots of ``z^2 - a1 z - a2`` (open loop, no environment)."""
        return np.roots([1.0, -self.a1, -self.a2])


def _check_mbk(m_d, b_d, k_d):
    return (check_positive("m_d", m_d, "kg"), check_nonnegative("b_d", b_d, "N s/m"),
            check_positive("k_d", k_d, "N/m"))


def discrete_coefficients(m_d: float, b_d: float, k_d: float, T: float
                          ) -> DiscreteImpedanceCoefficients:
    """Backward-difference discretisation WITH the sample time (EQUATIONS.md Section 4.2).

    ``x_p(k) = [(2 m + b T) x_p(k-1) - m x_p(k-2) + T^2 e(k)] / (m + b T + k_d T^2)``;
    DC gain ``1 / k_d``.

    Parameters
    ----------
    m_d, b_d, k_d : float
        Target mass (kg, > 0), damping (N s/m, >= 0), stiffness (N/m, > 0).
    T : float
        Sample time, s, > 0.
    """
    m, b, k = _check_mbk(m_d, b_d, k_d)
    T = check_positive("T", T, "s")
    D = m + b * T + k * T * T
    return DiscreteImpedanceCoefficients((2 * m + b * T) / D, -m / D, T * T / D)


def printed_eq38_coefficients(m_d: float, b_d: float, k_d: float
                              ) -> DiscreteImpedanceCoefficients:
    """The paper's printed Eq. 38, which drops the sample time (it is the T = 1 s case).

    ``x_p(k) = [(2 m + b) x_p(k-1) - m x_p(k-2) + e(k)] / (m + b + k_d)``.
    Its DC gain is still ``1 / k_d`` but, run at 1 kHz, it is a near-static
    compliance whose loop is stable only for ``k_e < 4 m + 2 b + k_d``
    (see :func:`printed_eq38_stability_limit`). Kept to show why it fails.
    """
    m, b, k = _check_mbk(m_d, b_d, k_d)
    D = m + b + k
    return DiscreteImpedanceCoefficients((2 * m + b) / D, -m / D, 1.0 / D)


def discrete_update(x_p1: float, x_p2: float, e: float, m_d: float, b_d: float,
                    k_d: float, T: float) -> float:
    """One step of the corrected discrete impedance; returns ``x_p(k)`` in m.

    Parameters
    ----------
    x_p1, x_p2 : float
        ``x_p(k-1)`` and ``x_p(k-2)``, m.
    e : float
        Force error ``f_d - f`` at step k, N.
    m_d, b_d, k_d, T : float
        See :func:`discrete_coefficients`.
    """
    c = discrete_coefficients(m_d, b_d, k_d, T)
    return c.a1 * x_p1 + c.a2 * x_p2 + c.b0 * check_finite("e", e)


def printed_eq38_update(x_p1: float, x_p2: float, e: float, m_d: float, b_d: float,
                        k_d: float) -> float:
    """One step of the paper's printed Eq. 38 (no sample time); returns ``x_p(k)`` in m."""
    c = printed_eq38_coefficients(m_d, b_d, k_d)
    return c.a1 * x_p1 + c.a2 * x_p2 + c.b0 * check_finite("e", e)


def static_initial_offset(e0: float, k_d: float) -> float:
    """Start-up value of the offsets from the static model ``k_d x_p = e`` (paper Eq. 39), m."""
    return check_finite("e0", e0) / check_positive("k_d", k_d, "N/m")


def printed_eq38_stability_limit(m_d: float, b_d: float, k_d: float) -> float:
    """Largest environment stiffness (N/m) for which printed Eq. 38 is stable.

    With the one-sample loop delay of a real controller, the closed loop
    ``(m+b+k_d) z^2 - (2m+b-k_e) z + m`` is Schur stable only for
    ``k_e < 4 m + 2 b + k_d`` (Jury's condition P(-1) > 0).
    """
    m, b, k = _check_mbk(m_d, b_d, k_d)
    return 4 * m + 2 * b + k


def corrected_stability_limit(m_d: float, b_d: float, k_d: float, T: float) -> float:
    """Largest environment stiffness (N/m) for which the corrected law is stable.

    Closed loop with one-sample delay: ``D z^2 - (2m + bT - k_e T^2) z + m``,
    ``D = m + bT + k_d T^2``; stable for ``k_e < 4 m / T^2 + 2 b / T + k_d``.
    """
    m, b, k = _check_mbk(m_d, b_d, k_d)
    T = check_positive("T", T, "s")
    return 4 * m / T**2 + 2 * b / T + k
