"""The batched 1-D engine against the Drake diagram and the plain-Python reference, set by
set and sample by sample, and its checks of what it cannot model."""

import math
import warnings

import numpy as np
import pytest

from drake_grind.line.batch import LineBatch, resolved_kinds, simulate_line_batch
from drake_grind.line.reference import simulate_line_reference
from drake_grind.line.simulation import simulate_line
from drake_grind.scenarios import load_scenario, scenario_to_yaml

RTOL = 1e-12  # relative, sample by sample (the engine is bit-identical in practice)
SIGNALS = ("force", "position", "command", "reference", "k_e_hat", "x_e_hat", "k_e", "x_e",
           "force_measured")
TIMING = ("wall_time_s", "real_time_factor")

#: Each set: what it changes from the base (position-step, 1 s). The first six run without
#: the supervisor (the reference's loop); the rest with it, including every intervention.
SETS = {
    "ideal-corrected": {"safety.enabled": False},
    "ideal-printed": {"safety.enabled": False, "controller.discretisation": "printed"},
    "delay-corrected": {"safety.enabled": False, "robot.model": "delay",
                        "robot.delay_samples": 3},
    "delay-printed": {"safety.enabled": False, "robot.model": "delay",
                      "robot.delay_samples": 2, "controller.discretisation": "printed"},
    "second_order-corrected": {"safety.enabled": False, "robot.model": "second_order"},
    "second_order-printed": {"safety.enabled": False, "robot.model": "second_order",
                             "controller.discretisation": "printed"},
    # with the supervisor, as the scenario configures it
    "sup-ideal-corrected": {},
    "sup-ideal-printed (command step stop)": {"controller.discretisation": "printed"},
    "sup-delay-corrected": {"robot.model": "delay", "robot.delay_samples": 3},
    "sup-delay-printed": {"robot.model": "delay", "robot.delay_samples": 2,
                          "controller.discretisation": "printed"},
    "sup-second_order-corrected (force limit stop)": {"robot.model": "second_order"},
    "sup-second_order-printed": {"robot.model": "second_order",
                                 "controller.discretisation": "printed"},
    "force limit stop, stiff part": {"environment.k_e": 2e5},
    "spike rejected, then taken as real": {"safety.spike_step": 3.0,
                                           "environment.x_e_steps[0].time": 0.6},
    "contact lost, re-approach": {"environment.x_e_steps[0].time": 0.5,
                                  "environment.x_e_steps[0].value": 0.014},
    "retract at the end": {"approach.retract": True, "duration": 1.6},
    "surface goes away: re-approach from where it was seen": {"environment.x_e_steps[0].time": 0.4,
                                         "environment.x_e_steps[0].value": 0.05,
                                         "duration": 1.0},
    "one-sample glitch above the limit (stiff part)": {"environment.k_e": 2e6,
                                                       "robot.x0": 0.0099},
    "static start, plain impedance": {"controller.initialisation": "static",
                                      "controller.adaptation.enabled": False},
    "ungated, damped contact, 0.5 ms": {"controller.adaptation.gate_on_contact": False,
                                        "environment.b_e": 50.0, "controller.period": 5e-4,
                                        "robot.x0": 0.009},
    "non-finite reading: hold, sensor lost": {"environment.k_e": 1e308,
                                              "environment.x_e": -2.0},
    "non-finite reading, no supervisor: failed": {"environment.k_e": 1e308,
                                                  "environment.x_e": -2.0,
                                                  "safety.enabled": False},
}
REFERENCE_SETS = [name for name, ch in SETS.items() if ch.get("safety.enabled") is False
                  and "failed" not in name]


def _batch() -> LineBatch:
    base = load_scenario("position-step", ["duration=1.0"])
    keys = sorted({k for ch in SETS.values() for k in ch})
    probe = LineBatch(base, {})
    values = {k: [ch.get(k, probe.column(k)[0].item() if hasattr(probe.column(k)[0], "item")
                         else probe.column(k)[0]) for ch in SETS.values()] for k in keys}
    return LineBatch(base, values)


@pytest.fixture(scope="module")
def runs():
    batch = _batch()
    result = simulate_line_batch(batch, traces=True)
    with warnings.catch_warnings():  # k_e = 1e308 overflows the spring's force on purpose
        warnings.filterwarnings("ignore", "overflow encountered", RuntimeWarning)
        drake = {name: simulate_line(batch.scenario(i)) for i, name in enumerate(SETS)}
    return batch, result, drake


