"""drake_grind.metrics: the shared metric helpers on constructed signals with known answers."""

import numpy as np
import pytest

from drake_grind.metrics import approach_speed, window_force_error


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
