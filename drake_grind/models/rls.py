"""Recursive least squares on the contact model ``f = k_e x - k_x`` (``k_x = k_e x_e``).

The regressor is ``phi = [x, -1]`` and the parameters ``theta = [k_e, k_x]``; one sample
of the measured position ``x`` (m) and force ``f`` (N) updates them as (Ljung and
Soederstroem, *Theory and Practice of Recursive Identification*, MIT Press 1983; Ljung,
*System Identification*, 2nd ed., 1999, Section 11.2; Aastroem and Wittenmark, *Adaptive
Control*, 2nd ed., 1995, Sections 2.2 and 11.2)::

    eps   = f - phi . theta                     prediction error, N
    K     = P phi / (lambda + phi' P phi)
    theta = theta + K eps
    P     = (P - K phi' P) / lambda + diag(0, q)

with two kinds of forgetting: the exponential factor ``lambda`` (both parameters) and
the covariance addition ``q`` on ``k_x`` alone (Ljung 1999: the Kalman-filter form, a
random walk of ``k_x``). Along a grinding path the surface moves (``x_e``, hence ``k_x``,
drifts) while its stiffness does not, and the tool follows it at a nearly constant force:
data in which ``x`` changes and ``f`` does not. Forgetting ``k_e`` as well would drive
``k^_e`` to zero on them; the random walk of ``k_x`` explains them as the surface moving.
A change of ``k_e`` itself is caught by the covariance reset below.

with the safeguards a contact estimator needs (Aastroem and Wittenmark, Section 11.2,
"estimator windup"):

* a contact gate: nothing is updated while ``f <= contact_force_threshold`` (out of
  contact the model does not hold);
* conditional updating, the excitation guard: a sample updates nothing unless the model
  mispredicts it (``|eps| > dead_zone``) or it is informative (``phi' P phi >
  excitation_min``: the variance of the predicted force over the noise's). A tool at rest
  on a surface the estimate predicts brings no new information, and forgetting without
  it would blow the covariance up in the direction the data do not excite (windup);
* a covariance bound: the forgetting (``lambda`` and ``q``) is skipped when it would take
  ``P11`` or ``P22`` above ``covariance_limit`` times its initial value;
* covariance resetting (Goodwin and Sin, *Adaptive Filtering, Prediction and Control*,
  1984): a prediction error larger than ``reset_error`` that is also significant,
  ``eps^2 > (reset_sigmas force_std)^2 (1 + phi' P phi)`` (the variance of the
  innovation; Ljung and Soederstroem, Section 5.7), is a change of the environment: ``P``
  is set back to ``P0`` before the update, so the new data are not averaged with the old.
  (A model not yet identified mispredicts within its own uncertainty: no reset.)
* a projection ``k_e >= k_e_min`` (the reference divides by ``k_e``).

``P`` is symmetric and stored as ``(P11, P12, P22)``, in units of ``theta^2 / N^2``;
``P0 = diag(k_e_std^2, k_x_std^2) / force_std^2`` so that ``force_std^2 P`` is the
covariance of the estimate. The functions accept float, AutoDiffXd or symbolic scalars
(the branches are :func:`~drake_grind.models.scalar.if_then_else`), so the Drake system
calls exactly this code.
"""

from __future__ import annotations

from pydrake.math import max as drake_max
from pydrake.symbolic import Formula, logical_and

from drake_grind.models.scalar import if_then_else
from drake_grind.validation import check_positive

__all__ = ["rls_initial_covariance", "rls_step", "rls_trusted"]


def rls_initial_covariance(k_e_std: float, k_x_std: float, force_std: float):
    """``(P11, P12, P22)`` of ``P0 = diag(k_e_std^2, k_x_std^2) / force_std^2``.

    Parameters
    ----------
    k_e_std : float
        Prior standard deviation of ``k_e``, N/m.
    k_x_std : float
        Prior standard deviation of ``k_x = k_e x_e``, N.
    force_std : float
        Standard deviation of the force measurement, N.

    Examples
    --------
    >>> [float(f"{v:.6g}") for v in rls_initial_covariance(1e4, 100.0, 0.1)]
    [10000000000.0, 0.0, 1000000.0]
    """
    s = check_positive("force_std", force_std, "N") ** 2
    return (check_positive("k_e_std", k_e_std, "N/m") ** 2 / s, 0.0,
            check_positive("k_x_std", k_x_std, "N") ** 2 / s)


