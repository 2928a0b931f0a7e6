"""Plain-Python reference of the 1-D loop of :func:`drake_grind.line.loop.MakeLineLoop`.

:func:`simulate_line_reference` runs the same discrete law with the same timing
as the Drake diagram, step by step with Python floats and without Drake, so
that it serves both as a test oracle for the diagram (it agrees with
:func:`drake_grind.line.simulation.simulate_line` to the last bit in the shipped
scenarios) and as a fast path for parameter sweeps.

Timing (that of the diagram under Drake's ``Simulator``): every discrete update
happens at ``t_k = k T`` (``T`` the controller period; ``k T`` is evaluated in
floating point exactly as Drake computes periodic event times) for every
``k >= 0`` with ``t_k <= duration``; the sample logged at ``t_k`` holds the
values BEFORE the updates at ``t_k``. At step ``k``:

1. the robot model gives ``x(k)`` and ``v(k)`` from its state;
2. the environment gives ``f(k) = k_e(t_k) max(x(k) - x_e(t_k), 0)`` (plus
   ``b_e v(k)`` while in contact, clipped at 0);
3. the controller updates its estimates, its offset ``x_p(k)`` and its command
   ``x_c(k) = x^_d(k) + x_p(k)``, which the robot sees from step ``k + 1``.

Sign convention (EQUATIONS.md): ``x`` along the contact normal, positive INTO
the workpiece; ``e = f_d - f``. All quantities are SI (m, N, s, N/m).
"""

from __future__ import annotations

import math

import numpy as np

from drake_grind.config import LineScenario
from drake_grind.models.discretise import second_order_zoh
from drake_grind.models.impedance import discrete_coefficients, printed_eq38_coefficients
from drake_grind.running import END_TIME_SLACK

__all__ = ["simulate_line_reference", "sample_count", "reference_state", "linearise_reference",
           "STATE_NAMES"]


def sample_count(duration: float, period: float) -> int:
    """Number of logged samples, ``#{k >= 0 : k * period <= duration + slack}``.

    The simulation runs to ``duration + END_TIME_SLACK * period``, so that the
    event at ``N * period`` is reached even when the product rounds to just
    above ``duration`` in floating point; this is ``round(duration / period) + 1``.

    Parameters
    ----------
    duration : float
        Simulated time, s.
    period : float
        Controller sample time, s.
    """
    t_final = duration + END_TIME_SLACK * period
    n = int(round(duration / period))
    while n > 0 and n * period > t_final:
        n -= 1
    while (n + 1) * period <= t_final:
        n += 1
    return n + 1


def _schedule(steps) -> list[tuple[float, float]]:
    """``(time, value)`` pairs of a piecewise-constant schedule, in config order."""
    return [(float(s.time), float(s.value)) for s in steps]


def _impedance_law(cfg, who: str) -> tuple[float, float, float, bool]:
    """``(a1, a2, b0, adaptive)`` of the law ``cfg`` runs: the impedance coefficients of its
    discretisation, and whether it adapts (``paper-adaptive``) or not (``fixed``); the
    other kinds are refused, naming ``who`` (Drake's diagram models every kind)."""
    if cfg.resolved_kind not in ("fixed", "paper-adaptive"):
        raise ValueError(f"{who} models the paper's two laws only (controller.kind 'fixed' "
                         f"or 'paper-adaptive'), got {cfg.resolved_kind!r}; "
                         "drake_grind.line.simulation and drake_grind.analysis.linear model "
                         "every kind")
    imp = cfg.impedance
    if cfg.discretisation == "corrected":
        c = discrete_coefficients(imp.m_d, imp.b_d, imp.k_d, float(cfg.period))
    else:
        c = printed_eq38_coefficients(imp.m_d, imp.b_d, imp.k_d)
    return float(c.a1), float(c.a2), float(c.b0), cfg.resolved_kind == "paper-adaptive"


