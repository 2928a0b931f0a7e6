"""The supervisor's rise-rate check and its zero-reading ("sensor stuck (reads zero)")
check, at their boundary values and in both directions; the compensator's zero flag."""

import math

import numpy as np
import pytest

from drake_grind.config import SafetyConfig
from drake_grind.models.gravity import ToolGravityModel
from drake_grind.systems.gravity_compensator import GravityCompensator
from drake_grind.systems.safety_supervisor import (
    RATE_SUSTAINED,
    Event,
    Mode,
    describe_event,
)
from tests.systems.test_safety_supervisor import Driver, T, _in_contact

# -- the slope and its threshold (closed forms) -----------------------------------------


def test_the_supervisor_uses_the_noise_threshold():
    sigma_r = 0.5 * math.sqrt(12.0 / 990.0) / T  # n = 10 (a window of 20)
    d = Driver(noise_std=0.5)
    np.testing.assert_allclose(d.sup.rate_threshold, 5.0 * sigma_r, rtol=1e-12)
    assert Driver().sup.rate_threshold == 100.0  # an ideal sensor: the floor


def test_the_window_is_checked_where_it_is_configured():
    for n in (3, 2, 1002):
        with pytest.raises(ValueError, match=r"safety.force_rate_window must be"):
            SafetyConfig(force_rate_window=n).validate()
    with pytest.raises(ValueError, match=r"safety.reaction_time"):
        SafetyConfig(reaction_time=0.0).validate()
    with pytest.raises(ValueError, match=r"safety.force_rate_floor"):
        SafetyConfig(force_rate_floor=-1.0).validate()


# -- the rate check ---------------------------------------------------------------------

def _ramp(d, rate, f0=5.0, n=400, x=0.010, until=None):
    """Feed f0 + rate T k, k = 1..n (or until the supervisor leaves force control);
    returns the forces fed."""
    fed = []
    for k in range(1, n + 1):
        f = f0 + rate * T * k
        if until is not None and f >= until:
            break
        d.step(f, x, x)
        fed.append(f)
        if d.mode != Mode.FORCE:
            break
    return fed


@pytest.mark.parametrize("rate, fires", [(99.0, False), (101.0, True)])
def test_a_rise_just_above_the_floor_stops_only_above_it(rate, fires):
    d = Driver()
    _in_contact(d)
    fed = _ramp(d, rate, until=21.9)  # up to just under the limit
    if fires:
        assert d.mode == Mode.STOPPING and d.status[4] == Event.FORCE_RATE
        # where f + r reaction_time first passes the limit (r = 101 N/s: 18.97 N)
        np.testing.assert_allclose(fed[-1], 22.0 - rate * 0.03, atol=rate * T)
        assert fed[-1] + rate * 0.03 > 22.0 > fed[-2] + rate * 0.03
        np.testing.assert_allclose(d.status[3], rate, rtol=1e-6)  # the event's rate
        assert describe_event(Event.FORCE_RATE, d.status[3]) == \
            "force rising faster than the controller can follow: 101 N/s"
    else:
        assert d.mode == Mode.FORCE and Event.FORCE_RATE not in d.events()


@pytest.mark.parametrize("reaction, fires", [(0.029, False), (0.031, True)])
def test_the_prediction_boundary(reaction, fires):
    # 200 N/s up to 16 N and held: f + r t_react = 16 + 200 t_react against 22 N
    d = Driver(SafetyConfig(reaction_time=reaction))
    _in_contact(d)
    _ramp(d, 200.0, until=16.05)
    assert (d.mode == Mode.STOPPING) is fires
    assert (Event.FORCE_RATE in d.events()) is fires


def test_a_fall_never_stops():
    d = Driver()
    _in_contact(d, f=21.0)
    for k in range(1, 9):  # 21 N down to 5 N at 2000 N/s
        d.step(21.0 - 2.0 * k, 0.010, 0.010)
    assert d.mode == Mode.FORCE and Event.FORCE_RATE not in d.events()


def test_a_one_sample_jump_is_not_a_rate():
    # the paper's position step: 15 N in one sample, then the controller brings it back
    d = Driver(SafetyConfig(spike_step=20.0))
    _in_contact(d)
    for k in range(60):
        d.step(20.0 - 0.25 * k if k else 20.0, 0.010, 0.010)
    assert d.mode == Mode.FORCE and Event.FORCE_RATE not in d.events()


@pytest.mark.parametrize("braked, fires", [(True, False), (False, True)])
def test_an_impact_the_controller_brakes_does_not_stop(braked, fires):
    # from free space: 0.5 ms contact ramps to 20 N, braked as exp(-t / 8 ms) (the newer
    # half's slope 0.29 of the older's, below RATE_SUSTAINED), or not braked (1875 N/s on)
    assert RATE_SUSTAINED > math.exp(-10 / 8)
    d = Driver()
    for k in range(60):
        f = 20.0 * (1.0 - math.exp(-k / 8.0)) if braked else 20.0 * k / 8.0 * 0.12
        if f > 21.9:
            break
        d.step(f, 0.010, 0.010)
    assert (Event.FORCE_RATE in d.events()) is fires


def _contact(d, n=30, f=5.0):
    """In contact at about ``f``, every reading different (a sensor with noise)."""
    for k in range(n):
        d.step(f + 1e-6 * k, 0.010, 0.010)
    assert d.mode == Mode.FORCE and d.status[5] == 1.0


def test_noise_alone_does_not_stop_at_16_n():
    rng = np.random.default_rng(18)
    d = Driver(noise_std=0.5, value_stale_check=True)
    _contact(d, f=16.0)
    for v in 16.0 + 0.5 * rng.standard_normal(3000):
        d.step(float(v), 0.010, 0.010)
    assert d.mode == Mode.FORCE and Event.FORCE_RATE not in d.events()