def rls_step(k_e, k_x, P11, P12, P22, x, f, *, forgetting: float, k_x_walk: float,
             dead_zone: float,
             excitation_min: float, reset_error: float, reset_sigmas: float,
             force_std: float, P0, covariance_limit: float, k_e_min: float,
             contact_force_threshold: float = 0.0, gate_on_contact: bool = True):
    """One sample of the guarded RLS; returns ``(k_e, k_x, P11, P12, P22)``.

    Parameters
    ----------
    k_e, k_x : scalar
        Current estimates, N/m and N.
    P11, P12, P22 : scalar
        Current covariance (normalised), see the module docstring.
    x, f : scalar
        Measured position (m) and force (N).
    forgetting : float
        ``lambda`` in (0, 1] (1: no exponential forgetting).
    k_x_walk : float
        ``q``, the variance added to ``P22`` per update (normalised, as ``P``).
    dead_zone : float
        With ``excitation_min``: a sample updates only if ``|eps| > dead_zone`` (N) or
        ``phi' P phi > excitation_min`` (evaluated after a reset).
    excitation_min : float
        See ``dead_zone``; dimensionless.
    reset_error : float
        ``|eps|`` above this, if also significant (``reset_sigmas``), resets ``P`` to
        ``P0`` first, N (0: never).
    reset_sigmas : float
        Significance of a reset, in standard deviations of the innovation.
    force_std : float
        Standard deviation of the force measurement, N (the scale of ``P``).
    P0 : tuple of 3 floats
        Initial (and reset) covariance ``(P11, P12, P22)``.
    covariance_limit : float
        Forgetting is skipped when it would take ``P11`` or ``P22`` above this multiple
        of its ``P0`` value.
    k_e_min : float
        Projection floor of ``k_e``, N/m.
    contact_force_threshold : float
        With ``gate_on_contact``, no update while ``f <= contact_force_threshold``, N.
    """
    eps = f - (k_e * x - k_x)
    abs_eps = abs(eps)
    if reset_error > 0.0:
        r_before = x * (P11 * x - P12) - (P12 * x - P22)
        big = abs_eps > reset_error
        significant = eps * eps > (reset_sigmas * force_std) ** 2 * (1.0 + r_before)
        reset = logical_and(big, significant) if isinstance(big, Formula) or \
            isinstance(significant, Formula) else bool(big) and bool(significant)
        P11r = if_then_else(reset, P0[0], P11)
        P12r = if_then_else(reset, P0[1], P12)
        P22r = if_then_else(reset, P0[2], P22)
    else:
        P11r, P12r, P22r = P11, P12, P22
    # P phi with phi = [x, -1]
    g1 = P11r * x - P12r
    g2 = P12r * x - P22r
    r = x * g1 - g2  # phi' P phi >= 0
    denom = forgetting + r
    K1, K2 = g1 / denom, g2 / denom
    k_e_new = drake_max(k_e + K1 * eps, k_e_min)
    k_x_new = k_x + K2 * eps
    # P - K (P phi)' (symmetric), then / lambda + diag(0, q) unless that passes the bound
    Q11 = P11r - K1 * g1
    Q12 = P12r - K1 * g2
    Q22 = P22r - K2 * g2
    lam = forgetting
    ok11 = Q11 <= lam * covariance_limit * P0[0]
    ok22 = Q22 + lam * k_x_walk <= lam * covariance_limit * P0[2]

    def forget(q, add=0.0):
        return if_then_else(ok11, if_then_else(ok22, q / lam + add, q), q)

    Q11, Q12, Q22 = forget(Q11), forget(Q12), forget(Q22, k_x_walk)
    mispredicted = abs_eps > dead_zone
    informative = r > excitation_min
    if gate_on_contact:
        in_contact = f > contact_force_threshold

        def pick(new, old):
            return if_then_else(in_contact, if_then_else(
                mispredicted, new, if_then_else(informative, new, old)), old)
    else:
        def pick(new, old):
            return if_then_else(mispredicted, new, if_then_else(informative, new, old))
    return (pick(k_e_new, k_e), pick(k_x_new, k_x), pick(Q11, P11), pick(Q12, P12),
            pick(Q22, P22))


def rls_trusted(P11, P22, P0, std_ratio: float):
    """Whether both parameters are identified: ``P11 <= r^2 P0_11`` and ``P22 <= r^2 P0_22``
    (their standard deviations below ``std_ratio`` of the prior's). A bool, or a symbolic
    Formula for symbolic arguments (use with ``if_then_else``)."""
    rho = std_ratio * std_ratio
    a = P11 <= rho * P0[0]
    b = P22 <= rho * P0[2]
    if isinstance(a, Formula) or isinstance(b, Formula):
        return logical_and(a, b)
    return bool(a) and bool(b)
