"""drake_grind.metrics: the shared metric helpers on constructed signals with known answers."""

import numpy as np
import pytest

from drake_grind.metrics import (
    approach_speed,
    first_contact_index,
    line_metrics,
    settling_time,
    window_force_error,
)

F_D = 5.0
DT = 1e-3


def test_approach_speed_is_the_speed_just_before_first_contact():
    t = np.arange(0.0, 1.0, 1e-3)
    v = 0.0125  # m/s (the robot interface's correction limit)
    x = v * t
    force = np.where(x > 0.005, 15000.0 * (x - 0.005), 0.0)
    np.testing.assert_allclose(approach_speed(t, x, force), v, rtol=1e-9)
    # Slowing down before contact: the speed at contact, not the largest one.
    x2 = np.where(t < 0.2, v * t, v * 0.2 + 0.5 * v * (t - 0.2))
    f2 = np.where(x2 > 0.004, 1.0, 0.0)
    np.testing.assert_allclose(approach_speed(t, x2, f2), 0.5 * v, rtol=1e-9)


def test_approach_speed_without_contact_is_none():
    t = np.linspace(0, 1, 11)
    assert approach_speed(t, t, np.zeros(11)) is None


def test_window_force_error_over_a_known_window():
    t = np.arange(10) * 0.1
    f = np.array([0, 0, 4.0, 6.0, 4.0, 6.0, 5.0, 0, 0, 0])
    w = window_force_error(t, f, 5.0, 0.2, 0.65)  # samples 2..6
    assert w["max_N"] == pytest.approx(1.0)
    assert w["rms_N"] == pytest.approx(np.sqrt(4 / 5))
    assert w["mean_force_N"] == pytest.approx(5.0)
    assert window_force_error(t, f, 5.0, 2.0, 3.0) == {"rms_N": None, "max_N": None,
                                                        "mean_force_N": None}


# --- settling_time ------------------------------------------------------------------------

def _staircase():
    """5.6 N (12 % above F_d) until 0.3 s, 5.2 N (4 %) until 0.6 s, then 5.05 N (1 %)."""
    t = np.arange(1000) * DT
    f = np.where(t < 0.3 - DT / 2, 5.6, np.where(t < 0.6 - DT / 2, 5.2, 5.05))
    return t, f


@pytest.mark.parametrize("band, expected", [(0.02, 0.6), (0.05, 0.3), (0.15, 0.0)])
def test_settling_time_is_the_last_band_crossing(band, expected):
    # The band is +-band of F_d: +-2 % enters at 0.6 s, +-5 % at 0.3 s, +-15 % never left.
    t, f = _staircase()
    np.testing.assert_allclose(settling_time(t, f, F_D, band, 0.0), expected, rtol=0,
                               atol=1e-12)
    # Measured from t_start: the same crossing 0.1 s after a later start.
    if expected > 0.1:
        np.testing.assert_allclose(settling_time(t, f, F_D, band, 0.1), expected - 0.1,
                                   rtol=0, atol=1e-9)


def test_settling_time_counts_undershoots_and_re_exits():
    # In the band at 0.1 s, then an undershoot to 4.8 N (-4 %) from 0.4 to 0.5 s: it has
    # not settled until 0.5 s, the last time it came back.
    t = np.arange(1000) * DT
    f = np.where(t < 0.1 - DT / 2, 6.0, F_D)
    f = np.where((t > 0.4 - DT / 2) & (t < 0.5 - DT / 2), 4.8, f)
    np.testing.assert_allclose(settling_time(t, f, F_D, 0.02, 0.0), 0.5, rtol=0, atol=1e-12)
    # Ending outside the band: it did not settle.
    f_end = f.copy()
    f_end[-1] = 4.8
    assert settling_time(t, f_end, F_D, 0.02, 0.0) is None
    # ... unless the excursion is at or after t_end (exclusive), which is outside the window.
    np.testing.assert_allclose(settling_time(t, f_end, F_D, 0.02, 0.0, t_end=t[-1]), 0.5,
                               rtol=0, atol=1e-12)


def test_settling_time_of_a_signal_that_never_leaves_the_band_is_zero():
    t = np.arange(500) * DT
    f = F_D * (1.0 + 0.019 * np.sin(40.0 * t))        # inside +-2 % throughout
    assert settling_time(t, f, F_D, 0.02, 0.0) == 0.0
    # An empty window has no settling time.
    assert settling_time(t, f, F_D, 0.02, 1.0) is None


def test_first_contact_index():
    assert first_contact_index(np.array([0.0, 0.0, 0.2, 1.0])) == 2
    assert first_contact_index(np.array([0.0, 0.2, 1.0]), threshold=0.5) == 2
    assert first_contact_index(np.zeros(4)) is None