@pytest.mark.parametrize("gap, fires", [(True, False), (False, True)])
def test_the_window_restarts_below_contact(gap, fires):
    # samples under the contact threshold (1 N) are not part of the window: 19 rising
    # samples, one at 0.5 N, 19 more: never a full window of contact (without the gap:
    # a full one, and 400 N/s from 12 N predicts the limit)
    d = Driver(SafetyConfig(spike_step=100.0))
    _in_contact(d)
    for _ in range(2):
        if gap:
            d.step(0.5, 0.010, 0.010)
        _ramp(d, 400.0, f0=12.0 - 0.4 * (not gap), n=19)
    assert (Event.FORCE_RATE in d.events()) is fires


def test_no_rate_check_with_a_zero_window():
    d = Driver(SafetyConfig(force_rate_window=0))
    _in_contact(d)
    _ramp(d, 500.0, until=21.9)
    assert d.mode == Mode.FORCE and d.sup.rate_threshold == math.inf


def test_a_rate_stop_retracts_at_least_at_retract_speed():
    d = Driver()
    _in_contact(d)
    _ramp(d, 500.0, until=21.9)
    assert d.status[4] == Event.FORCE_RATE
    x0 = 0.010
    # no secant stiffness in the controller's approach: the configured retract speed
    assert d.command(x0) == pytest.approx(x0 - d.sup.approach.retract_speed * T, abs=1e-12)


# -- a zero raw reading --------------------------------------------------------------------

def _zero_step(d, f, flag):
    d.sup.get_sensor_zero_input_port().FixValue(d.ctx, [flag])
    d.step(f, 0.010, 0.010)


@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_a_zero_raw_reading_holds_then_stops_as_stuck(noise):
    d = Driver(noise_std=noise, value_stale_check=noise > 0)
    _contact(d)
    n = round(d.sup.safety.sensor_timeout / T)  # 50 samples held
    for k in range(n - 1):
        _zero_step(d, 35.5 + 1e-4 * k, 1.0)  # the weight, compensated: moves with the pose
        assert d.mode == Mode.HOLD and d.engaged == 0.0
    assert d.status[2] == Event.SENSOR_ZERO
    _zero_step(d, 35.5, 1.0)
    assert d.mode == Mode.STOPPING and d.status[4] == Event.SENSOR_ZERO_STUCK
    assert describe_event(d.status[4], d.status[3]) == "sensor stuck (reads zero for 0.05 s)"


def test_a_zero_reading_that_ends_in_time_resumes():
    d = Driver()
    _in_contact(d)
    for _ in range(10):
        _zero_step(d, 35.5, 1.0)
    assert d.mode == Mode.HOLD
    _zero_step(d, 5.0, 0.0)
    assert d.mode == Mode.FORCE and Event.SENSOR_BACK in d.events()


def test_the_same_reading_without_the_flag_is_not_stuck():
    # the compensated 35.5 N with a raw wrench that is not zero: a jump beyond the limit
    # (held once, then stopped as before), not a zero reading
    d = Driver()
    _in_contact(d)
    for _ in range(3):
        _zero_step(d, 35.5, 0.0)
    assert d.status[4] in (Event.FORCE_LIMIT, Event.IMPLAUSIBLE)
    assert Event.SENSOR_ZERO not in d.events()


# -- the compensator's flag ---------------------------------------------------------------

@pytest.mark.parametrize("wrench, flag", [
    ([0.0] * 6, 1.0),
    ([0.0, 0.0, 0.0, 0.0, 0.0, 1e-12], 0.0),  # one channel reads: not dead
    ([0.0, 0.0, -34.3, 0.0, 0.0, 0.0], 0.0),
    ([math.nan] * 6, 0.0),  # a NaN is the non-finite check's
])
def test_the_compensator_flags_an_all_zero_raw_wrench(wrench, flag):
    comp = GravityCompensator(ToolGravityModel(weight=34.3, com_S=(0.0, 0.0, 0.1)))
    ctx = comp.CreateDefaultContext()
    comp.get_wrench_measured_input_port().FixValue(ctx, wrench)
    comp.get_sensor_abc_input_port().FixValue(ctx, [0.0, 0.0, math.pi])
    assert comp.get_sensor_zero_output_port().Eval(ctx)[0] == flag


def test_no_tool_model_no_zero_flag():
    comp = GravityCompensator(None)
    ctx = comp.CreateDefaultContext()
    comp.get_wrench_measured_input_port().FixValue(ctx, [0.0] * 6)
    comp.get_sensor_abc_input_port().FixValue(ctx, [0.0, 0.0, 0.0])
    assert comp.get_sensor_zero_output_port().Eval(ctx)[0] == 0.0


@pytest.mark.parametrize("rate", [500.0, 300.0])
def test_a_rate_stop_retracts_faster_than_the_surface_comes(rate):
    # contact at 5 N at 10 mm, then 11.5 N at 10.4 mm: k_s = 6.5 / 0.0004 = 16250 N/m; the
    # tool held there while the force rises at `rate`: the surface comes at rate / k_s
    d = Driver(SafetyConfig(spike_step=100.0))
    _in_contact(d)
    x = 0.0104
    d.step(11.5, x, x)
    f = 11.5
    while d.mode == Mode.FORCE and f < 21.9:
        f += rate * T
        d.step(f, x, x)
    assert d.status[4] == Event.FORCE_RATE
    v = max(d.sup.approach.retract_speed, d.status[3] / 16250.0)  # 30.8 or 25 mm/s
    assert bool(v > d.sup.approach.retract_speed) is (rate == 500.0)
    np.testing.assert_allclose(d.command(x), x - v * T, rtol=0, atol=1e-9 * T)
