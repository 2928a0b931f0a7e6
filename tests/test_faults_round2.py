"""The second round's fault kinds, the fault schedule checked against the run, and whether
a run did its work (contact_metrics)."""

import math

import numpy as np
import pytest

from drake_grind.config import FaultConfig, ForceSensorConfig, check_fault_schedule
from drake_grind.faults import FAULT_CLASSES, fault_table
from drake_grind.metrics import contact_metrics
from drake_grind.models.faults import sensor_fault_state
from drake_grind.scenarios import ScenarioError, load_scenario
from drake_grind.systems.force_sensor import ForceSensor

# -- the schedule, checked where the scenario is loaded -----------------------------------


@pytest.mark.parametrize("scenario, start, ok", [
    ("position-step", 2.999, True), ("position-step", 3.0, False),
    ("arm-position-step", 5.0, False)])
def test_a_fault_at_or_after_the_run_end_is_refused_with_its_key(scenario, start, ok):
    sets = ["duration=3.0", f"faults=[{{kind: spike, start: 0.5}}, {{kind: spike, start: "
                            f"{start}}}]"]
    if ok:
        assert load_scenario(scenario, sets).faults[1].start == start
        return
    with pytest.raises(ScenarioError, match=rf"faults\[1\].start = {start:g} s is after the "
                                            r"run's end \(duration 3 s\)"):
        load_scenario(scenario, sets)


def test_the_job_schedule_is_checked_against_its_planned_end():
    faults = [FaultConfig(kind="dropout", start=41.0, duration=0.1)]
    check_fault_schedule(faults, 42.1, what="the planned program end,")
    with pytest.raises(ValueError, match=r"faults\[0\].start = 43 s is after the run's end "
                                         r"\(the planned program end, 42.1 s\)"):
        check_fault_schedule([FaultConfig(kind="dropout", start=43.0, duration=0.1)], 42.1,
                             what="the planned program end,")


@pytest.mark.parametrize("second, ok", [(1.3, True), (1.299, False)])
def test_two_faults_of_one_kind_must_not_overlap(second, ok):
    sets = [f"faults=[{{kind: stale, start: 1.0, duration: 0.3}}, "
            f"{{kind: stale, start: {second}, duration: 0.1}}]"]
    if ok:
        load_scenario("position-step", sets)
        return
    with pytest.raises(ScenarioError, match=r"faults\[1\] \(stale, 1.299 s to 1.399 s\) "
                                            r"overlaps faults\[0\] \(1 s to 1.3 s\)"):
        load_scenario("position-step", sets)


def test_faults_of_different_kinds_may_overlap():
    load_scenario("position-step", ["faults=[{kind: stale, start: 1.0, duration: 0.3}, "
                                    "{kind: bias_drift, start: 1.1, duration: 0.3}]"])


@pytest.mark.parametrize("force_N, ok", [(0.5, True), (0.0, False), (-0.5, False)])
def test_a_noise_fault_needs_a_positive_standard_deviation(force_N, ok):
    sets = [f"faults=[{{kind: noise, start: 0.0, duration: 1.0, force_N: {force_N}}}]"]
    if ok:
        load_scenario("position-step", sets)
        return
    with pytest.raises(ScenarioError,
                       match=r"faults\[0\].force_N must be in \(0.0, 100.0\] N, got "):
        load_scenario("position-step", sets)


# -- what the new kinds do to a sample ------------------------------------------------------

def test_zeros_nan_and_noise_in_the_fault_state():
    faults = [FaultConfig(kind="zeros", start=1.0, duration=0.1),
              FaultConfig(kind="nan", start=2.0, duration=0.1),
              FaultConfig(kind="noise", start=3.0, duration=0.1, force_N=0.3),
              FaultConfig(kind="noise", start=3.05, duration=0.1, force_N=0.4)]
    assert not sensor_fault_state(faults, 0.99).any
    assert sensor_fault_state(faults, 1.0).zeros and not sensor_fault_state(faults, 1.1).zeros
    assert sensor_fault_state(faults, 2.05).nan
    assert sensor_fault_state(faults, 3.0).noise_std_N == pytest.approx(0.3, rel=1e-12)
    # two noises at once add in quadrature
    assert sensor_fault_state(faults, 3.07).noise_std_N == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("kind, reading", [("zeros", 0.0), ("nan", math.nan)])
