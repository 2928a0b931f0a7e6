"""The safety supervisor: force monitoring, contact state and sensor health between the
sensor, the force controller and the robot, as commercial force control does it."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_grind.config import ApproachConfig, SafetyConfig
from drake_grind.models.force_rate import rate_threshold, rate_weights

__all__ = ["SafetySupervisor", "Mode", "Event", "EVENT_MESSAGES", "STOP_EVENTS",
           "describe_event", "SATURATED_CHANNELS", "RATE_MODES", "RATE_SUSTAINED"]


class Mode:
    """The supervisor's modes (the first entry of its ``status`` output)."""

    APPROACH = 0  # guarded approach: the supervisor moves the tool towards the surface
    FORCE = 1  # the force controller drives the tool
    REAPPROACH = 2  # contact lost: back towards the surface at the approach speed
    HOLD = 3  # sensor not to be trusted: the tool stays where it is
    RETRACT = 4  # the program has ended: back off along the normal
    STOPPING = 5  # a stop: retracting
    STOPPED = 6  # a stop: retracted, the run ends
    DONE = 7  # the program's retract is complete, the run ends
    TOUCHDOWN = 8  # contact confirmed: the supervisor presses on slowly up to the hand-over

    NAMES = ("approach", "force", "reapproach", "hold", "retract", "stopping", "stopped",
             "done", "touchdown")


class Event:
    """Codes of the events the supervisor logs (``status[2]``; the value is ``status[3]``)."""

    CONTACT = 1
    FORCE_LIMIT = 2
    CONTACT_LOST = 3
    SPIKE_REJECTED = 4
    SENSOR_INVALID = 5
    SENSOR_STALE = 6
    SENSOR_LOST = 7
    SATURATED = 8
    COMMAND_NONFINITE = 9
    COMMAND_STEP = 10
    COMMAND_OFFSET = 11
    NO_CONTACT = 12
    SENSOR_BACK = 13
    PROGRAM_END = 14
    RETRACTED = 15
    JUMP_ACCEPTED = 16
    FALSE_CONTACT = 17
    HANDOVER = 18
    SENSOR_STUCK = 19
    IMPLAUSIBLE = 20
    SENSOR_ZERO = 21
    SENSOR_ZERO_STUCK = 22
    FORCE_RATE = 23


#: Message of each event; ``{v}`` is the event's value (SI).
EVENT_MESSAGES = {
    Event.CONTACT: "contact (measured {v:.3g} N)",
    Event.FORCE_LIMIT: "force limit exceeded: measured {v:.4g} N",
    Event.CONTACT_LOST: "contact lost (measured {v:.3g} N): re-approach",
    Event.SPIKE_REJECTED: "sensor spike rejected (jump of {v:.3g} N in one sample)",
    Event.SENSOR_INVALID: "non-finite sensor reading: hold",
    Event.SENSOR_STALE: "stale sensor (no new sample for {v:.0f} periods): hold",
    Event.SENSOR_LOST: "sensor lost (not valid for {v:.3g} s)",
    Event.SATURATED: "sensor saturated ({channel} out of range)",
    Event.COMMAND_NONFINITE: "non-finite position command",
    Event.COMMAND_STEP: "position command jumped {v:.3g} m in one period",
    Event.COMMAND_OFFSET: "position command {v:.3g} m away from the tool",
    Event.NO_CONTACT: "no contact within {v:.3g} m of approach",
    Event.SENSOR_BACK: "sensor valid again: force control resumes",
    Event.PROGRAM_END: "program end: retract",
    Event.RETRACTED: "retracted",
    Event.JUMP_ACCEPTED: "reading jump persisted {v:.0f} samples: taken as real",
    Event.FALSE_CONTACT: "contact not confirmed (measured {v:.3g} N): approach goes on",
    Event.HANDOVER: "touch-down at {v:.3g} N: force control",
    Event.SENSOR_STUCK: "sensor stuck: reads {v:.4g} N, unchanged while new samples "
                        "arrive",
    Event.IMPLAUSIBLE: "sensor reading implausible: {v:.4g} N, far above what the tool's "
                       "position implies (a stuck or dead sensor, or the part moved or "
                       "stiffened)",
    Event.SENSOR_ZERO: "sensor reads an exact zero (a loaded sensor cannot): hold",
    Event.SENSOR_ZERO_STUCK: "sensor stuck (reads zero for {v:.3g} s)",
    Event.FORCE_RATE: "force rising faster than the controller can follow: {v:.0f} N/s",
}