def _assert_traces(trace, other, err):
    for name in SIGNALS:
        np.testing.assert_allclose(trace[name], other[name], rtol=RTOL, atol=0,
                                   err_msg=f"{err}: {name}")


def _assert_metrics(mine, theirs, err):
    assert set(mine) == set(theirs), err
    for key, value in theirs.items():
        if key in TIMING:
            continue
        got = mine[key]
        if isinstance(value, float) and isinstance(got, float):
            np.testing.assert_allclose(got, value, rtol=RTOL, atol=0, err_msg=f"{err}: {key}")
        elif key == "safety_event_log":
            assert [(e["event"], e["message"]) for e in got] == \
                [(e["event"], e["message"]) for e in value], f"{err}: {key}"
            np.testing.assert_allclose([e["t_s"] for e in got], [e["t_s"] for e in value],
                                       rtol=RTOL, atol=0, err_msg=f"{err}: event times")
        else:
            assert got == value, f"{err}: {key}: {got!r} != {value!r}"


@pytest.mark.parametrize("name", list(SETS))
def test_batch_equals_drake_sample_by_sample(runs, name):
    batch, result, drake = runs
    i = list(SETS).index(name)
    d = drake[name]
    trace = result.trace(i)
    assert result.lengths[i] == d.t.size, name
    np.testing.assert_array_equal(trace["t"], d.t)
    _assert_traces(trace, {s: getattr(d, s) for s in SIGNALS}, name)
    if d.status is not None:
        np.testing.assert_allclose(trace["status"], d.status, rtol=RTOL, atol=0)
    _assert_metrics(result.metrics(i), d.metrics, name)


@pytest.mark.parametrize("name", REFERENCE_SETS)
def test_batch_equals_reference(runs, name):
    batch, result, _ = runs
    i = list(SETS).index(name)
    ref = simulate_line_reference(batch.scenario(i))
    trace = result.trace(i)
    np.testing.assert_array_equal(trace["t"], ref["t"])
    _assert_traces(trace, {**ref, "force_measured": ref["force"]}, name)


def test_the_sets_reach_what_they_are_named_after(runs):
    """The intervention cases really intervene (else the equality above proves less)."""
    _, result, _ = runs
    status = dict(zip(SETS, result.columns["status"], strict=True))
    events = {name: {e["event"] for e in log}
              for name, log in zip(SETS, result.columns["safety_event_log"], strict=True)}
    assert status["sup-ideal-printed (command step stop)"].startswith(
        "stopped: position command jumped")
    assert status["force limit stop, stiff part"].startswith("stopped: force limit")
    assert status["sup-second_order-corrected (force limit stop)"].startswith(
        "stopped: force limit")
    assert {4, 16} <= events["spike rejected, then taken as real"]  # rejected, accepted
    assert {3, 1} <= events["contact lost, re-approach"]
    assert {14, 15} <= events["retract at the end"]
    assert status["retract at the end"] == "completed"
    # the surface 40 mm away from 0.4 s: lost, re-approached from where it was last seen,
    # and the run did not do its work
    assert {3, 1} <= events["surface goes away: re-approach from where it was seen"]
    assert status["surface goes away: re-approach from where it was seen"].startswith(
        "incomplete: out of contact")
    # 2e6 N/m: the impact rises by more than spike_step in one sample past the limit:
    # held once (4), then the stop
    glitch = "one-sample glitch above the limit (stiff part)"
    assert 4 in events[glitch] and status[glitch].startswith("stopped: force limit")
    assert status["non-finite reading: hold, sensor lost"] == \
        "stopped: sensor lost (not valid for 0.05 s)"
    assert status["non-finite reading, no supervisor: failed"].startswith(
        "failed at t = 0.000 s: input 'force_measured' is inf")
    assert result.lengths[list(SETS).index("retract at the end")] > 1601


def test_heterogeneous_sets_equal_the_same_sets_alone(runs):
    """Grouping and chunking change nothing: a set run alone gives the same samples."""
    batch, result, _ = runs
    for i in (2, 10, 15):
        alone = simulate_line_batch(LineBatch(batch.scenario(i), {}), traces=True)
        np.testing.assert_array_equal(alone.trace(0)["force"], result.trace(i)["force"])
    small = simulate_line_batch(batch, chunk_size=3)
    for key in ("settling_time_contact_s", "impact_peak_N", "force_error_rms_N"):
        np.testing.assert_array_equal(small.columns[key], result.columns[key])


