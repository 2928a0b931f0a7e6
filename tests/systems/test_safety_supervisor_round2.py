"""The supervisor's second round, one check at a time at its boundary values: contact
confirmation against the sensor's noise, the two-stage touch-down, the re-approach from
where the surface was last seen, glitches in both directions, a NaN hold, a stuck sensor."""

import math

import numpy as np
import pytest

from drake_grind.config import ApproachConfig, SafetyConfig
from drake_grind.systems.safety_supervisor import (
    TOUCHDOWN_MIN_FACTOR,
    Event,
    Mode,
    SafetySupervisor,
    describe_event,
)
from tests.systems.test_safety_supervisor import Driver, T, _in_contact


def _guarded(**kw):
    base = dict(mode="guarded", speed=0.01, final_speed=0.002, standoff=0.001,
                contact_force=1.0, contact_confirm_samples=3, max_travel=0.05)
    base.update(kw)
    return ApproachConfig(**base)


def _approach_to_contact(d, f=1.5, n=None):
    """Feed ``f`` until the confirmation ends; returns the commanded positions."""
    xs = []
    for _ in range(n or d.sup.approach.contact_confirm_samples):
        x = d.command(0.0)
        xs.append(x)
        d.step(f, x, x)
    return xs


# -- contact detection ------------------------------------------------------------------

@pytest.mark.parametrize("sigma, expected", [(0.0, 1.0), (0.1, 1.0), (0.2, 1.0), (0.5, 2.5)])
def test_contact_threshold_is_the_larger_of_the_setting_and_k_sigma(sigma, expected):
    sup = SafetySupervisor(SafetyConfig(), _guarded(noise_sigmas=5.0), period=T,
                           noise_std=sigma)
    assert sup.contact_threshold == pytest.approx(expected, rel=1e-12)
    # the loss threshold: the larger of contact_loss_force and (k - 2) sigma
    assert sup.loss_threshold == pytest.approx(max(0.3, 3.0 * sigma), rel=1e-12)


def test_a_negative_noise_is_refused():
    with pytest.raises(ValueError, match=r"noise_std must be >= 0 N"):
        SafetySupervisor(SafetyConfig(), _guarded(), period=T, noise_std=-0.1)


@pytest.mark.parametrize("f, contact", [(2.49, False), (2.51, True)])
def test_contact_needs_the_noise_threshold(f, contact):
    d = Driver(approach=_guarded(), noise_std=0.5)  # threshold 2.5 N
    _approach_to_contact(d, f=f)
    assert (d.mode == Mode.FORCE) is contact
    assert (d.mode == Mode.APPROACH) is not contact


def test_contact_is_confirmed_over_n_samples_with_the_tool_held():
    d = Driver(approach=_guarded(contact_confirm_samples=4), x0=-0.01)
    x = d.command(0.0)
    d.step(0.0, x, x)
    x_touch = d.command(0.0)
    held = _approach_to_contact(d, f=1.5, n=3)
    assert d.mode == Mode.APPROACH  # 3 of 4 samples: not yet
    # the first sample above the threshold stops the tool where it is
    np.testing.assert_allclose(held[1:], [x_touch] * 2, rtol=0, atol=1e-15)
    d.step(1.5, x_touch, x_touch)
    assert d.mode == Mode.FORCE and Event.CONTACT in d.events()


def test_a_false_contact_returns_to_approaching():
    d = Driver(approach=_guarded(contact_confirm_samples=5), x0=-0.01)
    x0 = d.command(0.0)
    d.step(1.5, x0, x0)  # one noisy sample above the threshold
    d.step(1.5, x0, x0)
    assert d.command(0.0) == pytest.approx(x0, abs=1e-15)  # held while confirming
    d.step(0.2, x0, x0)  # gone: not a contact
    assert d.mode == Mode.APPROACH
    assert d.events()[-1] == Event.FALSE_CONTACT
    assert d.command(0.0) == pytest.approx(x0 + 0.01 * T, abs=1e-12)  # approaching again


# -- the two-stage touch-down -----------------------------------------------------------

def test_the_approach_is_fast_up_to_the_standoff_then_slow():
    ap = _guarded(speed=0.01, final_speed=0.002, standoff=0.001)
    d = Driver(approach=ap, x0=0.0, surface_hint=0.002)  # slow from 1 mm
    x = 0.0
    xs = [x]
    for _ in range(150):
        x = d.command(0.0)
        xs.append(x)
        d.step(0.0, x, x)
    v = np.diff(xs) / T
    fast = np.array(xs[:-1]) < 0.001 - 1e-12
    np.testing.assert_allclose(v[fast], 0.01, rtol=1e-9)
    np.testing.assert_allclose(v[~fast], 0.002, rtol=1e-9)
    assert fast.sum() == 100 and (~fast).sum() == 50


def test_without_a_hint_the_whole_approach_is_at_speed():
    d = Driver(approach=_guarded(speed=0.01), x0=0.0)
    for _ in range(300):
        x = d.command(0.0)
        d.step(0.0, x, x)
    assert d.command(0.0) == pytest.approx(301 * 0.01 * T, rel=1e-9)


