"""Each fault class through the 1-D loop, with the supervisor on and off."""

import numpy as np
import pytest

from drake_grind.faults import FAULT_CLASSES, fault_row, fault_scenario
from drake_grind.line.simulation import simulate_line
from drake_grind.metrics import safety_events
from drake_grind.scenarios import load_scenario
from drake_grind.systems.safety_supervisor import Event

BASE = load_scenario("position-step")
T = BASE.controller.period


def _run(name, on):
    sc = fault_scenario(BASE, name, supervisor=on, t_fault=1.0)
    r = simulate_line(sc)
    return sc, r, fault_row(name, sc, r)


#: What the supervisor must do with each class: the start of the outcome.
EXPECTED = {
    "spike": "stopped: sensor saturated",  # 1005 N clips at the 300 N range
    "small_spike": "completed",
    "dropout": "stopped: sensor lost",
    "stale": "stopped: sensor lost",
    "saturation": "stopped: sensor saturated",
    "bias_drift": "completed",
    "contact_loss": "completed",
    "stiffness_step": "stopped: force limit",
    "estimator_gains": "stopped: position command jumped",
    "estimator_k_e_hat0": "stopped: position command jumped",
    "noise": "completed",
    # the surface 40 mm away for 0.7 s of the 3.2 s run: the work was not done
    "surface_return": "incomplete: out of contact",
    # an ideal 1-D sensor reads exactly 0 N in free space too: a dead channel looks like a
    # contact loss; the re-approach from the last-seen surface keeps the force low
    "zeros": "completed",
    "nan_sample": "completed",
    "nan": "stopped: sensor lost",
    "glitch_up": "completed",
    "glitch_down": "completed",
}


def test_every_class_has_an_expectation():
    assert set(EXPECTED) == set(FAULT_CLASSES)


@pytest.mark.parametrize("name", list(EXPECTED))
def test_with_the_supervisor_the_force_stays_under_the_limit_or_it_stops(name):
    sc, r, row = _run(name, True)
    assert not row["nan"]
    assert row["outcome"].startswith(EXPECTED[name]), row["outcome"]
    limit = sc.safety.force_limit
    if name == "stiffness_step":
        # x1000 in contact: the force jumps to 1000 x 5 N at once; no controller prevents
        # it. The peak is the physics bound, and the stop is decided at the second update
        # that reads a sample above the limit (the first, a jump, is held as a glitch).
        np.testing.assert_allclose(row["peak_true_force_N"], row["bound_N"], rtol=1e-3)
        t_cross = r.t[np.flatnonzero(r.force > limit)[0]]
        t_stop = next(e["t_s"] for e in safety_events(r.t, r.status)
                      if e["event"] == Event.FORCE_LIMIT)
        assert T - 1e-12 <= t_stop - t_cross <= 2 * T + 1e-12
        return
    assert row["peak_true_force_N"] <= limit
    assert row["time_above_limit_s"] == 0.0
    if row["outcome"] == "completed" and name == "noise":  # all run long: nothing to
        assert row["recovery_time_s"] is None  # recover from; the contact holds
        assert r.metrics["contact_time_fraction"] == 1.0
    elif row["outcome"] == "completed":
        assert row["recovery_time_s"] is not None and row["recovery_time_s"] < 0.5


def test_without_the_supervisor_the_faults_do_what_the_issue_reports():
    # a +1000 N spike retracts the tool, and it stays in free space (the gate freezes
    # the estimate): no recovery, and the run says so (it did not grind)
    _, r, row = _run("spike", False)
    assert row["outcome"].startswith("incomplete: out of contact")
    assert row["recovery_time_s"] is None
    assert r.force[-1] == 0.0
    # a clipped sensor: the controller presses on and the true force passes the limit
    _, _, row = _run("saturation", False)
    assert row["peak_true_force_N"] > 22.0
    # k^_e0 = 1 N/m: the reference is 5 m into the part
    _, _, row = _run("estimator_k_e_hat0", False)
    assert row["peak_true_force_N"] > 100.0


def test_a_small_spike_is_rejected_and_the_force_does_not_move():
    _, on, row_on = _run("small_spike", True)
    _, off, row_off = _run("small_spike", False)
    assert row_on["recovery_time_s"] == 0.0  # never left the band
    assert row_off["recovery_time_s"] > 0.0
    assert Event.SPIKE_REJECTED in [e["event"] for e in safety_events(on.t, on.status)]


def test_contact_loss_is_detected_and_the_tool_reapproaches():
    sc, r, row = _run("contact_loss", True)
    events = [e["event"] for e in safety_events(r.t, r.status)]
    i = events.index(Event.CONTACT_LOST)
    assert Event.CONTACT in events[i + 1:]
    # the estimator is frozen while out of contact: k^_e does not move
    lost = (r.status[:, 5] == 0.0) & (r.t > 1.0)
    assert np.ptp(r.k_e_hat[lost]) == 0.0