def test_schedules_and_periods_vary_per_set():
    base = load_scenario("stiffness-step", ["duration=1.2"])
    batch = LineBatch(base, {"environment.k_e_steps[0].time": [0.6, 0.9],
                             "environment.k_e_steps[0].value": [1e4, 2.5e4],
                             "controller.period": [1e-3, 2e-3]})
    result = simulate_line_batch(batch)
    for i in range(2):
        d = simulate_line(batch.scenario(i))
        _assert_metrics(result.metrics(i), d.metrics, f"set {i}")
    assert result.metrics(0)["samples"] == 1201
    assert result.columns["status"][1].startswith("stopped: force limit")  # 2 ms: harder


def test_scenario_of_a_set_is_the_base_with_its_values():
    base = load_scenario("position-step")
    batch = LineBatch(base, {"controller.f_d": [6, 8.5], "robot.model": ["ideal", "delay"],
                             "environment.x_e_steps[0].value": [0.009, 0.0095]})
    expected = load_scenario("position-step", ["controller.f_d=8.5", "robot.model=delay",
                                               "environment.x_e_steps=[{time: 2.5, "
                                               "value: 0.0095}]"])
    assert scenario_to_yaml(batch.scenario(1)) == scenario_to_yaml(expected)
    assert batch.column("controller.f_d").dtype == float
    assert batch.size == 2


def test_validation_names_the_key_and_the_first_offending_set():
    base = load_scenario("position-step", ["duration=0.2"])
    bad = LineBatch(base, {"controller.impedance.m_d": [3.0, 2.0, -1.0, -2.0]})
    with pytest.raises(ValueError, match=r"set 2 \(controller.impedance.m_d=-1.0\): "
                                         r"controller.impedance.m_d must be > 0 kg"):
        simulate_line_batch(bad)
    cross = LineBatch(base, {"controller.adaptation.k_e_min": [100.0, 3e4]})
    with pytest.raises(ValueError, match=r"set 1 .*k_e_hat0 must be >= .*k_e_min"):
        cross.validate()
    nyquist = LineBatch(base, {"robot.model": ["second_order"] * 2,
                               "robot.bandwidth_hz": [20.0, 600.0]})
    with pytest.raises(ValueError, match=r"set 1 .*robot.bandwidth_hz must be below the "
                                         r"Nyquist"):
        nyquist.validate()
    guarded = LineBatch(base, {"approach.mode": ["guarded", "controller"],
                               "safety.enabled": [False, False]})
    with pytest.raises(ValueError, match=r"set 0 .*approach.mode 'guarded' needs the "
                                         r"safety supervisor"):
        guarded.validate()


@pytest.mark.parametrize("values, match", [
    ({"controller.impedance.k_dd": [1.0]}, r"unknown key 'controller.impedance.k_dd'"),
    ({"controller.impedance": [1.0]}, r"names a mapping, not a single value"),
    ({"environment.x_e_steps[3].value": [0.01]}, r"the list has 1 item\(s\), no \[3\]"),
    ({"controller.f_d": ["five", 5.0]}, r"set 0: controller.f_d: expected float"),
    ({"robot.delay_samples": [1.5]}, r"set 0: robot.delay_samples: expected int"),
    ({"controller.f_d": [5.0, 6.0], "controller.x_d": [0.01]}, r"1 values, but the other"),
])
def test_bad_keys_and_values_are_one_clear_error(values, match):
    with pytest.raises(ValueError, match=match):
        LineBatch(load_scenario("position-step"), values)


@pytest.mark.parametrize("overrides, values, match", [
    (["sensor.force_noise_std_N=0.05"], {}, r"sensor.force_noise_std_N = 0.05 in set 0: .*"
                                            r"ideal force sensor only.*--engine drake"),
    ([], {"sensor.force_bias_N": [0.0, 0.2]}, r"sensor.force_bias_N = 0.2 in set 1"),
    (["faults=[{kind: spike, start: 0.1}]"], {}, r"faults: injected faults are not "
                                                 r"modelled.*--engine drake"),
    ([], {"controller.kind": ["fixed", "rls"]}, r"controller.kind = 'rls' in set 1: not "
                                                r"modelled by the batch engine"),
    ([], {"approach.mode": ["controller", "guarded"]},
     r"approach.mode = 'guarded' in set 1: the supervisor's two-stage touch-down is not "
     r"modelled by the batch engine.*--engine drake"),
    (["controller.kind=pi-force"], {}, r"controller.kind = 'pi-force' in set 0"),
    ([], {"safety.force_rate_window": [20, 0]},
     r"safety.force_rate_window = 0 in set 1 and 20 in set 0: the batch engine needs one "
     r"rise-rate window"),
])
def test_what_the_batch_does_not_model_is_refused(overrides, values, match):
    batch = LineBatch(load_scenario("position-step", overrides), values)
    with pytest.raises(ValueError, match=match):
        simulate_line_batch(batch)


