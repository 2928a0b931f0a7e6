"""Linearisation of the closed 1-D loop with Drake, handed to python-control.

The loop is run to its steady state, then converted to AutoDiffXd (possible
because every system is a ``TemplateSystem``) and differentiated there, which
gives the discrete ``A, B, C, D`` around it. This is what Drake's
``Linearize`` does; it is done here by hand because ``Linearize`` accepts a
discrete system only if ALL its state is one group (``IsDifferenceEquationSystem``),
which a diagram of several discrete systems never is (Drake 1.51). The
controller alone is such a system, and the tests check that ``Linearize`` and
this function agree on it (:func:`linearize_discrete`). The input is
the environment's ``surface_offset`` (m, added to ``x_e``); the outputs are
the contact force (N) and the tool position (m). The result is a discrete
``control.StateSpace`` with ``dt = T`` and signals named after the Drake ports.
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.analysis import Simulator

from drake_grind.config import LineScenario
from drake_grind.line.loop import MakeLineLoop
from drake_grind.metrics import settling_time
from drake_grind.models.impedance import zero_error_reference

__all__ = [
    "linearize_discrete",
    "LinearisedLoop",
    "linearize_line_loop",
    "loop_poles",
    "plain_impedance_at_rest",
    "at_rest_in_contact",
    "stability_margin_sweep",
    "stable_k_e_range",
    "printed_eq38_margin_sweep",
    "linear_step_settling_time",
]

_OUTPUTS = ("force", "position")


@dc.dataclass
class LinearisedLoop:
    """The linearised closed loop.

    Attributes
    ----------
    sys : control.StateSpace
        Discrete (``dt = T``); input ``surface_offset`` (m); outputs ``force``
        (N) and ``position`` (m); states named ``<system>.<state>``.
    t_lin : float
        Time at which the loop was linearised, s.
    x0 : ndarray
        The discrete state there (the equilibrium), for the states kept.
    u0 : ndarray
        The input there (0).
    """

    sys: object
    t_lin: float
    x0: np.ndarray
    u0: np.ndarray

    @property
    def state_names(self) -> list[str]:
        return list(self.sys.state_labels)


def _discrete_state_values(context) -> list[np.ndarray]:
    ds = context.get_discrete_state()
    return [ds.get_vector(i).CopyToVector() for i in range(ds.num_groups())]


def linearize_discrete(system, context, input_ports, output_ports, *,
                       equilibrium_tolerance: float = 1e-6):
    """First-order Taylor expansion of a discrete system around ``context``.

    ``x[n+1] = A x[n] + B u[n]``, ``y[n] = C x[n] + D u[n]`` in deviations,
    with ``x`` all discrete state groups stacked in Context order, ``u`` the
    named input ports stacked (their values fixed in ``context``), ``y`` the
    named output ports stacked.

    Parameters
    ----------
    system : System
        Scalar-convertible to AutoDiffXd; all its state discrete, updated by
        one periodic event (``EvalUniquePeriodicDiscreteUpdate``).
    context : Context
        The operating point; input ports in ``input_ports`` must be fixed.
    input_ports, output_ports : list of str
        Port names of ``system``.
    equilibrium_tolerance : float
        Raise ``RuntimeError`` if ``|x[n+1] - x[n]|`` exceeds this at the
        operating point (as Drake's ``Linearize`` does).

    Returns
    -------
    A, B, C, D : ndarray
    """
    groups = _discrete_state_values(context)
    sizes = [g.size for g in groups]
    x0 = np.concatenate(groups) if groups else np.zeros(0)
    u_parts = [system.GetInputPort(p).Eval(context) for p in input_ports]
    u0 = np.concatenate(u_parts) if u_parts else np.zeros(0)
    n, m = x0.size, u0.size
    ad_system = system.ToAutoDiffXd()
    ad_context = ad_system.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    xu = InitializeAutoDiff(np.concatenate([x0, u0])).ravel()
    offset = 0
    ds = ad_context.get_mutable_discrete_state()
    for i, size in enumerate(sizes):
        ds.get_mutable_vector(i).SetFromVector(xu[offset:offset + size])
        offset += size
    offset = n
    for name, part in zip(input_ports, u_parts, strict=True):
        ad_system.GetInputPort(name).FixValue(ad_context, xu[offset:offset + part.size])
        offset += part.size
    upd = ad_system.EvalUniquePeriodicDiscreteUpdate(ad_context)
    x_next = np.concatenate([upd.get_vector(i).CopyToVector() for i in range(len(sizes))])
    x_next_value = ExtractValue(x_next).ravel()
    drift = np.abs(x_next_value - x0).max() if n else 0.0
    if drift > equilibrium_tolerance:
        raise RuntimeError(f"not at an equilibrium: |x[n+1] - x[n]| = {drift:.3g} > "
                           f"{equilibrium_tolerance:g}")
    grad = ExtractGradient(x_next).reshape(n, n + m)
    y = np.concatenate([ad_system.GetOutputPort(p).Eval(ad_context) for p in output_ports])
    grad_y = ExtractGradient(y).reshape(y.size, n + m)
    return grad[:, :n], grad[:, n:], grad_y[:, :n], grad_y[:, n:]


def _state_names(diagram, context) -> list[str]:
    """``<system>.<state>`` for every discrete state, in Context order (a system without
    ``discrete_state_names()``, e.g. a user's controller, gets ``<system>.x<i>``)."""
    names = []
    for system in diagram.GetSystems():
        sub = system.GetMyContextFromRoot(context)
        n = sum(sub.get_discrete_state(i).size() for i in range(sub.num_discrete_state_groups()))
        if n == 0:
            continue
        own = system.discrete_state_names() if hasattr(system, "discrete_state_names") else \
            [f"x{i}" for i in range(n)]
        names += [f"{system.get_name()}.{s}" for s in own]
    return names


def linearize_line_loop(scenario: LineScenario, *, t_lin: float | None = None,
                        equilibrium_tolerance: float = 1e-6,
                        drop_constant_states: bool = True,
                        controller=None) -> LinearisedLoop:
    """Linearise the closed 1-D loop around the steady state it reaches.

    Parameters
    ----------
    scenario : LineScenario
        The loop to linearise (its ``controller.kind``). Its schedules are used up to
        ``t_lin``.
    t_lin : float, optional
        When to linearise, s; default just before the first scheduled step
        (or at the end of the scenario), by when the loop must be at rest.
    equilibrium_tolerance : float
        Largest ``|x[n+1] - x[n]|`` accepted at the operating point.
    drop_constant_states : bool
        Remove states that are held constant with nothing driving them (the
        estimates of a non-adaptive controller): their deviation stays 0, so
        removing them is exact for the forced response, and it removes
        meaningless poles at z = 1 (which would make the DC gain undefined).
    controller : System, optional
        A controller of the user's instead of the scenario's (it must convert to
        AutoDiffXd, i.e. be a ``TemplateSystem``).

    Returns
    -------
    LinearisedLoop
    """
    import control

    scenario.validate()
    if scenario.approach.mode == "guarded":
        # without the supervisor (a pass-through while no limit acts) the controller makes
        # its own approach; the loop is at rest in contact by t_lin all the same
        scenario = copy.deepcopy(scenario)
        scenario.approach.mode = "controller"
    T = scenario.controller.period
    if t_lin is None:
        steps = scenario.environment.step_times()
        t_end = min(steps) if steps else scenario.duration
        t_lin = T * np.floor((t_end - T) / T + 1e-9)
    diagram = MakeLineLoop(scenario, controller, export_surface_offset=True, logging=False,
                           supervisor=False, sensor=False)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    port = diagram.GetInputPort("surface_offset")
    port.FixValue(context, [0.0])
    simulator.AdvanceTo(t_lin)
    A, B, C, D = linearize_discrete(diagram, context, ["surface_offset"], list(_OUTPUTS),
                                    equilibrium_tolerance=equilibrium_tolerance)
    names = np.array(_state_names(diagram, context))
    x0 = np.concatenate(_discrete_state_values(context))
    if drop_constant_states:
        keep = ~_constant_states(A, B)
        A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
        names, x0 = names[keep], x0[keep]
    sys = control.ss(A, B, C, D, T, inputs=["surface_offset"], outputs=list(_OUTPUTS),
                     states=[str(n) for n in names], name=f"line_loop[{scenario.name}]")
    return LinearisedLoop(sys=sys, t_lin=float(t_lin), x0=x0, u0=np.zeros(1))


def _constant_states(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Mask of states held constant: ``x_i[n+1] = x_i[n]``, nothing else drives them."""
    n = A.shape[0]
    mask = np.zeros(n, dtype=bool)
    for i in range(n):
        row = A[i].copy()
        row[i] -= 1.0
        mask[i] = not row.any() and not B[i].any()
    return mask


def loop_poles(lin: LinearisedLoop) -> np.ndarray:
    """Eigenvalues of the linearised ``A``, sorted by decreasing magnitude."""
    poles = np.linalg.eigvals(np.asarray(lin.sys.A))
    return poles[np.argsort(-np.abs(poles))]


def plain_impedance_at_rest(scenario: LineScenario, discretisation: str,
                            k_e: float) -> LineScenario:
    """A copy of ``scenario`` as plain impedance, at rest in contact at its equilibrium.

    Adaptation off, no schedules, environment stiffness ``k_e`` (N/m), the
    fixed reference at the zero-error value and the robot starting there, so
    that the loop is at its equilibrium from t = 0 even near its stability limit.
    """
    s = copy.deepcopy(scenario)
    s.controller.discretisation = discretisation
    s.controller.kind = "fixed"
    s.controller.adaptation.enabled = None
    s.environment.k_e = k_e
    s.environment.k_e_steps = []
    s.environment.x_e_steps = []
    s.controller.x_d = zero_error_reference(s.controller.f_d, k_e, s.environment.x_e)
    s.robot.x0 = s.controller.x_d
    return s


def at_rest_in_contact(scenario: LineScenario, k_e: float | None = None) -> LineScenario:
    """A copy of ``scenario`` at rest in contact at its force equilibrium from t = 0, for
    any ``controller.kind``: no schedules or faults, stiffness ``k_e`` (N/m; default the
    scenario's), the tool at ``x* = x_e + f_d / k_e`` and each law's state at rest there.

    ``fixed``: the reference ``x_d = x*`` (the zero-error one); ``paper-adaptive``: ``x^_e0
    = x* - f_d / k^_e0`` (on its line of equilibria, EQUATIONS.md 3.3); ``rls``: the same,
    taken as identified (trusted) with a covariance below the excitation threshold, so
    that it is frozen: its small-signal loop is then the fixed impedance's around ``x*``;
    ``variable-impedance`` and ``pi-force``: ``x_d = x*`` with their integrators at 0.
    """
    s = copy.deepcopy(scenario)
    k_e = s.environment.k_e if k_e is None else float(k_e)
    s.environment.k_e = k_e
    s.environment.k_e_steps = []
    s.environment.x_e_steps = []
    s.faults = []
    s.approach.mode = "controller"  # in contact from the start: no approach
    c = s.controller
    x_star = zero_error_reference(c.f_d, k_e, s.environment.x_e)
    c.x_d = x_star
    s.robot.x0 = x_star
    c.initialisation = "at_rest"
    c.adaptation.x_e_hat0 = x_star - c.f_d / c.adaptation.k_e_hat0
    if c.resolved_kind == "rls":
        # P0 = diag(1e-2, 1e-4) / force_std^2 * force_std^2: phi' P phi ~ 1e-2 x^2 + 1e-4,
        # below excitation_min: no update; trust ratio 1: the prior is the estimate.
        c.rls.k_e_std = 0.1 * c.rls.force_std
        c.rls.k_x_std = 0.01 * c.rls.force_std
        c.rls.trust_std_ratio = 1.0
    return s


def stability_margin_sweep(scenario: LineScenario, k_e_values) -> dict:
    """Stability margin ``1 - max|z|`` of the loop of ``scenario``'s controller at rest in
    contact (:func:`at_rest_in_contact`), as ``k_e`` varies.

    The printed-Eq. 38 sweep (:func:`printed_eq38_margin_sweep`) generalised to every
    ``controller.kind``. Poles at exactly ``z = 1`` (the paper's estimator's line of
    equilibria, EQUATIONS.md 3.3) are marginal, not unstable: ``margin`` is then 0, and
    ``max_abs_pole_excluding_one`` gives the others.

    Returns
    -------
    dict
        ``k_e`` (N/m), ``max_abs_pole``, ``max_abs_pole_excluding_one``, ``margin``
        (``1 - max|z|``; negative means unstable) as arrays.
    """
    k_e_values = np.asarray(k_e_values, dtype=float)
    max_abs, others = [], []
    for k_e in k_e_values:
        lin = linearize_line_loop(at_rest_in_contact(scenario, float(k_e)), t_lin=0.0)
        z = loop_poles(lin)
        a = np.abs(z)
        max_abs.append(a.max())
        rest = a[np.abs(z - 1.0) > 1e-9]
        others.append(rest.max() if rest.size else 0.0)
    max_abs = np.asarray(max_abs)
    return {"k_e": k_e_values, "max_abs_pole": max_abs,
            "max_abs_pole_excluding_one": np.asarray(others), "margin": 1.0 - max_abs}


def stable_k_e_range(scenario: LineScenario, *, k_e_low: float = 1.0e2,
                     k_e_high: float = 1.0e9, points: int = 29, rtol: float = 1e-3
                     ) -> tuple[float | None, float | None]:
    """The range of environment stiffness over which the linearised loop at rest in contact
    is stable (no pole outside the unit circle; a pole at exactly 1 is marginal).

    A log-spaced scan of ``[k_e_low, k_e_high]`` (``points``), then bisection to ``rtol``
    at the first change on each side of the scenario's own ``k_e``. Returns ``(k_min,
    k_max)`` in N/m: ``None`` where the loop is stable to the end of the scan (the bound
    is beyond it). Raises ``ValueError`` if the loop is unstable at the scenario's own
    stiffness.
    """
    k_0 = scenario.environment.k_e

    def stable(k):
        z = loop_poles(linearize_line_loop(at_rest_in_contact(scenario, k), t_lin=0.0))
        return bool(np.all(np.abs(z) <= 1.0 + 1e-9))

    if not stable(k_0):
        raise ValueError(f"the loop is unstable at its own k_e = {k_0:g} N/m")
    grid = np.geomspace(k_e_low, k_e_high, points)

    def edge(ks):
        last = k_0
        for k in ks:
            if not stable(k):
                lo, hi = last, k  # stable at lo, not at hi
                while abs(hi - lo) > rtol * min(lo, hi):
                    mid = np.sqrt(lo * hi)
                    lo, hi = (mid, hi) if stable(mid) else (lo, mid)
                return float(lo)
            last = k
        return None

    return edge(grid[grid < k_0][::-1]), edge(grid[grid > k_0])


def printed_eq38_margin_sweep(scenario: LineScenario, k_e_values, *,
                              discretisation: str = "printed") -> dict:
    """Stability margin ``1 - max|z|`` of the plain-impedance loop as ``k_e`` grows.

    Parameters
    ----------
    scenario : LineScenario
        Supplies the controller, robot loop and ``x_e``; adaptation is switched
        off and ``k_e`` replaced by each value.
    k_e_values : array_like
        Environment stiffnesses, N/m.
    discretisation : {"printed", "corrected"}
        Which discrete impedance to analyse.

    Returns
    -------
    dict
        ``k_e`` (N/m), ``max_abs_pole``, ``margin`` (``1 - max|z|``; negative
        means unstable) as arrays.
    """
    k_e_values = np.asarray(k_e_values, dtype=float)
    max_abs = []
    for k_e in k_e_values:
        s = plain_impedance_at_rest(scenario, discretisation, float(k_e))
        # At the equilibrium from the first sample on, so linearise at t = 0.
        lin = linearize_line_loop(s, t_lin=0.0)
        max_abs.append(np.abs(loop_poles(lin)).max())
    max_abs = np.asarray(max_abs)
    return {"k_e": k_e_values, "max_abs_pole": max_abs, "margin": 1.0 - max_abs}


def linear_step_settling_time(lin: LinearisedLoop, step_m: float, f_d: float,
                              band: float = 0.02, duration: float = 2.0) -> float | None:
    """Settling time of the linearised force after a surface step of ``step_m`` (m).

    The linear response ``f = f_d + y(t)`` is compared with the same band as
    the simulation metric (``band * f_d``) so the two can be compared directly.
    """
    import control

    T = lin.sys.dt
    n = int(round(duration / T)) + 1
    t = np.arange(n) * T
    resp = control.forced_response(lin.sys, T=t, U=np.full((1, n), step_m))
    force = f_d + np.asarray(resp.outputs)[0]
    return settling_time(t, force, f_d, band, 0.0)