# --- line_metrics -------------------------------------------------------------------------

def _line_signal():
    """3 s at 1 ms. Free space until 0.1 s; an impact to 12 N at 0.15 s, down to 5.2 N
    (4 % high) at 0.25 s and held there; at F_d from 0.4 s; a step at 1.5 s that drops the
    force to 3 N (the worst error, an undershoot) and back in the band from 1.8 s. Over
    the RMS windows ([1.0, 1.5) and [2.5, 3.0)) the force alternates F_d + 0.06 N and F_d:
    RMS 0.06 / sqrt(2), mean |error| 0.03 N."""
    t = np.arange(3000) * DT
    k = np.arange(t.size)
    f = np.full(t.size, F_D)
    f[t < 0.1 - DT / 2] = 0.0
    ramp = (t > 0.1 - DT / 2) & (t < 0.4 - DT / 2)
    f[ramp] = np.interp(t[ramp], [0.1, 0.15, 0.25, 0.4], [2.0, 12.0, 5.2, 5.2])
    f[(t > 1.5 - DT / 2) & (t < 1.8 - DT / 2)] = 3.0
    windows = ((t > 1.0 - DT / 2) & (t < 1.5 - DT / 2)) | (t > 2.5 - DT / 2)
    f[windows & (k % 2 == 0)] = F_D + 0.06
    f[-1] = F_D + 0.04               # the last sample: steady-state error -0.04 N
    k_e_hat = np.linspace(2e4, 1.5e4, t.size)
    x_e_hat = np.linspace(0.013, 0.0101, t.size)
    return t, f, k_e_hat, x_e_hat


def test_line_metrics_on_a_constructed_run():
    t, f, k, x = _line_signal()
    m = line_metrics(t, f, k, x, f_d=F_D, band=0.02, step_times=(1.5,), wall_time_s=1.5)
    np.testing.assert_allclose(m["t_first_contact_s"], 0.1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m["peak_force_N"], 12.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m["impact_peak_N"], 12.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m["peak_force_after_step_N"], F_D + 0.06, rtol=0, atol=1e-12)
    # +-2 %: 5.2 N (4 %) is outside, so the contact settles at 0.4 s, 0.3 s after contact.
    np.testing.assert_allclose(m["settling_time_contact_s"], 0.3, rtol=0, atol=1e-9)
    np.testing.assert_allclose(m["settling_time_step_s"], 0.3, rtol=0, atol=1e-9)
    # An RMS, not a mean absolute error (0.03 N), over both windows (the last sample too).
    e = np.r_[np.tile([-0.06, 0.0], 250), np.tile([-0.06, 0.0], 249), -0.06, -0.04]
    np.testing.assert_allclose(m["force_error_rms_N"], np.sqrt(np.mean(e**2)), rtol=1e-12)
    np.testing.assert_allclose(m["force_error_rms_N"], 0.06 / np.sqrt(2), rtol=2e-3)
    np.testing.assert_allclose(m["steady_state_error_N"], -0.04, rtol=0, atol=1e-12)
    assert m["contact_lost"] is False
    np.testing.assert_allclose(m["k_e_hat_final_N_per_m"], 1.5e4, rtol=1e-12)
    np.testing.assert_allclose(m["x_e_hat_final_m"], 0.0101, rtol=1e-12)
    np.testing.assert_allclose(m["real_time_factor"], 3.0 / 1.5, rtol=1e-12)
    assert m["samples"] == 3000


def test_line_metrics_band_is_the_scenario_band():
    t, f, k, x = _line_signal()
    # With +-5 % the 5.2 N after the impact is inside: settled at 0.25 s, 0.15 s after contact.
    m = line_metrics(t, f, k, x, f_d=F_D, band=0.05, step_times=(1.5,))
    np.testing.assert_allclose(m["settling_time_contact_s"], 0.15, rtol=0, atol=1e-9)
    assert m["real_time_factor"] is None and m["wall_time_s"] is None


def test_line_metrics_flags_a_contact_loss():
    t, f, k, x = _line_signal()
    f[2000] = 0.0                     # one sample off the surface after contact
    m = line_metrics(t, f, k, x, f_d=F_D, band=0.02, step_times=(1.5,))
    assert m["contact_lost"] is True
    # Never in contact: nothing to lose, no contact time, no settling.
    m0 = line_metrics(t, np.zeros_like(t), k, x, f_d=F_D, band=0.02)
    assert m0["contact_lost"] is False and m0["t_first_contact_s"] is None
    assert m0["settling_time_contact_s"] is None and m0["peak_force_N"] == 0.0