#: Events that stop the run (retract, then end with ``stopped: <reason>``).
STOP_EVENTS = frozenset({Event.FORCE_LIMIT, Event.SENSOR_LOST, Event.SATURATED,
                         Event.COMMAND_NONFINITE, Event.COMMAND_STEP, Event.COMMAND_OFFSET,
                         Event.NO_CONTACT, Event.SENSOR_STUCK, Event.IMPLAUSIBLE,
                         Event.SENSOR_ZERO_STUCK, Event.FORCE_RATE})


#: The channel a sensor's ``saturated`` output names while clipped: the 6-axis F/T sensor's
#: ``[F; tau]`` (1 to 6) and the 1-D sensor's normal force (7).
SATURATED_CHANNELS = {1: "F_x", 2: "F_y", 3: "F_z", 4: "tau_x", 5: "tau_y", 6: "tau_z",
                      7: "the normal force"}


def describe_event(code: int, value: float) -> str:
    """The message of an event code with its value."""
    try:
        channel = SATURATED_CHANNELS.get(int(value), "a channel") if math.isfinite(value) \
            else "a channel"
        return EVENT_MESSAGES[int(code)].format(v=value, channel=channel)
    except KeyError:
        return f"event {int(code)} ({value})"


# Indices of the main state group.
(_MODE, _XCMD, _FGOOD, _FPREV, _REJECT, _INVALID, _STALE, _LOW, _EVENTS, _CODE, _VALUE,
 _STOP, _CONTACT, _SEQ, _TRAVEL, _TARGET, _EXPECT, _XCPREV, _STOPVALUE, _FRAW,
 _XMEAS, _CONFIRM, _XSURF, _KEST, _XC1, _FC1, _GLITCH, _BACK, _RCOUNT, _VRET) = range(30)
#: The last ``force_rate_window`` accepted forces follow the named entries.
_RBUF = 30
#: The rise rate is sustained (not braked by the controller) while its newer half's slope
#: is at least this share of its older half's.
RATE_SUSTAINED = 0.8
#: Modes whose force the rise-rate check watches.
RATE_MODES = (Mode.FORCE, Mode.TOUCHDOWN, Mode.REAPPROACH)
#: Smallest speed factor of the touch-down (it slows as the force nears its target).
TOUCHDOWN_MIN_FACTOR = 0.25


