"""The safety supervisor's reactions on constructed inputs, one period at a time."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_grind.config import ApproachConfig, SafetyConfig
from drake_grind.metrics import safety_events
from drake_grind.systems.safety_supervisor import Event, Mode, SafetySupervisor, describe_event

T = 1e-3


class Driver:
    """Feeds the supervisor one sample a period, as the diagram does: the outputs are
    read with the inputs of the period, then the update at its instant is applied."""

    def __init__(self, safety=None, approach=None, x0=0.0, **kw):
        self.sup = SafetySupervisor(safety or SafetyConfig(),
                                    approach or ApproachConfig(mode="controller"),
                                    period=T, initial_position=x0, **kw)
        self.ctx = self.sup.CreateDefaultContext()
        self.k = 0
        self.seq = 0.0
        self.status_log, self.t_log = [], []

    def step(self, f, x, x_c, *, sat=0.0, fresh=True):
        s = self.sup
        if fresh:
            self.seq += 1.0
        self.ctx.SetTime(self.k * T)
        s.get_force_measured_input_port().FixValue(self.ctx, [f])
        s.get_position_measured_input_port().FixValue(self.ctx, [x])
        s.get_position_command_input_port().FixValue(self.ctx, [x_c])
        s.get_saturated_input_port().FixValue(self.ctx, [sat])
        s.get_sample_counter_input_port().FixValue(self.ctx, [self.seq])
        f_seen = s.get_force_filtered_output_port().Eval(self.ctx)[0]
        self.t_log.append(self.ctx.get_time())
        self.status_log.append(s.get_status_output_port().Eval(self.ctx).copy())
        upd = s.EvalUniquePeriodicDiscreteUpdate(self.ctx)
        for i in range(upd.num_groups()):
            self.ctx.SetDiscreteState(i, upd.get_vector(i).CopyToVector())
        self.k += 1
        return f_seen

    def command(self, x_c):
        """The command the robot receives now, for the controller's command ``x_c``."""
        self.sup.get_position_command_input_port().FixValue(self.ctx, [x_c])
        return self.sup.get_position_command_output_port().Eval(self.ctx)[0]

    @property
    def status(self):
        return self.sup.get_status_output_port().Eval(self.ctx)

    @property
    def mode(self):
        return int(self.status[0])

    @property
    def engaged(self):
        return self.sup.get_engaged_output_port().Eval(self.ctx)[0]

    def events(self):
        self.t_log.append(self.k * T)
        self.status_log.append(self.status.copy())
        return [e["event"] for e in safety_events(self.t_log, np.array(self.status_log))]


def _in_contact(d, n=30, f=5.0, x=0.010):
    for _ in range(n):
        d.step(f, x, x)
    assert d.mode == Mode.FORCE and d.status[5] == 1.0


def test_force_limit_stops_within_one_period_and_retracts():
    sf, ap = SafetyConfig(force_limit=22.0), ApproachConfig(mode="controller")
    d = Driver(sf, ap)
    _in_contact(d)
    assert d.command(0.0101) == pytest.approx(0.0101)  # force control passes the command
    for f in np.arange(7.5, 22.0, 2.5):  # a rise (2.5 N a sample: no spike, no glitch)
        d.step(float(f), 0.010, 0.0101)
    d.step(21.99, 0.010, 0.0101)  # just below the limit: nothing
    assert d.mode == Mode.FORCE
    d.step(22.01, 0.010, 0.0101)  # the sample just above the limit
    assert d.mode == Mode.STOPPING and d.status[4] == Event.FORCE_LIMIT
    assert d.engaged == 0.0
    # from the next period the command retracts from where the tool is, at retract_speed
    assert d.command(0.0101) == pytest.approx(0.010 - ap.retract_speed * T, abs=1e-12)
    n = math.ceil(ap.retract_distance / (ap.retract_speed * T))
    x = 0.010
    for _ in range(n):
        x = d.command(0.0101)
        d.step(0.0, x, 0.0101)
    assert d.mode == Mode.STOPPED
    assert x == pytest.approx(0.010 - ap.retract_distance, abs=1e-12)
    assert Event.FORCE_LIMIT in d.events()