def test_the_1d_sensor_reads_the_dead_channel_with_new_samples(kind, reading):
    T = 1e-3
    s = ForceSensor(ForceSensorConfig(), period=T,
                    faults=[FaultConfig(kind=kind, start=0.002, duration=0.002)])
    ctx = s.CreateDefaultContext()
    s.get_force_true_input_port().FixValue(ctx, [5.0])
    seen, counter = [], []
    for k in range(6):
        ctx.SetTime(k * T)
        seen.append(s.get_force_measured_output_port().Eval(ctx)[0])
        upd = s.EvalUniquePeriodicDiscreteUpdate(ctx)
        ctx.SetDiscreteState(0, upd.get_vector(0).CopyToVector())
        counter.append(s.get_sample_counter_output_port().Eval(ctx)[0])
    np.testing.assert_array_equal(np.array(seen)[[0, 1, 4, 5]], 5.0)
    np.testing.assert_array_equal(np.array(seen)[[2, 3]], reading)
    np.testing.assert_array_equal(counter, [1, 2, 3, 4, 5, 6])  # new samples throughout


def test_the_new_classes_are_in_the_campaign():
    assert {"noise", "surface_return", "zeros", "nan_sample", "nan", "glitch_up",
            "glitch_down"} <= set(FAULT_CLASSES)
    # the surface-return class is the issue's case: 40 mm away at once, back after 0.7 s
    sr = FaultConfig(**{**FAULT_CLASSES["surface_return"], "start": 1.5})
    assert (sr.kind, sr.distance, sr.speed, sr.end) == ("contact_loss", 0.04, 0.0, 2.2)


def test_the_table_splits_the_outcome_and_its_reason():
    rows = [{"fault": "zeros", "supervisor": True, "peak_true_force_N": 5.2, "bound_N": None,
             "time_above_limit_s": 0.0, "nan": False,
             "outcome": "stopped: sensor reading implausible: 35.5 N",
             "reason": "sensor reading implausible: 35.5 N", "recovery_time_s": None}]
    assert ("| zeros | on | 5.2 | - | 0 | no | stopped | sensor reading implausible: 35.5 N "
            "| - |") in fault_table(rows)


# -- whether the run did its work -----------------------------------------------------------

def _contact(force, grinding=(0.0, 10.0), status="completed", max_out=0.2, peak=None):
    t = np.arange(len(force), dtype=float)
    return contact_metrics(t, np.asarray(force, dtype=float), f_d=5.0, force_limit=22.0,
                           impact_peak=peak, grinding=grinding, max_out_fraction=max_out,
                           run_status=status)


@pytest.mark.parametrize("n_out, status", [(2, "completed"), (3, "incomplete")])
def test_a_run_out_of_contact_too_long_is_incomplete(n_out, status):
    force = [5.0] * (10 - n_out) + [0.0] * n_out  # 10 grinding samples, max 20 % out
    m = _contact(force)
    assert m["out_of_contact_samples"] == n_out
    assert m["contact_time_fraction"] == pytest.approx(1 - n_out / 10, rel=1e-12)
    assert m["status"].startswith(status)
    if status == "incomplete":
        assert m["status"] == ("incomplete: out of contact 30 % of the grinding time (at most "
                               "20 %, safety.max_out_of_contact_fraction)")


def test_a_run_that_never_touched_is_incomplete_and_a_stop_keeps_its_reason():
    assert _contact([0.0] * 5, grinding=None)["status"] == "incomplete: never reached contact"
    m = _contact([0.0] * 5, grinding=None, status="stopped: no contact within 0.03 m")
    assert m["status"] == "stopped: no contact within 0.03 m"
    m = _contact([0.0] * 10, status="stopped: force limit exceeded: measured 30 N")
    assert m["status"].startswith("stopped: force limit")


@pytest.mark.parametrize("peak, pct", [(5.5, 10.0), (4.9, 0.0), (None, None)])
def test_impact_overshoot_and_the_time_above_the_limit(peak, pct):
    m = _contact([5.0, 22.0, 22.5, 30.0, np.nan, 5.0], peak=peak)
    assert m["true_force_peak_N"] == 30.0
    assert m["time_above_force_limit_s"] == pytest.approx(2.0, rel=1e-12)  # 22 N is not above
    if pct is None:
        assert m["impact_overshoot_pct"] is None
    else:
        assert m["impact_overshoot_pct"] == pytest.approx(pct, abs=1e-9)
