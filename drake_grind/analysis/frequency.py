"""Frequency response of the force loops: surface offset to force, the loop gain and its
margins, the milling-mark frequency, and the PI force controller's tuning.

The loops are linearised with Drake (:mod:`drake_grind.analysis.linear`), so every
``controller.kind`` (and any ``TemplateSystem`` controller of the user's) is analysed the
same way. A surface that moves by ``d`` along the normal (the environment's
``surface_offset``) changes the force by ``-k_e d`` at once; the loop then works against
it. ``|F / D|(omega)`` (N/m) is how much of a surface ripple of frequency ``omega``
reaches the force: ``k_e`` where the loop does not react, 0 at DC for a law with zero
steady-state error. Milling marks of pitch ``W`` passed at the feed speed ``v`` are such
a ripple at ``omega_m = 2 pi v / W`` (:func:`mark_frequency`).
"""

from __future__ import annotations

import math

import numpy as np

from drake_grind.analysis.linear import LinearisedLoop, at_rest_in_contact, linearize_discrete
from drake_grind.config import LineScenario, PiForceConfig
from drake_grind.line.loop import MakeLineLoop
from drake_grind.models.force_control import pi_gains_for_crossover
from drake_grind.systems.force_controller import OPEN_PREFIX, MakeForceController

__all__ = ["mark_frequency", "mark_fundamental", "band_amplitude", "offset_to_force",
           "offset_to_force_response", "plant_response", "controller_frequency_response",
           "loop_gain_response", "loop_margins", "tune_pi_force"]


def mark_frequency(feed_speed: float, mark_pitch: float) -> float:
    """The angular frequency at which the wheel passes milling marks, rad/s.

    Parameters
    ----------
    feed_speed : float
        Speed of the tool across the marks, m/s.
    mark_pitch : float
        Pitch of the marks (the mill's step-over), m.

    Examples
    --------
    >>> round(mark_frequency(0.09, 0.002), 1)   # the blade job: 90 mm/s over 2 mm marks
    282.7
    """
    if not (feed_speed > 0.0 and mark_pitch > 0.0):
        raise ValueError(f"feed_speed ({feed_speed!r} m/s) and mark_pitch ({mark_pitch!r} m) "
                         "must be > 0")
    return 2.0 * math.pi * feed_speed / mark_pitch


def mark_fundamental(height: float, pitch: float, samples: int = 4096) -> float:
    """Amplitude of the fundamental (the first Fourier harmonic) of the milling marks'
    profile (:class:`~drake_grind.models.removal_map.MillingMarks`: circular grooves of
    cusp height ``height`` and pitch ``pitch``, m), m: what a contact that follows the
    profile sees at the mark frequency. About ``4 H / pi^2`` (the arcs are nearly
    parabolic), 0.405 of the cusp height.

    Examples
    --------
    >>> round(mark_fundamental(50e-6, 2e-3) * 1e6, 2)   # um, for the job's 50 um marks
    20.25
    """
    from drake_grind.models.removal_map import MillingMarks

    marks = MillingMarks(H=height, W=pitch)
    u = np.arange(samples) * pitch / samples
    h = np.asarray(marks.profile(u), dtype=float)
    return float(2.0 * np.abs(np.fft.rfft(h)[1]) / samples)