class SafetySupervisor(LeafSystem):
    """Force monitoring, contact state and sensor health between sensor, controller and robot.

    .. pydrake_system::

        name: SafetySupervisor
        input_ports:
        - force_measured
        - position_measured
        - position_command
        - saturated (optional)
        - sample_counter (optional)
        - sensor_zero (optional)
        output_ports:
        - force_filtered
        - position_command
        - engaged
        - status

    Every period ``T`` (at ``t = 0, T, 2T, ...``) the update classifies the sensor's
    sample, checks the limits, changes mode and logs what it did. The outputs are
    computed from the state and one input each, so the supervisor adds no delay:
    ``force_filtered`` from ``force_measured`` (the sample the controller is about to
    use), ``position_command`` from the controller's ``position_command`` (a bad command
    never reaches the robot). With ``f_c = max(contact_force, noise_sigmas sigma)`` (the
    contact threshold; ``sigma`` the sensor's configured noise, N) and
    ``f_l = max(contact_loss_force, (noise_sigmas - 2) sigma)`` (the loss threshold)::

        force:   non-finite, or changed without a new sample (a dropout)
                                      -> the last good sample; hold (sensor_timeout / T
                                         samples, then stop: sensor lost)
                 sample counter unchanged for stale_samples periods -> stale; hold
                 reading bit-identical for stale_samples periods while new samples
                 arrive (value_stale_check: a sensor with noise never repeats)
                                      -> hold; at sensor_timeout stop: sensor stuck
                 sensor_zero flag (the raw wrench exactly zero on every channel with a
                 tool on the sensor, which a loaded sensor cannot read, whatever its
                 noise)              -> hold; at sensor_timeout stop: sensor stuck
                                         (reads zero)
                 |f - f_good| > spike_step, f <= force_limit, in touch-down or force
                 control                 -> the last good sample, up to max_reject_samples
                 saturated flag, or f > force_limit after a jump > spike_step
                                      -> the last good sample, once (a glitch); the
                                         next sample still so -> stop
                 saturated flag       -> stop
                 f > force_limit      -> stop (on the raw valid reading, in every mode);
                                         the reason is "sensor reading implausible" when
                                         it came by a jump and the position implies less
                                         than half of it, f_i = k_s (x - x_s) < f / 2 and
                                         f - f_i > spike_step
        rate:    in touch-down, force control and re-approach, over the last
                 N = force_rate_window accepted samples above f_c (emptied in any
                 other mode, below f_c or on an invalid sample), r_1, r_2 the
                 least-squares slopes of its older and newer halves; stop when
                     r_1 > r_min = max(force_rate_floor, noise_sigmas sigma_r),
                     r_2 >= 0.8 r_1 (the rise is not slowing: the controller does not
                     follow; RATE_SUSTAINED), and f + r_2 reaction_time > force_limit,
                     sigma_r = sigma sqrt(12 / (n (n^2 - 1))) / T,  n = N / 2
                 (a one-sample jump, the paper's position step, lies in one half: it is
                 not a rate; an impact the controller brakes slows down)
                 ("force rising faster than the controller can follow"); that stop
                 retracts at v = min(max(retract_speed, r_2 / k_s - dx/dt),
                 max_command_step / T), faster than the surface comes (k_s known)
        command: in force control, non-finite, |x_c - x_c_prev| > max_command_step or
                 |x_c - x| > max_command_offset -> the last command is held, then stop
        modes:   approach (guarded): x_out += v T, v = speed until standoff before the
                     taught surface (``surface_hint``), then final_speed; f > f_c holds
                     the tool; f > f_c for contact_confirm_samples periods -> contact
                     (f <= f_c before: a false contact, the approach goes on); stop
                     after max_travel
                 touch-down: x_out += final_speed max(0.25, 1 - f / f_t) T until
                     f >= f_t = touchdown_fraction f_d, then force control (without
                     ``f_d``: force control at contact)
                 force: x_out = x_c; f < f_l for contact_loss_time while contact is
                        expected -> re-approach
                 re-approach: back to x_s, where the surface was last seen (at
                        retract_speed), then on at reapproach_speed (speed while more
                        than standoff before it); contact as in the approach
                 hold: x_out held, the controller disengaged; back when the sensor is
                       valid, stop after sensor_timeout
                 retract / stopping: x_out -= v_retract T over retract_distance, then the
                       run ends (the update returns ReachedTermination)

    ``x_s = x - f / k_s`` while in contact, with ``k_s`` the secant stiffness of the
    first touch-down, ``(f - f_1) / (x - x_1)`` from the confirmed contact
    ``(x_1, f_1)`` to the first sample with ``f >= 2 f_1 + 1 N`` (``x_s = x`` before).
    A stop is decided at the update that reads the offending sample; from then on the
    command retracts (within one control period of the limit being crossed, two for a
    jump above the limit). ``engaged`` (1 in force control, else 0) tells the controller
    whether it drives the tool; while it does not, it tracks the tool (bumpless transfer)
    with its estimator frozen. ``status`` is ``[mode, events, last event code, last event
    value, stop code, in contact]`` (:class:`Mode`, :class:`Event`); logging it gives
    every event with its time (:func:`describe_event`).

    Parameters
    ----------
    safety : SafetyConfig
    approach : ApproachConfig
    period : float
        Control period T, s.
    initial_position : float
        Where the tool is at t = 0 along the normal, m.
    program_end : float
        When the program ends (the retract starts if ``approach.retract``), s.
    value_stale_check : bool
        Count a bit-identical reading while new samples arrive as a stuck sensor (only
        for a sensor with noise, which never repeats a value).
    noise_std : float
        The sensor's configured noise ``sigma``, N (0: an ideal sensor).
    f_d : float, optional
        The desired force, N: the touch-down presses up to ``touchdown_fraction f_d``
        before it hands over (None: hand over at contact).
    surface_hint : float, optional
        Where the surface is taught along the normal, m: the guarded approach is fast up
        to ``standoff`` before it (None: at ``speed`` all the way).
    """

    def __init__(self, safety: SafetyConfig, approach: ApproachConfig, *, period: float,
                 initial_position: float = 0.0, program_end: float = math.inf,
                 value_stale_check: bool = False, noise_std: float = 0.0,
                 f_d: float | None = None, surface_hint: float | None = None):
        super().__init__()
        safety.validate()
        approach.validate()
        self._safety = safety
        self._approach = approach
        self._T = float(period)
        self._program_end = float(program_end)
        self._value_stale = bool(value_stale_check)
        sigma = float(noise_std)
        if not (math.isfinite(sigma) and sigma >= 0.0):
            raise ValueError(f"noise_std must be >= 0 N, got {noise_std!r}")
        self._sigma = sigma
        self._f_contact = max(approach.contact_force, approach.noise_sigmas * sigma)
        self._f_loss = max(safety.contact_loss_force, (approach.noise_sigmas - 2.0) * sigma)
        self._f_target = (None if f_d is None or approach.touchdown_fraction <= 0.0
                          else approach.touchdown_fraction * float(f_d))
        self._slow_from = (math.inf if surface_hint is None
                           else float(surface_hint) - approach.standoff)
        n_rate = int(safety.force_rate_window)
        self._n_rate = n_rate
        self._rate_w = rate_weights(n_rate // 2, self._T) if n_rate else []
        self._rate_min = (rate_threshold(safety.force_rate_floor, approach.noise_sigmas,
                                         sigma, n_rate // 2, self._T) if n_rate else math.inf)
        self._force_port = self.DeclareVectorInputPort("force_measured", 1)
        self._x_port = self.DeclareVectorInputPort("position_measured", 1)
        self._cmd_port = self.DeclareVectorInputPort("position_command", 1)
        self._sat_port = self.DeclareVectorInputPort("saturated", 1)
        self._seq_port = self.DeclareVectorInputPort("sample_counter", 1)
        self._zero_port = self.DeclareVectorInputPort("sensor_zero", 1)
        guarded = approach.mode == "guarded"
        x0 = float(initial_position)
        s0 = np.zeros(_RBUF + n_rate)
        s0[_MODE] = Mode.APPROACH if guarded else Mode.FORCE
        s0[_XCMD] = x0
        s0[_XMEAS] = x0
        s0[_SEQ] = math.nan
        s0[_FPREV] = s0[_FRAW] = s0[_XCPREV] = math.nan  # nothing seen yet
        s0[_XSURF] = math.nan
        self._main = self.DeclareDiscreteState(s0)
        self._engaged = self.DeclareDiscreteState(np.array([0.0 if guarded else 1.0]))
        self._status = self.DeclareDiscreteState(np.array([s0[_MODE], 0, 0, 0, 0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._T, 0.0, self._update)
        force_dep = {self.xd_ticket(), self._force_port.ticket(), self._sat_port.ticket(),
                     self._seq_port.ticket(), self._zero_port.ticket()}
        self._force_out = self.DeclareVectorOutputPort(
            "force_filtered", 1, self._calc_force, prerequisites_of_calc=force_dep)
        self._cmd_out = self.DeclareVectorOutputPort(
            "position_command", 1, self._calc_command,
            prerequisites_of_calc={self.xd_ticket(), self._cmd_port.ticket()})
        self._engaged_out = self.DeclareStateOutputPort("engaged", self._engaged)
        self._status_out = self.DeclareStateOutputPort("status", self._status)

    # Port getters.
    def get_force_measured_input_port(self):
        return self._force_port

    def get_position_measured_input_port(self):
        return self._x_port

    def get_position_command_input_port(self):
        return self._cmd_port

    def get_saturated_input_port(self):
        return self._sat_port

    def get_sample_counter_input_port(self):
        return self._seq_port

    def get_sensor_zero_input_port(self):
        """Optional: 1 while the raw wrench reads an exact zero on every channel with a
        tool on the sensor (:class:`~drake_grind.systems.gravity_compensator.GravityCompensator`'s
        ``sensor_zero``), which a loaded sensor cannot read."""
        return self._zero_port

    def get_force_filtered_output_port(self):
        return self._force_out

    def get_position_command_output_port(self):
        return self._cmd_out

    def get_engaged_output_port(self):
        return self._engaged_out

    def get_status_output_port(self):
        return self._status_out

    @property
    def safety(self) -> SafetyConfig:
        return self._safety

    @property
    def approach(self) -> ApproachConfig:
        return self._approach

    @property
    def contact_threshold(self) -> float:
        """``f_c``: the force that starts a contact confirmation, N."""
        return self._f_contact

    @property
    def loss_threshold(self) -> float:
        """``f_l``: the force below which contact is lost, N."""
        return self._f_loss

    @property
    def rate_threshold(self) -> float:
        """``r_min``: the smallest rise rate the rate check acts on, N/s (inf: off)."""
        return self._rate_min

    def mode(self, context) -> int:
        """The current :class:`Mode` in ``context`` (the supervisor's own context)."""
        return int(context.get_discrete_state(self._main).GetAtIndex(_MODE))

    # -- what the outputs emit (pure functions of the state and one input) ---------------

    def _sample(self, context):
        f = float(self._force_port.Eval(context)[0])
        # 0, or the code of the clipped channel (SATURATED_CHANNELS)
        sat = float(self._sat_port.Eval(context)[0]) if self._sat_port.HasValue(context) \
            else 0.0
        seq = float(self._seq_port.Eval(context)[0]) if self._seq_port.HasValue(context) \
            else None
        zero = (self._zero_port.HasValue(context)
                and float(self._zero_port.Eval(context)[0]) > 0.0)
        return f, sat, seq, zero

    def _classify(self, s, f, seq, sat=0.0, zero=False):
        """``(f_out, valid, finite, stale_count, reject, glitch, stuck)`` of a sample
        against state ``s``; ``reject`` is the jump when the sample is held back (a spike,
        or with ``glitch`` a jump beyond the limits), else None; ``stuck``: the reading
        has not changed while new samples arrived."""
        sf = self._safety
        finite = math.isfinite(f)
        no_new_sample = seq is not None and seq == s[_SEQ]
        # a reading that changes without a new sample is not a reading (a dropout), and
        # none is until a new sample arrives
        corrupt = no_new_sample and finite and (
            (math.isfinite(s[_FRAW]) and f != s[_FRAW]) or s[_INVALID] > 0)
        repeated = no_new_sample or (self._value_stale and finite and f == s[_FRAW])
        stale_count = s[_STALE] + 1 if repeated else 0.0
        stuck = (not no_new_sample) and repeated and stale_count >= sf.stale_samples
        valid = finite and not corrupt and not zero and stale_count < sf.stale_samples
        if not valid:
            return s[_FGOOD], False, finite and not corrupt, stale_count, None, False, stuck
        if math.isfinite(s[_FPREV]):
            jump = f - s[_FPREV]
            if sat or (f > sf.force_limit and abs(jump) > sf.spike_step):
                if s[_GLITCH] == 0:  # held once: a second such sample is acted on
                    return s[_FGOOD], True, True, stale_count, jump, True, False
            elif (int(s[_MODE]) in (Mode.FORCE, Mode.TOUCHDOWN) and abs(jump) > sf.spike_step
                  and s[_REJECT] < sf.max_reject_samples):
                # the controller (or the touch-down) uses the force: a spike is held
                return s[_FGOOD], True, True, stale_count, jump, False, False
        return f, True, True, stale_count, None, False, False

    def _emitted(self, s, x_c):
        """``(x_out, bad)``: the command emitted in state ``s`` for the controller's ``x_c``;
        ``bad`` is ``(event, value)`` when the command is refused (and held)."""
        mode = int(s[_MODE])
        ap, sf, T = self._approach, self._safety, self._T
        if mode == Mode.FORCE:
            if not math.isfinite(x_c):
                return s[_XCMD], (Event.COMMAND_NONFINITE, x_c)
            if math.isfinite(s[_XCPREV]) and abs(x_c - s[_XCPREV]) > sf.max_command_step:
                return s[_XCMD], (Event.COMMAND_STEP, x_c - s[_XCPREV])
            if abs(x_c - s[_XMEAS]) > sf.max_command_offset:
                return s[_XCMD], (Event.COMMAND_OFFSET, x_c - s[_XMEAS])
            return x_c, None
        if mode in (Mode.APPROACH, Mode.REAPPROACH):
            if s[_CONFIRM] > 0:  # a contact being confirmed: the tool is held
                return s[_XCMD], None
            if mode == Mode.APPROACH:
                v = ap.speed if s[_XCMD] < self._slow_from else ap.final_speed
                return s[_XCMD] + v * T, None
            x_s = s[_XSURF]
            if s[_BACK] > 0:  # first back to where the surface was last seen
                return max(s[_XCMD] - ap.retract_speed * T, x_s), None
            far = math.isfinite(x_s) and s[_XCMD] < x_s - ap.standoff
            return s[_XCMD] + (ap.speed if far else ap.reapproach_speed) * T, None
        if mode == Mode.TOUCHDOWN:
            ft = self._f_target
            factor = max(TOUCHDOWN_MIN_FACTOR, 1.0 - s[_FGOOD] / ft)
            return s[_XCMD] + ap.final_speed * factor * T, None
        if mode in (Mode.RETRACT, Mode.STOPPING):
            v = s[_VRET] if s[_VRET] > 0.0 else ap.retract_speed
            return max(s[_XCMD] - v * T, s[_TARGET]), None
        return s[_XCMD], None  # HOLD, STOPPED, DONE

    def _calc_force(self, context, output):
        s = context.get_discrete_state(self._main).value().tolist()  # floats index cheaply
        f, sat, seq, zero = self._sample(context)
        output.SetAtIndex(0, self._classify(s, f, seq, sat, zero)[0])

    def _calc_command(self, context, output):
        s = context.get_discrete_state(self._main).value().tolist()
        output.SetAtIndex(0, self._emitted(s, float(self._cmd_port.Eval(context)[0]))[0])

    def _implied_force(self, s, x) -> float:
        """What the tool's position implies, ``k_s (x - x_s)``, N (inf if unknown)."""
        if not (s[_KEST] > 0.0 and math.isfinite(s[_XSURF])):
            return math.inf
        return max(s[_KEST] * (x - s[_XSURF]), 0.0)

    def _rise_rate(self, s, f, watched: bool) -> tuple[float, float]:
        """Push ``f`` into the window (``watched``; else empty it) and return the rise
        rates ``(r_1, r_2)`` of its older and newer halves, N/s (-inf until the window is
        full)."""
        n = self._n_rate
        if not n:
            return -math.inf, -math.inf
        if not watched:
            s[_RCOUNT] = 0.0
            return -math.inf, -math.inf
        s[_RBUF:_RBUF + n - 1] = s[_RBUF + 1:_RBUF + n]
        s[_RBUF + n - 1] = f
        s[_RCOUNT] = min(s[_RCOUNT] + 1.0, float(n))
        if s[_RCOUNT] < n:
            return -math.inf, -math.inf
        w, h = self._rate_w, n // 2
        r1 = r2 = 0.0
        for i in range(h):  # in this order in the batch engine too
            r1 += w[i] * s[_RBUF + i]
            r2 += w[i] * s[_RBUF + h + i]
        return r1, r2

    # -- the update ----------------------------------------------------------------------

    def _update(self, context, discrete_state):
        sf, ap, T = self._safety, self._approach, self._T
        s = context.get_discrete_state(self._main).value().tolist()  # floats: cheap to index
        f, sat, seq, zero = self._sample(context)
        x = float(self._x_port.Eval(context)[0])
        x_c = float(self._cmd_port.Eval(context)[0])
        t = context.get_time()
        events = []

        # What the robot has been commanded since the last update.
        x_out, bad = self._emitted(s, x_c)
        mode = int(s[_MODE])
        if mode in (Mode.APPROACH, Mode.REAPPROACH, Mode.TOUCHDOWN):
            s[_TRAVEL] += max(x_out - s[_XCMD], 0.0)
        s[_XCMD] = x_out
        if mode == Mode.FORCE and bad is None:
            s[_XCPREV] = x_c
        elif mode != Mode.FORCE:
            s[_XCPREV] = x_c  # the controller tracks the tool: a step at hand-over is real

        # The sensor's sample.
        f_out, valid, finite, s[_STALE], jump, held_glitch, stuck = \
            self._classify(s, f, seq, sat, zero)
        if seq is not None:
            s[_SEQ] = seq
        s[_FRAW] = f
        after_glitch = s[_GLITCH] > 0.0
        if valid:
            s[_INVALID] = 0.0
            if jump is not None:
                if held_glitch:
                    s[_GLITCH] = 1.0
                else:
                    s[_REJECT] += 1
                events.append((Event.SPIKE_REJECTED, jump))
            else:
                if s[_REJECT] >= sf.max_reject_samples:
                    events.append((Event.JUMP_ACCEPTED, s[_REJECT]))
                s[_REJECT] = 0.0
                s[_GLITCH] = 0.0
                s[_FGOOD] = s[_FPREV] = f
        else:
            s[_INVALID] += 1

        def stop(code, v, v_retract=0.0):
            nonlocal mode
            events.append((code, v))
            if mode not in (Mode.STOPPING, Mode.STOPPED):
                mode = Mode.STOPPING
                s[_STOP], s[_STOPVALUE] = code, v
                s[_XCMD] = x
                s[_TARGET] = x - ap.retract_distance
                s[_VRET] = v_retract

        def resume():
            """Back under force control if in contact (or if the controller approaches)."""
            if s[_CONTACT] or (ap.mode == "controller" and not s[_EXPECT]):
                return Mode.FORCE
            s[_XCMD] = x
            s[_TRAVEL] = 0.0
            s[_CONFIRM] = 0.0
            s[_BACK] = 1.0 if math.isfinite(s[_XSURF]) and x > s[_XSURF] else 0.0
            return Mode.REAPPROACH

        def touched():
            """A confirmed contact: touch-down, or force control without a target."""
            s[_CONTACT] = s[_EXPECT] = 1.0
            s[_LOW] = s[_CONFIRM] = s[_BACK] = 0.0
            if s[_KEST] <= 0.0:
                s[_XC1], s[_FC1] = x, f_out
            if not math.isfinite(s[_XSURF]):
                s[_XSURF] = x
            events.append((Event.CONTACT, f_out))
            if self._f_target is None or f_out >= self._f_target:
                if self._f_target is not None:
                    events.append((Event.HANDOVER, f_out))
                return Mode.FORCE
            return Mode.TOUCHDOWN

        def lost_reason():
            """Why a sensor invalid for sensor_timeout stops the run."""
            if zero:
                return Event.SENSOR_ZERO_STUCK, s[_INVALID] * T
            return (Event.SENSOR_STUCK, f) if stuck else (Event.SENSOR_LOST, s[_INVALID] * T)

        # Limits: every mode, on the raw reading (a clipped one says why it is wrong);
        # a jump to beyond them is held once (a glitch), not acted on.
        if held_glitch:
            pass
        elif sat:
            stop(Event.SATURATED, sat)
        elif valid and f > sf.force_limit:
            implied = self._implied_force(s, x) if after_glitch else math.inf
            if implied < 0.5 * f and f - implied > sf.spike_step:
                stop(Event.IMPLAUSIBLE, f)  # it jumped, and the tool has not moved in
            else:
                stop(Event.FORCE_LIMIT, f)
        if bad is not None:
            stop(*bad)
        r1, r2 = self._rise_rate(s, f_out, valid and mode in RATE_MODES
                                 and f_out > self._f_contact)
        if (r1 > self._rate_min and r2 >= RATE_SUSTAINED * r1 and mode in RATE_MODES
                and f_out + r2 * sf.reaction_time > sf.force_limit):
            # retract faster than the surface comes: r_2 / k_s - dx/dt (known k_s)
            v = (r2 / s[_KEST] - (x - s[_XMEAS]) / T) if s[_KEST] > 0.0 else 0.0
            stop(Event.FORCE_RATE, r2,
                 min(max(ap.retract_speed, v), sf.max_command_step / T))

        contact_now = valid and f_out > self._f_contact
        low_now = valid and f_out < self._f_loss
        if mode in (Mode.FORCE, Mode.APPROACH, Mode.REAPPROACH, Mode.TOUCHDOWN) \
                and not valid:
            if s[_INVALID] * T >= sf.sensor_timeout:
                stop(*lost_reason())
            else:
                mode = Mode.HOLD
                events.append((Event.SENSOR_ZERO, f) if zero
                              else (Event.SENSOR_STALE, s[_STALE]) if finite
                              else (Event.SENSOR_INVALID, f))
        elif mode == Mode.HOLD:
            if valid:
                mode = resume()
                events.append((Event.SENSOR_BACK, f))
            elif s[_INVALID] * T >= sf.sensor_timeout:
                stop(*lost_reason())
        elif mode in (Mode.APPROACH, Mode.REAPPROACH):
            if s[_BACK] > 0 and x_out <= s[_XSURF]:
                s[_BACK] = 0.0
            if contact_now:
                s[_CONFIRM] += 1
                if s[_CONFIRM] >= ap.contact_confirm_samples:
                    mode = touched()
            elif s[_CONFIRM] > 0 and jump is None:
                events.append((Event.FALSE_CONTACT, f_out))
                s[_CONFIRM] = 0.0
            if mode in (Mode.APPROACH, Mode.REAPPROACH) and s[_TRAVEL] >= ap.max_travel:
                stop(Event.NO_CONTACT, s[_TRAVEL])
        elif mode in (Mode.FORCE, Mode.TOUCHDOWN):
            if mode == Mode.FORCE and not s[_EXPECT] and contact_now:
                # the controller's own approach made contact
                s[_CONFIRM] += 1
                if s[_CONFIRM] >= ap.contact_confirm_samples:
                    s[_EXPECT] = s[_CONTACT] = 1.0
                    s[_CONFIRM] = 0.0
                    if s[_KEST] <= 0.0:
                        s[_XC1], s[_FC1] = x, f_out
                    events.append((Event.CONTACT, f_out))
            elif mode == Mode.FORCE and not s[_EXPECT]:
                s[_CONFIRM] = 0.0
            if s[_EXPECT] and valid and jump is None and f_out > self._f_loss:
                # where the surface is seen (the stiffness from the first touch-down)
                if s[_KEST] <= 0.0 and f_out >= 2.0 * s[_FC1] + 1.0 and x > s[_XC1]:
                    s[_KEST] = (f_out - s[_FC1]) / (x - s[_XC1])
                s[_XSURF] = x - f_out / s[_KEST] if s[_KEST] > 0.0 else x
            if mode == Mode.TOUCHDOWN and valid and f_out >= self._f_target:
                mode = Mode.FORCE
                events.append((Event.HANDOVER, f_out))
            if s[_EXPECT] and low_now:
                s[_LOW] += 1
                if s[_LOW] * T >= sf.contact_loss_time:
                    s[_CONTACT] = 0.0
                    s[_LOW] = 0.0
                    mode = resume()
                    events.append((Event.CONTACT_LOST, f_out))
            else:
                s[_LOW] = 0.0
        elif mode in (Mode.RETRACT, Mode.STOPPING) and x_out <= s[_TARGET]:
            if mode == Mode.RETRACT:
                mode = Mode.DONE
                events.append((Event.RETRACTED, x_out))
            else:
                mode = Mode.STOPPED
        if (mode in (Mode.FORCE, Mode.APPROACH, Mode.REAPPROACH, Mode.HOLD, Mode.TOUCHDOWN)
                and ap.retract and t >= self._program_end):
            mode = Mode.RETRACT
            s[_XCMD] = x
            s[_TARGET] = x - ap.retract_distance
            events.append((Event.PROGRAM_END, t))

        s[_MODE] = mode
        s[_XMEAS] = x
        if events:
            # One event a period is logged: a stop wins, else the first.
            code, v = next((e for e in events if e[0] in STOP_EVENTS), events[0])
            s[_EVENTS] += 1
            s[_CODE], s[_VALUE] = code, v
        write = discrete_state.get_mutable_value  # a group's values as a numpy view
        write(self._main)[:] = s
        write(self._engaged)[0] = 1.0 if mode == Mode.FORCE else 0.0
        write(self._status)[:] = [mode, s[_EVENTS], s[_CODE], s[_VALUE], s[_STOP], s[_CONTACT]]
        if mode == Mode.STOPPED:
            return EventStatus.ReachedTermination(
                self, "stopped: " + describe_event(s[_STOP], s[_STOPVALUE]))
        if mode == Mode.DONE:
            return EventStatus.ReachedTermination(self, "completed")
        return EventStatus.Succeeded()