def test_the_law_of_each_set_is_its_resolved_kind():
    # auto resolves by adaptation.enabled (null: the paper's law), as ControllerConfig does
    values = {"controller.kind": ["auto", "auto", "auto", "fixed", "paper-adaptive"],
              "controller.adaptation.enabled": [None, True, False, None, None]}
    batch = LineBatch(load_scenario("position-step", ["duration=0.6"]), values)
    assert resolved_kinds(batch).tolist() == [batch.scenario(i).controller.resolved_kind
                                              for i in range(batch.size)] == [
        "paper-adaptive", "paper-adaptive", "fixed", "fixed", "paper-adaptive"]
    res = simulate_line_batch(batch)
    # the fixed sets keep x^_e at its initial 13 mm; the adaptive ones move it (to the
    # line x* - f_d / k^_e, below 11 mm here), all three alike
    x_hat = res.columns["x_e_hat_final_m"]
    assert np.all(x_hat[[2, 3]] == 0.013)
    assert np.all(x_hat[[0, 1, 4]] < 0.011)
    assert x_hat[0] == x_hat[1] == x_hat[4]


def test_metrics_of_a_set_that_never_touches():
    base = load_scenario("position-step", ["duration=0.3", "environment.x_e=0.5",
                                           "environment.x_e_steps=[]"])
    result = simulate_line_batch(LineBatch(base, {"controller.f_d": [5.0, 8.0]}))
    d = simulate_line(base)
    _assert_metrics(result.metrics(0), d.metrics, "no contact")
    assert result.metrics(0)["t_first_contact_s"] is None
    assert math.isnan(result.columns["settling_time_contact_s"][1])


def test_the_rise_rate_stop_equals_drake():
    # the surface ramps 3 mm towards the tool at 50 mm/s from 0.5 s (30 steps of 0.1 mm,
    # 1.5 N each): with the default reaction time the rise-rate check stops; with 0.1 ms it
    # does not predict the limit and the force limit stops
    steps = "[" + ", ".join(f"{{time: {0.5 + 0.002 * i:.6f}, value: {0.010 - 1e-4 * (i + 1):.6f}}}"
                            for i in range(30)) + "]"
    base = load_scenario("position-step", ["duration=1.0", "environment.x_e_steps=" + steps])
    batch = LineBatch(base, {"safety.reaction_time": [0.03, 1e-4]})
    result = simulate_line_batch(batch, traces=True)
    status = result.columns["status"]
    assert status[0].startswith("stopped: force rising faster than the controller can follow")
    assert status[1].startswith("stopped: force limit exceeded")
    for i in range(2):
        d = simulate_line(batch.scenario(i))
        trace = result.trace(i)
        assert result.lengths[i] == d.t.size
        _assert_traces(trace, {s: getattr(d, s) for s in SIGNALS}, status[i])
        np.testing.assert_allclose(trace["status"], d.status, rtol=RTOL, atol=0)
        _assert_metrics(result.metrics(i), d.metrics, status[i])


def test_a_stop_the_run_ends_during_is_a_stop_in_drake_and_in_the_batch():
    """A 1000x stiffer part 10 ms before the end: the supervisor stops at the force limit
    and is still retracting when the duration is reached; both engines say stopped."""
    sc = load_scenario("stiffness-step", [
        "duration=0.7", "environment.k_e_steps=[{time: 0.69, value: 2.0e7}]"])
    d = simulate_line(sc).metrics
    b = simulate_line_batch(LineBatch(sc, {})).metrics(0)
    for m in (d, b):
        assert m["status"].startswith("stopped: force limit exceeded"), m["status"]
        assert m["status"].endswith("(still retracting at the end)")
    assert d["status"] == b["status"]
