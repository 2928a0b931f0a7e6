"""The analytic stability limit a sweep is read against: the discrete law's Jury limit in
``k_e`` (EQUATIONS.md Section 4.2), and the boundary a sweep measured."""

from __future__ import annotations

import copy

import numpy as np

from drake_grind.models.impedance import corrected_stability_limit, printed_eq38_stability_limit
from drake_grind.scenario_keys import set_value

__all__ = ["STIFFNESS_KEYS", "LIMIT_KEYS", "jury_limit", "limit_along", "measured_boundary",
           "steady_contact_sweep"]

#: The environment stiffness of each scenario kind.
STIFFNESS_KEYS = {"line": "environment.k_e", "arm": "surface.k_e", "job": "workpiece.k_e"}
#: The keys the limit depends on.
LIMIT_KEYS = ("controller.impedance.m_d", "controller.impedance.b_d",
              "controller.impedance.k_d", "controller.period", "controller.discretisation")


def jury_limit(controller) -> float:
    """Largest ``k_e`` (N/m) for which the controller's discrete law is stable with one
    sample of loop delay: ``4 m/T^2 + 2 b/T + k_d`` (corrected), ``4 m + 2 b + k_d``
    (the printed Eq. 38)."""
    imp = controller.impedance
    if controller.discretisation == "corrected":
        return corrected_stability_limit(imp.m_d, imp.b_d, imp.k_d, controller.period)
    return printed_eq38_stability_limit(imp.m_d, imp.b_d, imp.k_d)


def limit_along(base, key: str | None, values) -> np.ndarray:
    """The Jury limit of ``base`` with ``key`` set to each of ``values`` (a key the limit
    does not depend on, or None: the base's limit for every value)."""
    values = list(values)
    if key not in LIMIT_KEYS:
        return np.full(len(values), jury_limit(base.controller))
    out = []
    for v in values:
        sc = copy.deepcopy(base)
        set_value(sc, key, v)
        out.append(jury_limit(sc.controller))
    return np.array(out)


def measured_boundary(k_e, other, outcome, stable=("settled",)):
    """Where a grid sweep over ``k_e`` and another key lost stability.

    For each value of ``other``: the stiffest set whose outcome is in ``stable`` below the
    softest one that is not (``k_stable``), and that one (``k_unstable``); NaN where the
    column has none. With every set started in steady contact, ``stable=("settled",)``
    reads a bouncing limit cycle (contact lost, not settled) as the loss of stability it
    is: the unilateral contact bounds a divergence, so it need not reach the force limit.

    Returns
    -------
    (others, k_stable, k_unstable) : three ndarrays
    """
    k_e = np.asarray(k_e, dtype=float)
    other = np.asarray(other)
    outcome = np.asarray(outcome)
    others = np.unique(other)
    k_stable, k_unstable = [], []
    for o in others:
        sel = other == o
        k, res = k_e[sel], outcome[sel]
        order = np.argsort(k)
        k, res = k[order], res[order]
        bad = np.flatnonzero(~np.isin(res, list(stable)))
        if not bad.size:
            k_stable.append(k[-1])
            k_unstable.append(np.nan)
            continue
        first = bad[0]
        k_unstable.append(k[first])
        k_stable.append(k[first - 1] if first > 0 else np.nan)
    return others, np.array(k_stable), np.array(k_unstable)


def steady_contact_sweep(base, k_e, other_key: str | None = None, other_values=(None,), *,
                         step: float = 1e-8, t_step: float = 0.05, traces: bool = False):
    """The loop's own stability over ``k_e`` (and another key), free of the impact.

    Every set starts at rest in steady contact at ``F_d`` (the tool at ``x_e + F_d /
    k_e``, the estimates at the truth ``k^_e = k_e``, ``x^_e = x_e``, or for plain
    impedance the zero-error reference ``x_d = x_e + F_d / k_e``; ``at_rest``
    initialisation) and the surface moves ``step`` (m) towards the tool at ``t_step``
    (s): a stable loop settles back to ``F_d``, an unstable one grows until the force
    limit stops it or the contact bounces. The grid is every ``(k_e, other)`` pair,
    ``k_e`` fastest. ``base`` is a 1-D scenario (its own steps are replaced).

    Returns
    -------
    LineBatchResult
        Of :func:`drake_grind.line.batch.simulate_line_batch`; its batch's values hold
        the grid and the derived starting values.
    """
    from drake_grind.config import Step
    from drake_grind.line.batch import LineBatch, simulate_line_batch

    sc = copy.deepcopy(base)
    sc.environment.k_e_steps = []
    sc.environment.x_e_steps = [Step(time=float(t_step), value=sc.environment.x_e - step)]
    sc.controller.initialisation = "at_rest"
    k_grid, o_grid = np.meshgrid(np.asarray(k_e, dtype=float), np.asarray(other_values,
                                                                        dtype=object))
    values = {"environment.k_e": k_grid.ravel()}
    if other_key is not None:
        values[other_key] = list(o_grid.ravel())
    probe = LineBatch(sc, values)
    K = probe.column("environment.k_e").astype(float)
    x_e = probe.column("environment.x_e").astype(float)
    f_d = probe.column("controller.f_d").astype(float)
    x_star = x_e + f_d / K
    values.update({"robot.x0": x_star, "controller.x_d": x_star,
                   "controller.adaptation.k_e_hat0": K,
                   "controller.adaptation.x_e_hat0": x_e,
                   "environment.x_e_steps[0].value": x_e - step})
    return simulate_line_batch(LineBatch(sc, values), traces=traces)