def test_stop_ends_the_simulation_with_its_reason():
    sup = SafetySupervisor(SafetyConfig(), ApproachConfig(mode="controller"), period=T)
    builder = DiagramBuilder()
    builder.AddSystem(sup)
    for port, value in ((sup.get_force_measured_input_port(), 30.0),
                        (sup.get_position_measured_input_port(), 0.0),
                        (sup.get_position_command_input_port(), 0.0)):
        src = builder.AddSystem(ConstantVectorSource([value]))
        builder.Connect(src.get_output_port(), port)
    sim = Simulator(builder.Build())
    status = sim.AdvanceTo(1.0)
    assert "stopped: force limit exceeded: measured 30 N" in status.message()
    # retract 10 mm at 25 mm/s: 0.4 s, then the run ends
    assert sim.get_context().get_time() == pytest.approx(0.4, abs=2e-3)


def test_contact_loss_reapproaches_from_the_tool_at_the_slow_speed_then_force_control():
    sf, ap = SafetyConfig(contact_loss_force=0.3, contact_loss_time=0.02), \
        ApproachConfig(mode="controller", speed=0.01, reapproach_speed=0.001,
                       contact_confirm_samples=3)
    d = Driver(sf, ap)
    _in_contact(d)  # 5 N at a fixed position: no stiffness seen, x_s is the tool
    for f in (3.0, 1.0):  # the force falls away (a one-sample drop would be a spike)
        d.step(f, 0.010, 0.010)
    for _ in range(19):
        d.step(0.1, 0.010, 0.010)
    assert d.mode == Mode.FORCE  # 19 ms below the threshold: not yet
    d.step(0.1, 0.010, 0.010)
    assert d.mode == Mode.REAPPROACH and d.engaged == 0.0 and d.status[5] == 0.0
    x1 = d.command(0.0)
    assert x1 == pytest.approx(0.010 + ap.reapproach_speed * T, abs=1e-12)
    d.step(0.0, x1, 0.0)
    assert d.command(0.0) == pytest.approx(0.010 + 2 * ap.reapproach_speed * T, abs=1e-12)
    for _ in range(3):  # touching again, confirmed over 3 samples with the tool held
        held = d.command(0.0)
        d.step(2.0, 0.0101, 0.0101)
    assert held == pytest.approx(0.010 + 2 * ap.reapproach_speed * T, abs=1e-12)
    assert d.mode == Mode.FORCE and d.engaged == 1.0  # no f_d given: no touch-down
    assert d.events()[-2:] == [Event.CONTACT_LOST, Event.CONTACT]


def test_spike_is_rejected_then_a_persisting_jump_is_accepted():
    sf = SafetyConfig(spike_step=3.0, max_reject_samples=3)
    d = Driver(sf)
    _in_contact(d)
    assert d.step(9.0, 0.010, 0.010) == pytest.approx(5.0)  # a 4 N jump: last good sample
    assert d.step(5.1, 0.010, 0.010) == pytest.approx(5.1)  # back: the spike is gone
    for _ in range(3):
        assert d.step(12.0, 0.010, 0.010) == pytest.approx(5.1)
    assert d.step(12.0, 0.010, 0.010) == pytest.approx(12.0)  # it persists: real
    ev = d.events()
    assert ev.count(Event.SPIKE_REJECTED) == 4 and ev[-1] == Event.JUMP_ACCEPTED
    assert d.mode == Mode.FORCE


def test_stale_sensor_holds_then_resumes_or_stops():
    sf = SafetyConfig(stale_samples=5, sensor_timeout=0.05)
    d = Driver(sf)
    _in_contact(d)
    for _ in range(4):
        d.step(5.0, 0.010, 0.0105, fresh=False)
    assert d.mode == Mode.FORCE
    d.step(5.0, 0.010, 0.0105, fresh=False)  # 5 periods without a new sample
    assert d.mode == Mode.HOLD and d.engaged == 0.0
    held = d.command(0.012)
    assert held == pytest.approx(0.0105)  # the last command, not the new one
    d.step(5.0, 0.010, 0.012)  # a new sample: back to force control
    assert d.mode == Mode.FORCE and d.events()[-2:] == [Event.SENSOR_STALE, Event.SENSOR_BACK]
    # stale for longer than the timeout: stop
    for _ in range(60):
        d.step(5.0, 0.010, 0.012, fresh=False)
        if d.mode == Mode.STOPPING:
            break
    assert d.status[4] == Event.SENSOR_LOST
    # 36 periods so far, then 4 with repeated samples, then 50 (the timeout) invalid
    assert d.k * T == pytest.approx((36 + 4 + 50) * T, abs=1e-9)