def simulate_line_reference(scenario: LineScenario) -> dict[str, np.ndarray]:
    """Run a 1-D scenario with a plain-Python loop identical to the Drake diagram.

    Parameters
    ----------
    scenario : LineScenario
        The scenario (validated here). Robot models ``ideal``, ``delay`` and
        ``second_order`` are supported; the surface offset input of the
        diagram is taken as 0 (as in :func:`drake_grind.line.simulation.simulate_line`).

    Returns
    -------
    dict of str to ndarray
        One value per sample ``t_k = k T`` (see the module docstring), each the
        value before the updates at ``t_k``:

        * ``t``: sample times, s;
        * ``force``: contact force the controller measures, N;
        * ``position``: tool position along the normal, m;
        * ``command``: position command the robot receives, m;
        * ``reference``: reference ``x^_d`` (``controller.x_d`` without adaptation), m;
        * ``k_e_hat``, ``x_e_hat``: estimates, N/m and m;
        * ``k_e``, ``x_e``: true environment stiffness (N/m) and position (m).

    Raises
    ------
    ValueError
        If the scenario is invalid, or if the force or position measured at a
        step is not finite (the Drake controller raises the same error; there
        ``simulate_line`` stops and returns the samples logged so far).

    Examples
    --------
    >>> from drake_grind.scenarios import load_scenario
    >>> out = simulate_line_reference(load_scenario("position-step", ["duration=1.0"]))
    >>> out["force"].shape
    (1001,)
    >>> bool(abs(out["force"][-1] - 5.0) < 1e-6)
    True
    """
    scenario.validate()
    if scenario.approach.mode != "controller" or scenario.faults or not scenario.sensor.ideal:
        raise ValueError(
            "the plain-Python reference models the paper's loop only: approach.mode "
            "'controller', an ideal sensor and no faults (it equals the Drake diagram while "
            "the safety supervisor does not intervene)")
    cfg = scenario.controller
    env = scenario.environment
    robot = scenario.robot
    T = float(cfg.period)
    n = sample_count(scenario.duration, T)

    # Controller constants.
    a1, a2, b0, adaptive = _impedance_law(cfg, "the plain-Python reference")
    ad = cfg.adaptation
    f_d = float(cfg.f_d)
    x_d_fixed = float(cfg.x_d)
    r1, r2 = float(ad.r1), float(ad.r2)
    k_e_min = float(ad.k_e_min)
    threshold = float(ad.contact_force_threshold)
    gate = bool(ad.gate_on_contact)
    neg_r1 = -r1

    # Controller state [x_p(k-1), x_p(k-2), k^_e, x^_e].
    k_hat = float(ad.k_e_hat0)
    x_hat = float(ad.x_e_hat0)
    x0 = float(robot.x0)
    x_ref = (x_hat + f_d / k_hat) if adaptive else x_d_fixed
    x_p1 = (x0 - x_ref) if cfg.initialisation == "at_rest" else f_d / cfg.impedance.k_d
    x_p1 = float(x_p1)
    x_p2 = x_p1
    command = x_ref + x_p1  # the command output before the first update

    # Environment schedules.
    k_e0, x_e0, b_e = float(env.k_e), float(env.x_e), float(env.b_e)
    k_steps = _schedule(env.k_e_steps)
    x_steps = _schedule(env.x_e_steps)
    damped = b_e > 0.0

    # Robot model. "ideal" and "delay" share one history of held commands:
    # hist[k + 1] is the position at step k and hist[k] the one before it.
    model = robot.model
    if model in ("ideal", "delay"):
        delay = 0 if model == "ideal" else int(robot.delay_samples)
        hist = [x0] * (delay + 1) + [command]
        second = False
    elif model == "second_order":
        Ad, Bd = second_order_zoh(robot.bandwidth_hz, robot.damping_ratio, T)
        ad00, ad01, ad10, ad11 = (float(Ad[0, 0]), float(Ad[0, 1]),
                                  float(Ad[1, 0]), float(Ad[1, 1]))
        bd0, bd1 = float(Bd[0]), float(Bd[1])
        xs, vs = x0, 0.0
        second = True
    else:  # pragma: no cover - validate() rejects it
        raise NotImplementedError(f"robot.model '{model}' is not implemented")

    t_log = [0.0] * n
    f_log = [0.0] * n
    x_log = [0.0] * n
    c_log = [0.0] * n
    ref_log = [0.0] * n
    k_log = [0.0] * n
    xe_log = [0.0] * n
    ke_true = [0.0] * n
    xe_true = [0.0] * n
    isfinite = math.isfinite

    for k in range(n):
        t = k * T
        # Robot: position and velocity from the state before the update.
        if second:
            x = xs
            v = vs
        else:
            x = hist[k + 1]
            v = (x - hist[k]) / T
        # Environment (no state; schedules applied for t >= step time).
        k_e = k_e0
        for ts, val in k_steps:
            if t >= ts:
                k_e = val
        x_e = x_e0
        for ts, val in x_steps:
            if t >= ts:
                x_e = val
        d = x - x_e
        if d > 0.0:
            f = k_e * d
            if damped:
                f = f + b_e * v
            if not f >= 0.0:
                f = 0.0
        else:
            f = 0.0 * d + 0.0  # as Drake: 0.0, or NaN if d is not finite
        # Log the values before the update.
        t_log[k] = t
        f_log[k] = f
        x_log[k] = x
        c_log[k] = command
        ref_log[k] = x_ref
        k_log[k] = k_hat
        xe_log[k] = x_hat
        ke_true[k] = k_e
        xe_true[k] = x_e
        if not (isfinite(f) and isfinite(x)):
            name, value = ("force_measured", f) if not isfinite(f) else ("position_measured", x)
            raise ValueError(f"input '{name}' is {value} at t = {t:.6f} s; "
                             "a measurement must be finite")
        # Robot update with the command held over [t_{k-1}, t_k) (simultaneous
        # with the controller's update, so it sees the old command).
        if second:
            xs, vs = (ad00 * xs + ad01 * vs + bd0 * command,
                      ad10 * xs + ad11 * vs + bd1 * command)
        # Controller update.
        if adaptive:
            err = k_hat * (x - x_hat) - f
            dk = neg_r1 * x * err
            dx = err * (r1 * x * x_hat + r2) / k_hat
            k_new = k_hat + T * dk
            if not k_new >= k_e_min:
                k_new = k_e_min
            x_new = x_hat + T * dx
            if not gate or f > threshold:
                k_hat, x_hat = k_new, x_new
            x_ref = x_hat + f_d / k_hat
        x_p = a1 * x_p1 + a2 * x_p2 + b0 * (f_d - f)
        x_p2 = x_p1
        x_p1 = x_p
        command = x_ref + x_p
        if not second:
            hist.append(command)

    return {
        "t": np.array(t_log),
        "force": np.array(f_log),
        "position": np.array(x_log),
        "command": np.array(c_log),
        "reference": np.array(ref_log),
        "k_e_hat": np.array(k_log),
        "x_e_hat": np.array(xe_log),
        "k_e": np.array(ke_true),
        "x_e": np.array(xe_true),
    }