def band_amplitude(t, signal, omega_low: float, omega_high: float) -> float:
    """Amplitude (``sqrt(2)`` times the RMS) of the part of ``signal`` between
    ``omega_low`` and ``omega_high`` (rad/s), by FFT of the uniformly sampled ``signal``
    (its mean removed) over the times ``t`` (s).

    Examples
    --------
    >>> t = np.arange(0.0, 2.0, 1e-3)
    >>> w = 2 * np.pi * 45.0   # 90 whole periods in the 2 s
    >>> f = 16.0 + 0.3 * np.sin(w * t) + 0.5 * np.sin(2 * np.pi * 2.0 * t)
    >>> round(band_amplitude(t, f, 250.0, 320.0), 6)
    0.3
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.size < 4 or t.size != x.size:
        raise ValueError(f"band_amplitude needs matching t and signal of 4 or more samples, "
                         f"got {t.size} and {x.size}")
    dt = float(np.mean(np.diff(t)))
    X = np.fft.rfft(x - x.mean())
    w = 2.0 * np.pi * np.fft.rfftfreq(x.size, dt)
    band = np.fft.irfft(np.where((w >= omega_low) & (w <= omega_high), X, 0.0), n=x.size)
    return float(np.sqrt(2.0) * band.std())


def offset_to_force(lin: LinearisedLoop):
    """The SISO ``surface_offset -> force`` part of a linearised loop (N/m)."""
    return lin.sys[0, 0]


def offset_to_force_response(lin: LinearisedLoop, omega) -> tuple[np.ndarray, np.ndarray]:
    """``(|F / D|, arg F / D)`` at the angular frequencies ``omega`` (rad/s, below the
    Nyquist frequency ``pi / T``): magnitude in N/m, phase in degrees."""
    import control

    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    resp = control.frequency_response(offset_to_force(lin), omega)
    h = np.asarray(resp.complex).reshape(-1)
    return np.abs(h), np.degrees(np.angle(h))


def _plant_system(scenario: LineScenario, k_e: float | None):
    """The linearised plant, command -> measured force, as a discrete python-control
    system (without the controller's sample of delay)."""
    import control

    s = at_rest_in_contact(scenario, k_e)
    diagram = MakeLineLoop(s, open_loop=True, logging=False, supervisor=False, sensor=False)
    context = diagram.CreateDefaultContext()
    u = OPEN_PREFIX + "position_command"
    diagram.GetInputPort(u).FixValue(context, [s.robot.x0])
    A, B, C, D = linearize_discrete(diagram, context, [u], [OPEN_PREFIX + "force_measured"])
    T = s.controller.period
    return control.ss(A, B, C, D, T) if A.size else control.ss([], [], [], D, T)


def _controller_system(scenario: LineScenario, k_e: float | None, controller):
    """The linearised controller, measured force -> command, as a discrete python-control
    system (its sample of delay included: its command is its state)."""
    import control

    s = at_rest_in_contact(scenario, k_e)
    ctrl = controller if controller is not None else MakeForceController(s.controller,
                                                                        s.robot.x0)
    context = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("force_measured").FixValue(context, [s.controller.f_d])
    ctrl.GetInputPort("position_measured").FixValue(context, [s.robot.x0])
    # Every input is linearised (the AutoDiff copy keeps no fixed values); the force's
    # column is the response.
    A, B, C, D = linearize_discrete(ctrl, context, ["force_measured", "position_measured"],
                                    ["position_command"])
    return control.ss(A, B[:, :1], C, D[:, :1], s.controller.period)


def _response(system, omega) -> np.ndarray:
    import control

    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    return np.asarray(control.frequency_response(system, omega).complex).reshape(-1)


def plant_response(scenario: LineScenario, omega, *, k_e: float | None = None) -> np.ndarray:
    """Response of the 1-D plant from the controller's position command to the force it
    measures (N/m), at ``omega`` (rad/s), including the one sample a sampled controller
    adds (its command is its state).

    The open loop (``MakeLineLoop(open_loop=True)``, the ideal sensor, no supervisor) is
    linearised with Drake at rest in contact at ``x* = x_e + f_d / k_e`` (``k_e`` default
    the scenario's; :func:`~drake_grind.analysis.linear.at_rest_in_contact`): the robot's
    position loop and the environment spring.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    T = scenario.controller.period
    return _response(_plant_system(scenario, k_e), omega) * np.exp(-1j * omega * T)


def controller_frequency_response(scenario: LineScenario, omega, *, k_e: float | None = None,
                                  controller=None) -> np.ndarray:
    """Response of the controller from its measured force to its command (m/N), without
    its sample of delay (see :func:`plant_response`), linearised at rest in contact.

    ``controller`` defaults to the scenario's own (``controller.kind``); a user's must
    convert to AutoDiffXd.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    T = scenario.controller.period
    return _response(_controller_system(scenario, k_e, controller), omega) * \
        np.exp(1j * omega * T)


def loop_gain_response(scenario: LineScenario, omega, *, k_e: float | None = None,
                       controller=None) -> np.ndarray:
    """The loop gain ``L = -C P`` (controller times plant, the sign of the negative
    feedback taken out) at ``omega`` (rad/s): the loop is stable with margin where
    ``1 + L`` stays away from 0."""
    C = _controller_system(scenario, k_e, controller)
    P = _plant_system(scenario, k_e)
    return -_response(C, omega) * _response(P, omega)


def loop_margins(scenario: LineScenario, *, k_e: float | None = None, controller=None,
                 points: int = 4000) -> dict:
    """Gain crossover and phase margin of the loop gain (:func:`loop_gain_response`),
    found on a log grid from 0.1 rad/s to the Nyquist frequency and refined by bisection.

    Returns ``{"crossover_rad_per_s", "crossover_hz", "phase_margin_deg"}`` (None when
    ``|L|`` never crosses 1).
    """
    C = _controller_system(scenario, k_e, controller)
    P = _plant_system(scenario, k_e)

    def L(w):
        return -_response(C, w) * _response(P, w)

    T = scenario.controller.period
    omega = np.geomspace(0.1, 0.999 * math.pi / T, points)
    above = np.abs(L(omega)) >= 1.0
    cross = np.flatnonzero(above[:-1] & ~above[1:])
    if not cross.size:
        return {"crossover_rad_per_s": None, "crossover_hz": None, "phase_margin_deg": None}
    lo, hi = omega[cross[0]], omega[cross[0] + 1]
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if abs(L([mid])[0]) >= 1.0:
            lo = mid
        else:
            hi = mid
    w = math.sqrt(lo * hi)
    pm = 180.0 + math.degrees(np.angle(L([w])[0]))
    pm = (pm + 180.0) % 360.0 - 180.0
    return {"crossover_rad_per_s": w, "crossover_hz": w / (2 * math.pi),
            "phase_margin_deg": pm}


def tune_pi_force(scenario: LineScenario, *, bandwidth_hz: float = 5.0,
                  phase_margin_deg: float = 60.0, lowpass_hz: float = 5.0,
                  k_e: float | None = None) -> PiForceConfig:
    """The PI force gains for a crossover ``bandwidth_hz`` with ``phase_margin_deg``, from
    the linearised 1-D plant of ``scenario`` at its ``k_e`` (:func:`plant_response`).

    Closed form (:func:`drake_grind.models.force_control.pi_gains_for_crossover`); the
    force error is filtered at ``lowpass_hz``. The shipped ``controller.pi_force`` is
    this for the paper's Section 3.4 loop (``position-step``: k_e = 15000 N/m, ideal robot,
    1 ms) with the defaults: 5 Hz, 60 deg, 5 Hz.

    Examples
    --------
    >>> from drake_grind.scenarios import load_scenario
    >>> g = tune_pi_force(load_scenario("position-step"))
    >>> f"{g.k_p:.4g} m/N, {g.k_i:.4g} m/(N s)"
    '2.441e-05 m/N, 0.002849 m/(N s)'
    """
    w = 2.0 * math.pi * bandwidth_hz
    p = plant_response(scenario, [w], k_e=k_e)[0]
    k_p, k_i = pi_gains_for_crossover(p, w, phase_margin_deg, scenario.controller.period,
                                      lowpass_hz)
    return PiForceConfig(k_p=k_p, k_i=k_i, lowpass_hz=lowpass_hz)