def test_non_finite_reading_is_replaced_by_the_last_good_one():
    d = Driver()
    _in_contact(d, f=4.0)
    assert d.step(float("nan"), 0.010, 0.010) == pytest.approx(4.0)
    assert d.mode == Mode.HOLD and Event.SENSOR_INVALID in d.events()


def test_saturation_flag_stops_and_says_why():
    d = Driver()
    _in_contact(d)
    # tau_y clipped: saturated, not a force limit; one such sample is held (a glitch)
    assert d.step(35.0, 0.010, 0.010, sat=5.0) == pytest.approx(5.0)
    assert d.mode == Mode.FORCE
    d.step(35.0, 0.010, 0.010, sat=5.0)  # the second: stop
    assert d.mode == Mode.STOPPING and d.status[4] == Event.SATURATED
    # the event's value is the channel, named in the message
    assert d.status[3] == 5.0
    assert describe_event(Event.SATURATED, d.status[3]) == "sensor saturated (tau_y out of range)"


def test_a_reading_that_changes_without_a_new_sample_is_a_dropout():
    d = Driver(SafetyConfig(sensor_timeout=0.005))
    _in_contact(d)
    # the sensor stops sending (counter stalled) and the interface reads 35 N
    assert d.step(35.0, 0.010, 0.010, fresh=False) == pytest.approx(5.0)
    assert d.mode == Mode.HOLD  # not a force-limit stop: the reading is not valid
    for _ in range(5):
        d.step(35.0, 0.010, 0.010, fresh=False)
    assert d.status[4] == Event.SENSOR_LOST


@pytest.mark.parametrize("bad, code", [(float("nan"), Event.COMMAND_NONFINITE),
                                       (0.0125, Event.COMMAND_STEP),
                                       (0.0109, None)])
def test_a_bad_command_never_reaches_the_robot(bad, code):
    sf = SafetyConfig(max_command_step=0.001)
    d = Driver(sf)
    _in_contact(d)
    out = d.command(bad)
    if code is None:  # 0.9 mm: within the step limit, passed on
        assert out == pytest.approx(bad)
        return
    assert out == pytest.approx(0.010)  # held at the last good command
    d.step(5.0, 0.010, bad)
    assert d.mode == Mode.STOPPING and d.status[4] == code


def test_command_too_far_from_the_tool_stops():
    sf = SafetyConfig(max_command_offset=0.002, max_command_step=0.01)
    d = Driver(sf, x0=0.010)
    _in_contact(d)
    assert d.command(0.0125) == pytest.approx(0.010)
    d.step(5.0, 0.010, 0.0125)
    assert d.status[4] == Event.COMMAND_OFFSET


def test_guarded_approach_ramps_until_contact_or_stops_after_max_travel():
    ap = ApproachConfig(mode="guarded", speed=0.01, contact_force=1.0, max_travel=0.005,
                        contact_confirm_samples=1)
    d = Driver(approach=ap, x0=-0.01)
    assert d.mode == Mode.APPROACH and d.engaged == 0.0
    x = -0.01
    for k in range(1, 4):
        x = d.command(123.0)  # the controller's command is ignored while approaching
        assert x == pytest.approx(-0.01 + k * ap.speed * T, abs=1e-12)
        d.step(0.0, x, x)
    d.step(1.5, x, x)
    assert d.mode == Mode.FORCE and d.engaged == 1.0
    # no part within max_travel: stop
    d2 = Driver(approach=ap, x0=0.0)
    for _ in range(int(ap.max_travel / (ap.speed * T)) + 2):
        d2.step(0.0, d2.command(0.0), 0.0)
    assert d2.status[4] == Event.NO_CONTACT


def test_program_end_retracts_and_ends_completed():
    ap = ApproachConfig(mode="controller", retract=True, retract_distance=0.002,
                        retract_speed=0.02)
    d = Driver(approach=ap, program_end=0.05)
    _in_contact(d, n=50)
    d.step(5.0, 0.010, 0.010)
    assert d.mode == Mode.RETRACT
    x = 0.010
    for _ in range(int(0.002 / (0.02 * T)) + 1):
        x = d.command(0.010)
        d.step(0.0, x, 0.010)
    assert d.mode == Mode.DONE
    assert d.events()[-2:] == [Event.PROGRAM_END, Event.RETRACTED]
