"""The safety supervisor: force monitoring, contact state and sensor health between the
sensor, the force controller and the robot, as commercial force control does it."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_grind.config import ApproachConfig, SafetyConfig

__all__ = ["SafetySupervisor", "Mode", "Event", "EVENT_MESSAGES", "STOP_EVENTS",
           "describe_event", "SATURATED_CHANNELS"]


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

    NAMES = ("approach", "force", "reapproach", "hold", "retract", "stopping", "stopped",
             "done")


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


#: Message of each event; ``{v}`` is the event's value (SI).
EVENT_MESSAGES = {
    Event.CONTACT: "contact (measured {v:.3g} N): force control",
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
}

#: Events that stop the run (retract, then end with ``stopped: <reason>``).
STOP_EVENTS = frozenset({Event.FORCE_LIMIT, Event.SENSOR_LOST, Event.SATURATED,
                         Event.COMMAND_NONFINITE, Event.COMMAND_STEP, Event.COMMAND_OFFSET,
                         Event.NO_CONTACT})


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
 _XMEAS) = range(21)
_N_STATE = 21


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
    never reaches the robot)::

        force:   non-finite, or changed without a new sample (a dropout)
                                      -> the last good sample; hold
                 sample counter (or, with value_stale_check, the reading) unchanged for
                 stale_samples periods -> stale; hold
                 |f - f_good| > spike_step, f <= force_limit, in force control
                                      -> the last good sample, up to max_reject_samples
                 saturated flag       -> stop
                 f > force_limit      -> stop (on the raw valid reading, in every mode)
        command: in force control, non-finite, |x_c - x_c_prev| > max_command_step or
                 |x_c - x| > max_command_offset -> the last command is held, then stop
        modes:   approach (guarded): x_out += v_approach T until f > contact_force
                                     (stop after max_travel), then force control
                 force: x_out = x_c; f < contact_loss_force for contact_loss_time while
                        contact is expected -> re-approach at v_approach
                 hold: x_out held, the controller disengaged; back when the sensor is
                       valid, stop after sensor_timeout
                 retract / stopping: x_out -= v_retract T over retract_distance, then the
                       run ends (the update returns ReachedTermination)

    A stop is decided at the update that reads the offending sample; from then on the
    command retracts (within one control period of the limit being crossed).
    ``engaged`` (1 in force control, else 0) tells the controller whether it drives the
    tool; while it does not, it tracks the tool (bumpless transfer) with its estimator
    frozen. ``status`` is ``[mode, events, last event code, last event value, stop code,
    in contact]`` (:class:`Mode`, :class:`Event`); logging it gives every event with its
    time (:func:`describe_event`).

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
        Also count a bit-identical reading as a repeated sample (only for a sensor with
        noise, which never repeats a value).
    """

    def __init__(self, safety: SafetyConfig, approach: ApproachConfig, *, period: float,
                 initial_position: float = 0.0, program_end: float = math.inf,
                 value_stale_check: bool = False):
        super().__init__()
        safety.validate()
        approach.validate()
        self._safety = safety
        self._approach = approach
        self._T = float(period)
        self._program_end = float(program_end)
        self._value_stale = bool(value_stale_check)
        self._force_port = self.DeclareVectorInputPort("force_measured", 1)
        self._x_port = self.DeclareVectorInputPort("position_measured", 1)
        self._cmd_port = self.DeclareVectorInputPort("position_command", 1)
        self._sat_port = self.DeclareVectorInputPort("saturated", 1)
        self._seq_port = self.DeclareVectorInputPort("sample_counter", 1)
        guarded = approach.mode == "guarded"
        x0 = float(initial_position)
        s0 = np.zeros(_N_STATE)
        s0[_MODE] = Mode.APPROACH if guarded else Mode.FORCE
        s0[_XCMD] = x0
        s0[_XMEAS] = x0
        s0[_SEQ] = math.nan
        s0[_FPREV] = s0[_FRAW] = s0[_XCPREV] = math.nan  # nothing seen yet
        self._main = self.DeclareDiscreteState(s0)
        self._engaged = self.DeclareDiscreteState(np.array([0.0 if guarded else 1.0]))
        self._status = self.DeclareDiscreteState(np.array([s0[_MODE], 0, 0, 0, 0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._T, 0.0, self._update)
        force_dep = {self.xd_ticket(), self._force_port.ticket(), self._sat_port.ticket(),
                     self._seq_port.ticket()}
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
        return f, sat, seq

    def _classify(self, s, f, seq):
        """``(f_out, valid, finite, stale_count, reject)`` of a sample against state ``s``;
        ``reject`` is the jump when the sample is held back as a spike, else None."""
        sf = self._safety
        finite = math.isfinite(f)
        no_new_sample = seq is not None and seq == s[_SEQ]
        # a reading that changes without a new sample is not a reading (a dropout), and
        # none is until a new sample arrives
        corrupt = no_new_sample and finite and (
            (math.isfinite(s[_FRAW]) and f != s[_FRAW]) or s[_INVALID] > 0)
        repeated = no_new_sample or (self._value_stale and finite and f == s[_FRAW])
        stale_count = s[_STALE] + 1 if repeated else 0.0
        valid = finite and not corrupt and stale_count < sf.stale_samples
        if not valid:
            return s[_FGOOD], False, finite and not corrupt, stale_count, None
        if int(s[_MODE]) == Mode.FORCE and math.isfinite(s[_FPREV]):
            # in force control only: elsewhere the controller does not use the force
            jump = f - s[_FPREV]
            if (abs(jump) > sf.spike_step and f <= sf.force_limit
                    and s[_REJECT] < sf.max_reject_samples):
                return s[_FGOOD], True, True, stale_count, jump
        return f, True, True, stale_count, None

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
            return s[_XCMD] + ap.speed * T, None
        if mode in (Mode.RETRACT, Mode.STOPPING):
            return max(s[_XCMD] - ap.retract_speed * T, s[_TARGET]), None
        return s[_XCMD], None  # HOLD, STOPPED, DONE

    def _calc_force(self, context, output):
        s = context.get_discrete_state(self._main).value().tolist()  # floats index cheaply
        f, _, seq = self._sample(context)
        output.SetAtIndex(0, self._classify(s, f, seq)[0])

    def _calc_command(self, context, output):
        s = context.get_discrete_state(self._main).value().tolist()
        output.SetAtIndex(0, self._emitted(s, float(self._cmd_port.Eval(context)[0]))[0])

    # -- the update ----------------------------------------------------------------------

    def _update(self, context, discrete_state):
        sf, ap, T = self._safety, self._approach, self._T
        s = context.get_discrete_state(self._main).value().tolist()  # floats: cheap to index
        f, sat, seq = self._sample(context)
        x = float(self._x_port.Eval(context)[0])
        x_c = float(self._cmd_port.Eval(context)[0])
        t = context.get_time()
        events = []

        # What the robot has been commanded since the last update.
        x_out, bad = self._emitted(s, x_c)
        mode = int(s[_MODE])
        s[_XCMD] = x_out
        if mode == Mode.FORCE and bad is None:
            s[_XCPREV] = x_c
        elif mode != Mode.FORCE:
            s[_XCPREV] = x_c  # the controller tracks the tool: a step at hand-over is real
        if mode in (Mode.APPROACH, Mode.REAPPROACH):
            s[_TRAVEL] += ap.speed * T

        # The sensor's sample.
        f_out, valid, finite, s[_STALE], jump = self._classify(s, f, seq)
        if seq is not None:
            s[_SEQ] = seq
        s[_FRAW] = f
        if valid:
            s[_INVALID] = 0.0
            if jump is not None:
                s[_REJECT] += 1
                events.append((Event.SPIKE_REJECTED, jump))
            else:
                if s[_REJECT] >= sf.max_reject_samples:
                    events.append((Event.JUMP_ACCEPTED, s[_REJECT]))
                s[_REJECT] = 0.0
                s[_FGOOD] = s[_FPREV] = f
        else:
            s[_INVALID] += 1

        def stop(code, v):
            nonlocal mode
            events.append((code, v))
            if mode not in (Mode.STOPPING, Mode.STOPPED):
                mode = Mode.STOPPING
                s[_STOP], s[_STOPVALUE] = code, v
                s[_XCMD] = x
                s[_TARGET] = x - ap.retract_distance

        def resume():
            """Back under force control if in contact (or if the controller approaches)."""
            if s[_CONTACT] or (ap.mode == "controller" and not s[_EXPECT]):
                return Mode.FORCE
            s[_XCMD] = x
            s[_TRAVEL] = 0.0
            return Mode.REAPPROACH

        # Limits: every mode, on the raw reading (a clipped one says why it is wrong).
        if sat:
            stop(Event.SATURATED, sat)
        elif valid and f > sf.force_limit:
            stop(Event.FORCE_LIMIT, f)
        if bad is not None:
            stop(*bad)

        contact_now = valid and f_out > ap.contact_force
        if mode in (Mode.FORCE, Mode.APPROACH, Mode.REAPPROACH) and not valid:
            if s[_INVALID] * T >= sf.sensor_timeout:
                stop(Event.SENSOR_LOST, s[_INVALID] * T)
            else:
                mode = Mode.HOLD
                events.append((Event.SENSOR_STALE, s[_STALE]) if finite
                              else (Event.SENSOR_INVALID, f))
        elif mode == Mode.HOLD:
            if valid:
                mode = resume()
                events.append((Event.SENSOR_BACK, f))
            elif s[_INVALID] * T >= sf.sensor_timeout:
                stop(Event.SENSOR_LOST, s[_INVALID] * T)
        elif mode in (Mode.APPROACH, Mode.REAPPROACH):
            if contact_now:
                mode = Mode.FORCE
                s[_CONTACT] = s[_EXPECT] = 1.0
                s[_LOW] = 0.0
                events.append((Event.CONTACT, f_out))
            elif s[_TRAVEL] >= ap.max_travel:
                stop(Event.NO_CONTACT, s[_TRAVEL])
        elif mode == Mode.FORCE:
            if not s[_EXPECT] and contact_now:  # the controller's own approach made contact
                s[_EXPECT] = s[_CONTACT] = 1.0
                events.append((Event.CONTACT, f_out))
            if s[_EXPECT] and valid and f_out < sf.contact_loss_force:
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
        if (mode in (Mode.FORCE, Mode.APPROACH, Mode.REAPPROACH, Mode.HOLD)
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