def test_touchdown_presses_slower_as_the_force_nears_its_target_then_hands_over():
    ap = _guarded(final_speed=0.002, touchdown_fraction=0.9, contact_confirm_samples=1)
    d = Driver(approach=ap, x0=0.0, f_d=10.0)  # target 9 N
    x = d.command(0.0)
    d.step(1.5, x, x)
    assert d.mode == Mode.TOUCHDOWN and d.engaged == 0.0 and d.status[5] == 1.0
    for f, factor in ((3.0, 1.0 - 3.0 / 9.0), (5.5, 1.0 - 5.5 / 9.0),
                      (6.75, TOUCHDOWN_MIN_FACTOR), (8.0, TOUCHDOWN_MIN_FACTOR)):
        x_prev = d.command(0.0)
        d.step(f, x_prev, x_prev)
        x_next = d.command(0.0)
        assert (x_next - x_prev) / T == pytest.approx(0.002 * factor, rel=1e-9)
    d.step(8.99, x_next, x_next)  # just below the target
    assert d.mode == Mode.TOUCHDOWN
    d.step(9.0, x_next, x_next)  # at it: force control
    assert d.mode == Mode.FORCE and d.engaged == 1.0
    assert d.events()[-1] == Event.HANDOVER


def test_touchdown_rejects_a_spike_in_both_directions():
    ap = _guarded(contact_confirm_samples=1)
    d = Driver(SafetyConfig(spike_step=3.0), ap, f_d=16.0)
    x = d.command(0.0)
    d.step(1.5, x, x)
    d.step(4.0, x, x)
    for glitch in (8.0, 0.5):  # +4 N and -3.5 N in one sample
        assert d.step(glitch, x, x) == pytest.approx(4.0)
        assert d.mode == Mode.TOUCHDOWN
        d.step(4.0, x, x)


# -- the re-approach --------------------------------------------------------------------

def _touch_down_on(d, x_surface=0.0, k=10000.0, f_stop=5.0):
    """A touch-down on a spring at ``x_surface`` of stiffness ``k`` to ``f_stop``."""
    x = d.command(0.0)
    while True:
        f = max(k * (x - x_surface), 0.0)
        d.step(f, x, x)
        if d.mode == Mode.FORCE or f >= f_stop:
            return x
        x = d.command(0.0)


def test_after_a_loss_the_tool_goes_back_to_where_the_surface_was_then_on_slowly():
    ap = _guarded(final_speed=0.002, reapproach_speed=0.001, retract_speed=0.02,
                  contact_confirm_samples=1, standoff=0.001, touchdown_fraction=0.9)
    sf = SafetyConfig(contact_loss_time=0.002)
    d = Driver(sf, ap, x0=-0.0005, f_d=5.0)
    x = _touch_down_on(d, 0.0, k=10000.0)
    assert d.mode == Mode.FORCE
    depth = x  # the surface at 0: the tool is `depth` into it
    assert depth == pytest.approx(4.5e-4, abs=3e-5)
    for f in (2.5, 0.2, 0.0):  # the surface goes away (lost after contact_loss_time)
        d.step(f, x, x)
    assert d.mode == Mode.REAPPROACH
    # the surface was last seen at 2.5 N: at x - 2.5 N / k_s (k_s: the touch-down's secant)
    x_s = x - 2.5 / 10000.0
    xs = [x]
    for _ in range(60):
        xs.append(d.command(0.0))
        d.step(0.0, xs[-1], xs[-1])
    v = np.diff(xs) / T
    # back there at retract_speed: 12 full steps of 20 um and one of 10 um ends on it
    assert min(xs) == pytest.approx(x_s, abs=1e-12) and xs[13] == pytest.approx(x_s, abs=1e-12)
    np.testing.assert_allclose(v[:12], -0.02, rtol=1e-9)
    # then on at reapproach_speed
    np.testing.assert_allclose(v[13:], 0.001, rtol=1e-9)


def test_a_reapproach_from_far_before_the_surface_is_fast_up_to_the_standoff():
    ap = _guarded(reapproach_speed=0.001, standoff=0.001, contact_confirm_samples=1)
    sf = SafetyConfig(contact_loss_time=0.002)
    d = Driver(sf, ap, x0=0.0)
    x = d.command(0.0)
    d.step(2.0, x, x)  # contact at x (no f_d: force control)
    d.step(0.0, -0.005, x)
    d.step(0.0, -0.005, x)  # lost with the tool 5 mm back
    assert d.mode == Mode.REAPPROACH
    x1 = d.command(0.0)
    assert (x1 + 0.005) / T == pytest.approx(0.01, rel=1e-9)


# -- glitches, NaN, stuck -----------------------------------------------------------------

