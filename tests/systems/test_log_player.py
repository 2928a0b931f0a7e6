"""LogPlayer: the latest sample at or before t (zero-order hold), its row as the counter."""

import numpy as np
import pytest

from drake_grind.systems.log_player import LogPlayer


def _at(player, t, port):
    ctx = player.CreateDefaultContext()
    ctx.SetTime(t)
    return player.GetOutputPort(port).Eval(ctx)


def test_holds_each_sample_until_the_next():
    t = np.array([0.0, 0.001, 0.002, 0.004])
    v = np.array([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0], [4.0, 40.0]])
    p = LogPlayer(t, {"v": v, "s": v[:, 0]})
    np.testing.assert_array_equal(_at(p, 0.0, "v"), [1.0, 10.0])
    np.testing.assert_array_equal(_at(p, 0.0015, "v"), [2.0, 20.0])
    np.testing.assert_array_equal(_at(p, 0.0039, "s"), [3.0])  # the gap: still row 2
    np.testing.assert_array_equal(_at(p, 0.004, "s"), [4.0])
    np.testing.assert_array_equal(_at(p, 10.0, "s"), [4.0])  # after the end: the last
    np.testing.assert_array_equal(_at(p, -1.0, "s"), [1.0])  # before the start: the first
    np.testing.assert_array_equal(_at(p, 0.0039, "sample_counter"), [2.0])


def test_a_stamp_rounded_below_the_sample_time_still_counts():
    """t = k T computed by the simulator vs stamps rounded to ns: within 1e-6 of the spacing."""
    T = 1e-3
    t = np.arange(5) * T
    t[3] -= 3e-10  # a stamp 0.3 ns early
    t[2] += 3e-10  # ... and one late
    p = LogPlayer(t, {"s": np.arange(5.0)})
    np.testing.assert_array_equal(_at(p, 3 * T, "s"), [3.0])
    np.testing.assert_array_equal(_at(p, 2 * T, "s"), [2.0])
    np.testing.assert_array_equal(_at(p, 2 * T - 2e-9, "s"), [1.0])  # 2 ns early: not yet


def test_times_must_increase():
    with pytest.raises(ValueError, match=r"strictly increasing"):
        LogPlayer([0.0, 0.001, 0.001], {"s": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match=r"N >= 2"):
        LogPlayer([0.0], {"s": [1.0]})