def test_line_metrics_that_do_not_settle_are_null():
    t, f, k, x = _line_signal()
    f[t > 2.0] = 4.5                  # 10 % low to the end
    m = line_metrics(t, f, k, x, f_d=F_D, band=0.02, step_times=(1.5,))
    assert m["settling_time_step_s"] is None
    np.testing.assert_allclose(m["steady_state_error_N"], 0.5, rtol=0, atol=1e-12)
    # Without a step the contact window runs to the end, where it is outside the band.
    m2 = line_metrics(t, f, k, x, f_d=F_D, band=0.02)
    assert m2["settling_time_contact_s"] is None and m2["settling_time_step_s"] is None
    assert m2["peak_force_after_step_N"] is None


def test_window_force_error_counts_undershoots_by_their_size_and_the_window_is_half_open():
    t = np.arange(6) * 0.5  # 0, 0.5, 1.0, 1.5, 2.0, 2.5
    # inside [0.5, 2.0): 19 N (3 N over), 15 N (1 N under), 16 N; outside: 0 N and 30 N
    f = np.array([0.0, 19.0, 15.0, 16.0, 30.0, 30.0])
    w = window_force_error(t, f, 16.0, 0.5, 2.0)
    assert w["max_N"] == pytest.approx(3.0, abs=1e-12)  # the largest |f_d - f|
    assert w["rms_N"] == pytest.approx(np.sqrt((9.0 + 1.0 + 0.0) / 3.0), rel=1e-12)
    assert w["mean_force_N"] == pytest.approx(50.0 / 3.0, rel=1e-12)
    # an undershoot larger than every overshoot: still its size, not its sign
    w = window_force_error(t, [0.0, 17.0, 12.0, 16.0, 30.0, 30.0], 16.0, 0.5, 2.0)
    assert w["max_N"] == pytest.approx(4.0, abs=1e-12)
    # the window's start is in it, its end is not
    assert window_force_error(t, f, 16.0, 2.0, 2.5)["mean_force_N"] == pytest.approx(30.0)
    assert window_force_error(t, f, 16.0, 0.5, 0.5)["rms_N"] is None


def test_approach_speed_is_taken_at_the_sample_before_contact():
    dt = 0.01
    t = np.arange(8) * dt
    x = t**2  # v = 2 t: a central difference gives it exactly at every inner sample
    force = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 3.0, 4.0])  # first contact: sample 5
    np.testing.assert_allclose(approach_speed(t, x, force), 2 * t[4], rtol=1e-12)  # 0.08
    # a reading equal to the threshold is not contact: contact from sample 6, speed at 5
    np.testing.assert_allclose(approach_speed(t, x, force, threshold=2.0), 2 * t[5],
                               rtol=1e-12)
    # contact at the first sample: its one-sided difference (x1 - x0) / dt
    np.testing.assert_allclose(approach_speed(t, x, np.ones(8)), (x[1] - x[0]) / dt,
                               rtol=1e-12)


def _status_rows(n, stop_at=None, stop=0, value=0.0, retracting=True):
    """Supervisor status rows ``[mode, events, code, value, stop, contact]``: force
    control, then a stop decided at sample ``stop_at`` (mode 5, stopping; 6, stopped)."""
    from drake_grind.systems.safety_supervisor import Mode

    st = np.zeros((n, 6))
    st[:, 0] = Mode.FORCE
    if stop_at is not None:
        st[stop_at:, 0] = Mode.STOPPING if retracting else Mode.STOPPED
        st[stop_at:, 1] = 1
        st[stop_at:, 2:5] = [stop, value, stop]
    return st


def test_a_stop_still_retracting_at_the_end_is_a_stop_not_completed():
    from drake_grind.metrics import safety_metrics
    from drake_grind.systems.safety_supervisor import Event

    t = np.arange(10) * DT
    x = np.zeros(10)
    f = np.full(10, F_D)
    # no stop: the run's word stands
    m = safety_metrics(t, f, x, _status_rows(10), run_status="completed")
    assert m["status"] == "completed"
    # a force-limit stop decided at the 8th sample, the run's end before the retract ended
    st = _status_rows(10, stop_at=8, stop=Event.FORCE_LIMIT, value=25.0)
    m = safety_metrics(t, f, x, st, run_status="completed")
    assert m["status"] == ("stopped: force limit exceeded: measured 25 N "
                           "(still retracting at the end)")
    # ... decided at the last sample (known only from the final status)
    final = (t[-1] + DT, _status_rows(1, stop_at=0, stop=Event.FORCE_LIMIT, value=30.0)[0])
    m = safety_metrics(t, f, x, _status_rows(10), run_status="completed", final=final)
    assert m["status"].startswith("stopped: force limit exceeded: measured 30 N")
    # a run that ended otherwise keeps its own word
    for other in ("stopped: force limit exceeded: measured 25 N", "interrupted at t = 0.009 s"):
        assert safety_metrics(t, f, x, st, run_status=other)["status"] == other