@pytest.mark.parametrize("glitch, sat", [(1000.0, 0.0), (300.0, 3.0), (-300.0, 3.0)])
def test_a_one_sample_glitch_beyond_the_limits_is_held_in_both_directions(glitch, sat):
    d = Driver()
    _in_contact(d)
    assert d.step(glitch, 0.010, 0.010, sat=sat) == pytest.approx(5.0)
    assert d.mode == Mode.FORCE
    assert d.step(5.0, 0.010, 0.010) == pytest.approx(5.0)
    assert d.mode == Mode.FORCE and d.status[4] == 0
    assert Event.SPIKE_REJECTED in d.events()


@pytest.mark.parametrize("sat, code", [(0.0, Event.FORCE_LIMIT), (3.0, Event.SATURATED)])
def test_a_second_sample_beyond_the_limits_stops(sat, code):
    d = Driver()
    _in_contact(d)
    d.step(30.0, 0.010, 0.010, sat=sat)
    d.step(30.0, 0.010, 0.010, sat=sat)
    assert d.mode == Mode.STOPPING and d.status[4] == code


def test_a_downward_spike_in_force_control_is_rejected():
    d = Driver(SafetyConfig(spike_step=3.0))
    _in_contact(d, f=10.0)
    assert d.step(6.9, 0.010, 0.010) == pytest.approx(10.0)  # 3.1 N down: rejected
    assert d.step(7.1, 0.010, 0.010) == pytest.approx(7.1)  # 2.9 N down: taken


@pytest.mark.parametrize("n_nan, stopped", [(49, False), (50, True)])
def test_a_nan_is_held_for_sensor_timeout_then_stops(n_nan, stopped):
    d = Driver(SafetyConfig(sensor_timeout=0.05))  # 50 samples at 1 kHz
    _in_contact(d)
    for _ in range(n_nan):
        assert d.step(math.nan, 0.010, 0.010) == pytest.approx(5.0)
    assert (d.mode == Mode.STOPPING) is stopped
    if stopped:
        assert d.status[4] == Event.SENSOR_LOST
    else:
        assert d.mode == Mode.HOLD
        d.step(5.0, 0.010, 0.010)
        assert d.mode == Mode.FORCE


def test_a_single_nan_sample_is_a_hold_of_one_period():
    d = Driver()
    _in_contact(d)
    d.step(math.nan, 0.010, 0.010)
    assert d.mode == Mode.HOLD
    d.step(5.0, 0.010, 0.010)
    assert d.mode == Mode.FORCE and d.events()[-2:] == [Event.SENSOR_INVALID,
                                                        Event.SENSOR_BACK]


@pytest.mark.parametrize("fresh, code", [(True, Event.SENSOR_STUCK),
                                         (False, Event.SENSOR_LOST)])
def test_an_unchanging_reading_with_new_samples_is_a_stuck_sensor(fresh, code):
    sf = SafetyConfig(stale_samples=5, sensor_timeout=0.01)
    d = Driver(sf, value_stale_check=True, noise_std=0.05)
    for k in range(30):
        d.step(5.0 + 0.01 * (k % 2), 0.010, 0.010)
    # a dead channel: the same 2 N from now on
    for _ in range(30):
        d.step(2.0, 0.010, 0.010, fresh=fresh)
        if d.mode == Mode.STOPPING:
            break
    assert d.mode == Mode.STOPPING and d.status[4] == code
    if code == Event.SENSOR_STUCK:
        assert describe_event(code, 2.0) == ("sensor stuck: reads 2 N, unchanged while new "
                                             "samples arrive")


def _pressed(d, k=10000.0):
    """Touch down on a 10 kN/m spring and hold 5 N: the supervisor has seen k_s."""
    _touch_down_on(d, 0.0, k=k)
    x = 5.0 / k
    for _ in range(20):
        d.step(5.0, x, x)
    return x


@pytest.mark.parametrize("pressed_to, code", [
    (5.0, Event.IMPLAUSIBLE),  # the position implies 5 N < 35.5 / 2 = 17.75 N
    (17.0, Event.IMPLAUSIBLE),  # 17 N: just below the boundary
    (19.0, Event.FORCE_LIMIT),  # 19 N: just above it, a real force
    (21.0, Event.FORCE_LIMIT),
])
def test_a_jump_above_the_limit_the_position_does_not_imply_is_implausible(pressed_to,
                                                                           code):
    ap = _guarded(contact_confirm_samples=1)
    d = Driver(SafetyConfig(contact_loss_time=0.05), ap, x0=-0.0002, f_d=5.0)
    x2 = _pressed(d)
    for f in np.arange(7.0, pressed_to + 1e-9, 2.0):  # pressed on, readings consistent
        x2 = f / 10000.0
        d.step(float(f), x2, x2)
    # the reading jumps to 35.5 N: with the tool at 5 N (implied 5 N < 35.5 / 2) an
    # implausible reading, at 19 N (implied 19 N) a force beyond the limit
    d.step(35.5, x2, x2)  # a jump: held once
    assert d.mode == Mode.FORCE
    d.step(35.5, x2, x2)
    assert d.mode == Mode.STOPPING and d.status[4] == code
