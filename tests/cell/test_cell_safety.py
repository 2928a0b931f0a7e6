"""Safety through the arm: the guarded approach, a fault, a Drake failure kept as an error."""

import numpy as np
import pytest

from drake_grind.cell.simulation import simulate_cell
from drake_grind.faults import fault_row, fault_scenario
from drake_grind.metrics import safety_events
from drake_grind.scenarios import load_scenario
from drake_grind.systems.safety_supervisor import Event

ARM = ["compensation.mode=model", "surface.x_e_steps=[]"]


def test_guarded_approach_through_the_arm_at_the_approach_speed():
    sc = load_scenario("arm-position-step", ARM + ["duration=2.0"])
    r = simulate_cell(sc)
    m = r.metrics
    assert m["status"] == "completed"
    # 10 mm stand-off: 9 mm at 10 mm/s, the last 1 mm at 2 mm/s: contact after 1.4 s,
    # never faster than the interface allows
    assert m["t_first_contact_s"] == pytest.approx(0.9 + 0.5, abs=0.02)
    assert m["approach_speed_max_mm_per_s"] <= 12.5
    assert m["approach_speed_max_mm_per_s"] == pytest.approx(10.0, rel=0.15)
    # the touch-down hands over at 0.9 F_d and the hand-over is bumpless: the impact
    # stays within 10 % of F_d = 5 N
    assert m["impact_peak_N"] == pytest.approx(5.0, rel=0.10)
    assert m["impact_overshoot_pct"] <= 10.0
    assert m["t_handover_s"] > m["t_first_contact_s"]
    assert m["contact_time_fraction"] == 1.0 and m["out_of_contact_samples"] == 0
    # no start-up transient of the compensated force in free space (noise-free sensor)
    before = r.t < m["t_first_contact_s"]
    assert np.abs(r.force_measured[before]).max() < 0.01


def test_contact_loss_through_the_arm_reapproaches_and_recovers():
    base = load_scenario("arm-position-step", ARM)
    sc = fault_scenario(base, "contact_loss", supervisor=True, t_fault=2.0)
    r = simulate_cell(sc)
    row = fault_row("contact_loss", sc, r)
    # 2 mm away and back at 10 mm/s: out of contact about 0.35 s of the 3.6 s from the
    # first contact to the end; the run says "completed" only within 10 % of it
    frac = r.metrics["contact_time_fraction"]
    assert 0.85 < frac < 0.95 and not row["nan"]
    if frac >= 0.9:
        assert row["outcome"] == "completed"
    else:
        assert row["outcome"].startswith("incomplete: out of contact")
    assert row["peak_true_force_N"] <= 22.0
    assert row["recovery_time_s"] is not None and row["recovery_time_s"] < 1.0
    events = [e["event"] for e in safety_events(r.t, r.status)]
    assert Event.CONTACT_LOST in events
    assert events.count(Event.CONTACT) >= 2  # first contact and the re-approach


def test_a_failure_inside_drake_is_kept_as_a_clear_error_with_the_partial_run():
    # Without the supervisor, gains x1e5 drive the estimate to infinity: the robot
    # interface refuses the non-finite correction; the run keeps what it had computed.
    sc = load_scenario("arm-position-step", ARM + [
        "duration=1.5", "safety.enabled=false", "approach.mode=controller",
        "controller.adaptation.r1=1e6", "controller.adaptation.r2=2e6"])
    r = simulate_cell(sc)
    assert not r.completed
    assert r.metrics["status"].startswith("failed at t = ")
    assert "correction is not finite" in r.metrics["status"]
    assert 0.5 < r.t[-1] < 1.5 and r.t.size > 500