#: State of the loop in the order of the Drake diagram's discrete state (controller,
#: then the ideal robot), as :func:`drake_grind.analysis.linear.linearize_line_loop`
#: names it.
STATE_NAMES = ("controller.x_p1", "controller.x_p2", "controller.k_e_hat",
               "controller.x_e_hat", "robot.x_c_prev")


def reference_state(out: dict[str, np.ndarray], k: int) -> np.ndarray:
    """The loop's state at sample ``k`` of a :func:`simulate_line_reference` run.

    ``[x_p(k-1), x_p(k-2), k^_e, x^_e, x(k-1)]`` (m, m, N/m, m, m), read back from the
    logged signals: the command at ``k`` is ``x^_d + x_p(k-1)`` and the ideal robot's
    position at ``k - 1`` is the command it held then. Needs ``k >= 1``.
    """
    if not 1 <= k < out["t"].size:
        raise ValueError(f"sample {k} is not in 1 .. {out['t'].size - 1}")
    x_p1 = out["command"][k] - out["reference"][k]
    x_p2 = out["command"][k - 1] - out["reference"][k - 1]
    return np.array([x_p1, x_p2, out["k_e_hat"][k], out["x_e_hat"][k],
                     out["position"][k - 1]])


def linearise_reference(scenario: LineScenario, state, *, t: float = 0.0):
    """The loop's update linearised around ``state``, in plain Python (no Drake).

    The same law as :func:`simulate_line_reference` (ideal robot: the position is the
    controller's command, ``robot.x_c_prev`` the previous one, used for the contact
    damping), differentiated by complex steps (exact to rounding: the update is only
    sums, products and quotients; the branches, contact, gate and projection floor,
    are taken at ``state``). Input: the surface offset (m, added to ``x_e``); outputs:
    the contact force (N) and the position (m), as
    :func:`drake_grind.analysis.linear.linearize_line_loop` returns them through Drake.

    Parameters
    ----------
    scenario : LineScenario
        Controller and environment (its schedules evaluated at ``t``); the robot model
        must be ``ideal``.
    state : array_like (5,)
        :data:`STATE_NAMES`, SI (e.g. :func:`reference_state`).
    t : float
        Time at which the environment's schedules are read, s.

    Returns
    -------
    A, B, C, D : ndarray
        ``x[n+1] = A x[n] + B u[n]``, ``y[n] = C x[n] + D u[n]`` in deviations. Without
        adaptation the constant estimates are left out (as ``linearize_line_loop``
        does), so the state is ``x_p1, x_p2, x_c_prev``.
    names : list of str
        The states kept.

    Examples
    --------
    >>> from drake_grind.scenarios import load_scenario
    >>> s = load_scenario("position-step")
    >>> out = simulate_line_reference(s)
    >>> A, B, C, D, names = linearise_reference(s, reference_state(out, 2499), t=2.499)
    >>> z = np.linalg.eigvals(A)
    >>> [round(float(v), 4) for v in sorted(np.abs(z))]
    [0.0, 0.9245, 0.9245, 0.9822, 1.0]
    """
    if scenario.robot.model != "ideal":
        raise ValueError(f"linearise_reference models the ideal robot loop, not robot.model "
                         f"'{scenario.robot.model}' (drake_grind.analysis.linear does any)")
    cfg, env = scenario.controller, scenario.environment
    T = float(cfg.period)
    a1, a2, b0, adaptive = _impedance_law(cfg, "linearise_reference")
    ad = cfg.adaptation
    f_d, x_d = float(cfg.f_d), float(cfg.x_d)
    r1, r2, k_e_min = float(ad.r1), float(ad.r2), float(ad.k_e_min)
    threshold, gate = float(ad.contact_force_threshold), bool(ad.gate_on_contact)
    k_e, x_e = float(env.k_e), float(env.x_e)
    for ts, val in _schedule(env.k_e_steps):
        if t >= ts:
            k_e = val
    for ts, val in _schedule(env.x_e_steps):
        if t >= ts:
            x_e = val
    b_e = float(env.b_e)

    def update(s, u):
        p1, p2, k_hat, x_hat, x_prev = s
        x = (x_hat + f_d / k_hat if adaptive else x_d) + p1
        d = x - (x_e + u)
        f = k_e * d + (b_e * (x - x_prev) / T if b_e > 0.0 else 0.0)
        if not (d.real > 0.0 and f.real >= 0.0):
            f = 0.0 * d
        y = [f, x]
        if adaptive:
            err = k_hat * (x - x_hat) - f
            k_new = k_hat + T * (-r1 * x * err)
            if not k_new.real >= k_e_min:
                k_new = k_e_min + 0.0 * k_new
            x_new = x_hat + T * err * (r1 * x * x_hat + r2) / k_hat
            if not gate or f.real > threshold:
                k_hat, x_hat = k_new, x_new
        p = a1 * p1 + a2 * p2 + b0 * (f_d - f)
        return [p, p1, k_hat, x_hat, x], y

    s0 = np.asarray(state, dtype=float)
    if s0.shape != (5,):
        raise ValueError(f"state must hold the 5 values {STATE_NAMES}, got shape {s0.shape}")
    h = 1e-30  # a complex step: no cancellation, so it can be far below rounding
    jac_x, jac_y = np.zeros((5, 6)), np.zeros((2, 6))
    for j in range(6):
        z = [complex(v) for v in s0] + [0j]
        z[j] += 1j * h
        nxt, y = update(z[:5], z[5])
        jac_x[:, j] = [complex(v).imag / h for v in nxt]
        jac_y[:, j] = [complex(v).imag / h for v in y]
    keep = [0, 1, 2, 3, 4] if adaptive else [0, 1, 4]
    A = jac_x[np.ix_(keep, keep)]
    B = jac_x[keep, 5:6]
    C = jac_y[:, keep]
    D = jac_y[:, 5:6]
    return A, B, C, D, [STATE_NAMES[i] for i in keep]
