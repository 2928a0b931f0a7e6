"""Online estimation of environment stiffness and position (paper Section 3.3).

The environment along the normal is ``f = k_e x - k_x`` with ``k_x = k_e x_e``
(a force, N). The estimate is ``f^ = k^_e x - k^_x`` and the parameter error
``Phi = [k^_e - k_e, k^_x - k_x]`` gives ``f^ - f = [x, -1] . Phi``. The
gradient law with ``Gamma = diag(r1, r2)`` is::

    k^_e' = -r1 x (f^ - f)
    k^_x' = +r2 (f^ - f)

equivalently, in ``x^_e = k^_x / k^_e`` (the form the paper prints, with its
signs restored; EQUATIONS.md Section 3.3)::

    x^_e' = (f^ - f) (r1 x x^_e + r2) / k^_e

and the reference ``x^_d = x^_e + f_d / k^_e``. With ``V = Phi^T Gamma^-1 Phi``
one gets ``V' = -2 (f^ - f)^2``: bounded estimates and ``f^ - f -> 0``, hence
``f -> f_d``, but NOT in general ``k^_e -> k_e`` (no persistent excitation).

Discrete form used here (sample time ``T``, forward Euler), and the two
safeguards a user needs:

* projection: ``k^_e`` never goes below ``k_e_min`` (> 0);
* gating: the estimate is frozen while ``f <= contact_force_threshold``
  (otherwise ``x^_e`` follows the robot through free space).

The functions accept float, AutoDiffXd or symbolic scalars so that the Drake
system in :mod:`drake_grind.systems` calls exactly this code.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.math import max as drake_max

from drake_grind.models.scalar import if_then_else
from drake_grind.validation import check_finite, check_positive

__all__ = [
    "estimate_force",
    "estimator_derivatives",
    "estimator_step",
    "reference_from_estimates",
    "OnlineEnvironmentEstimator",
]


def estimate_force(k_e_hat, x_e_hat, x):
    """Estimated contact force ``f^ = k^_e (x - x^_e)``, N (no unilateral clip)."""
    return k_e_hat * (x - x_e_hat)


def estimator_derivatives(k_e_hat, x_e_hat, x, f, r1, r2):
    """Time derivatives ``(k^_e', x^_e')`` of the paper's law, in N/(m s) and m/s.

    Parameters
    ----------
    k_e_hat : scalar
        Current stiffness estimate, N/m (> 0).
    x_e_hat : scalar
        Current environment position estimate, m.
    x : scalar
        Measured tool position along the normal, m.
    f : scalar
        Measured contact force, N.
    r1 : float
        Adaptation gain of ``k^_e``, 1/(m s) in the sense ``k^_e' = -r1 x (f^ - f)``.
    r2 : float
        Adaptation gain of ``k^_x``, 1/s.
    """
    err = estimate_force(k_e_hat, x_e_hat, x) - f
    dk = -r1 * x * err
    dx = err * (r1 * x * x_e_hat + r2) / k_e_hat
    return dk, dx


def estimator_step(k_e_hat, x_e_hat, x, f, *, r1, r2, T, k_e_min, contact_force_threshold,
                   gate_on_contact=True):
    """One sample of the discrete estimator; returns the new ``(k^_e, x^_e)``.

    Forward Euler over ``T`` of :func:`estimator_derivatives`, then projection
    of ``k^_e`` onto ``[k_e_min, inf)``; if ``gate_on_contact``, the estimates
    are held while ``f <= contact_force_threshold``. A stiffness estimate that is not
    positive raises ``ValueError`` (the law divides by it).
    """
    if type(k_e_hat) is float and type(x_e_hat) is float and type(x) is float \
            and type(f) is float:
        # The same arithmetic in plain floats, the controller's 1 kHz path (3 us instead of
        # 17 us through the scalar-generic branches below; results bit-identical).
        if not k_e_hat > 0.0:
            raise ValueError(f"k_e_hat must be > 0 N/m (the law divides by the stiffness "
                             f"estimate), got {k_e_hat!r} N/m")
        if gate_on_contact and not f > contact_force_threshold:
            return k_e_hat, x_e_hat
        err = k_e_hat * (x - x_e_hat) - f
        k_new = k_e_hat + T * (-r1 * x * err)
        if not k_new >= k_e_min:
            k_new = float(k_e_min)
        return k_new, x_e_hat + T * (err * (r1 * x * x_e_hat + r2) / k_e_hat)
    dk, dx = estimator_derivatives(k_e_hat, x_e_hat, x, f, r1, r2)
    k_new = drake_max(k_e_hat + T * dk, k_e_min)
    x_new = x_e_hat + T * dx
    if gate_on_contact:
        in_contact = f > contact_force_threshold
        k_new = if_then_else(in_contact, k_new, k_e_hat)
        x_new = if_then_else(in_contact, x_new, x_e_hat)
    return k_new, x_new


def reference_from_estimates(f_d, k_e_hat, x_e_hat):
    """Adaptive reference ``x^_d = x^_e + f_d / k^_e``, m."""
    return x_e_hat + f_d / k_e_hat


@dataclass
class OnlineEnvironmentEstimator:
    """Plain-Python form of the estimator, for scripts and notebooks.

    Parameters
    ----------
    k_e_hat : float
        Initial stiffness estimate, N/m, > 0.
    x_e_hat : float
        Initial environment position estimate, m.
    r1, r2 : float
        Adaptation gains (> 0), see :func:`estimator_derivatives`.
    T : float
        Sample time, s, > 0.
    k_e_min : float
        Projection floor for ``k^_e``, N/m, > 0.
    contact_force_threshold : float
        Estimation runs only while ``f`` exceeds this, N.
    gate_on_contact : bool
        Enable the contact gate.

    Examples
    --------
    >>> est = OnlineEnvironmentEstimator(2e4, 0.013, 10.0, 20.0, 1e-3)
    >>> est.update(x=0.0105, f=7.5)
    >>> round(est.x_e_hat, 6) < 0.013
    True
    """

    k_e_hat: float
    x_e_hat: float
    r1: float
    r2: float
    T: float
    k_e_min: float = 100.0
    contact_force_threshold: float = 0.0
    gate_on_contact: bool = True

    def __post_init__(self):
        check_positive("k_e_hat", self.k_e_hat, "N/m")
        check_finite("x_e_hat", self.x_e_hat)
        check_positive("r1", self.r1)
        check_positive("r2", self.r2)
        check_positive("T", self.T, "s")
        check_positive("k_e_min", self.k_e_min, "N/m")
        check_finite("contact_force_threshold", self.contact_force_threshold)

    def update(self, x: float, f: float) -> None:
        """Advance one sample with measured position ``x`` (m) and force ``f`` (N)."""
        x = check_finite("x", x)
        f = check_finite("f", f)
        self.k_e_hat, self.x_e_hat = estimator_step(
            self.k_e_hat, self.x_e_hat, x, f, r1=self.r1, r2=self.r2, T=self.T,
            k_e_min=self.k_e_min, contact_force_threshold=self.contact_force_threshold,
            gate_on_contact=self.gate_on_contact)

    def reference(self, f_d: float) -> float:
        """Current reference ``x^_d`` for the desired force ``f_d`` (N), m."""
        return reference_from_estimates(f_d, self.k_e_hat, self.x_e_hat)
