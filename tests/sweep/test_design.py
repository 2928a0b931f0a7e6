"""What a sweep varies: --vary parsing, grids and samples, the set checks, outcomes."""

import numpy as np
import pytest

from drake_grind.config import ArmScenario, LineScenario
from drake_grind.scenarios import load_scenario
from drake_grind.sweep import Vary, classify_outcome, make_design, validate_sets
from drake_grind.sweep.stability import jury_limit, limit_along, measured_boundary


@pytest.mark.parametrize("text, values", [
    ("environment.k_e=1e4:4e4:4", [1e4, 2e4, 3e4, 4e4]),
    ("controller.adaptation.r1=1:1000:4:log", [1.0, 10.0, 100.0, 1000.0]),
    ("robot.model=ideal,delay", ["ideal", "delay"]),
    ("safety.enabled=true,false", [True, False]),
    ("controller.f_d=5", [5]),
    ("robot.delay_samples=1,3", [1, 3]),
])
def test_vary_values(text, values):
    got = Vary.parse(text).values()
    if isinstance(values[0], float):
        np.testing.assert_allclose(got, values, rtol=1e-12)
    else:
        assert got == values


@pytest.mark.parametrize("text, match", [
    ("environment.k_e", r"must look like key=start:stop:num"),
    ("environment.k_e=1:2:3:4", r"a range is start:stop:num"),
    ("environment.k_e=a:2:3", r"start and stop must be numbers"),
    ("environment.k_e=1:2:0", r"num must be >= 1"),
    ("environment.k_e=0:2:3:log", r"needs start and stop > 0"),
    ("environment.k_e=", r"empty key or values"),
])
def test_bad_vary_is_one_clear_error(text, match):
    with pytest.raises(ValueError, match=match):
        Vary.parse(text)


def test_grid_is_every_combination_last_key_fastest():
    d = make_design(LineScenario, [Vary.parse("environment.k_e=1e4:2e4:2"),
                                   Vary.parse("robot.model=ideal,delay,second_order")])
    assert d["environment.k_e"] == [1e4] * 3 + [2e4] * 3
    assert d["robot.model"] == ["ideal", "delay", "second_order"] * 2


def test_an_integer_field_gets_integers():
    d = make_design(LineScenario, [Vary.parse("robot.delay_samples=1:4:4")])
    assert d["robot.delay_samples"] == [1, 2, 3, 4]
    assert all(type(v) is int for v in d["robot.delay_samples"])


def test_latin_hypercube_is_stratified_and_seeded():
    varies = [Vary.parse("environment.k_e=1e4:2e4"), Vary.parse("controller.f_d=2,5,8")]
    a = make_design(LineScenario, varies, samples=30, seed=4)
    b = make_design(LineScenario, varies, samples=30, seed=4)
    c = make_design(LineScenario, varies, samples=30, seed=5)
    assert a == b and a != c
    k = np.array(a["environment.k_e"])
    # one sample in each of the 30 strata of the range
    np.testing.assert_array_equal(np.sort(((k - 1e4) / 1e4 * 30).astype(int)), np.arange(30))
    assert sorted(set(a["controller.f_d"])) == [2, 5, 8]
    r = make_design(LineScenario, varies, samples=10, method="random", seed=1)
    assert len(r["environment.k_e"]) == 10


@pytest.mark.parametrize("varies, kwargs, match", [
    (["controller.impedance.k_dd=1:2:3"], {}, r"unknown key 'controller.impedance.k_dd'"),
    (["environment.k_e=1:2"], {}, r"a grid needs start:stop:num"),
    (["controller.f_d=1,2", "controller.f_d=3"], {}, r"given more than once"),
    (["robot.model=1,2"], {}, r"--vary robot.model: robot.model: expected str"),
    (["controller.f_d=1:2"], {"samples": 0}, r"--samples must be >= 1, got 0"),
])
def test_bad_designs_name_the_key(varies, kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_design(LineScenario, [Vary.parse(v) for v in varies], **kwargs)


def test_every_set_is_checked_by_the_scenarios_own_validate():
    base = load_scenario("arm-position-step")
    validate_sets(base, {"controller.f_d": [4.0, 8.0]})
    with pytest.raises(ValueError, match=r"set 1 \(controller.f_d=25.0\): controller.f_d must "
                                         r"be in \(0, 22\) N"):
        validate_sets(base, {"controller.f_d": [4.0, 25.0]})
    assert isinstance(base, ArmScenario)


@pytest.mark.parametrize("row, outcome", [
    ({"error": "boom"}, "failed"),
    ({"status": "stopped: force limit exceeded: measured 30 N"}, "stopped: force limit"),
    ({"status": "stopped: position command jumped 0.01 m in one period"},
     "stopped: position command"),
    ({"status": "stopped: non-finite position command"}, "stopped: position command"),
    ({"status": "stopped: no contact within 0.03 m of approach"}, "stopped: no contact"),
    ({"status": "stopped: sensor saturated (reading 7.771 N)"}, "stopped: sensor saturated"),
    ({"status": "stopped: sensor lost (not valid for 0.05 s)"}, "stopped: sensor lost"),
    ({"status": "stopped: event 99 (1.0)"}, "stopped"),
    ({"status": "failed at t = 0.1 s: input 'force_measured' is inf at t = 0.100000 s; a "
               "measurement must be finite"}, "unstable"),
    ({"status": "completed", "contact_lost": True, "settling_time_contact_s": 0.2}, "contact lost"),
    ({"status": "completed", "settling_time_contact_s": None, "t_first_contact_s": 0.1},
     "not settled"),
    ({"status": "completed", "settling_time_contact_s": 0.2, "t_first_contact_s": 0.1,
      "peak_force_after_step_N": 9.0, "settling_time_step_s": None}, "not settled"),
    ({"status": "completed", "settling_time_contact_s": 0.2, "t_first_contact_s": 0.1,
      "peak_force_after_step_N": 9.0, "settling_time_step_s": 0.3}, "settled"),
    ({"status": "completed", "settling_time_contact_s": None, "t_first_contact_s": None},
     "contact lost"),
    ({"status": "completed", "force_fluctuation_max_N": 1.0, "contact_lost_samples": 0},
     "completed"),
])
def test_outcomes(row, outcome):
    assert classify_outcome(row) == outcome


def test_jury_limit_is_the_discrete_laws():
    base = load_scenario("position-step")
    np.testing.assert_allclose(jury_limit(base.controller), 4 * 3 / 1e-6 + 2 * 500 / 1e-3 + 2e4,
                               rtol=1e-12)
    np.testing.assert_allclose(limit_along(base, "controller.impedance.b_d", [0.0, 1000.0]),
                               [1.2e7 + 2e4, 1.2e7 + 2e6 + 2e4], rtol=1e-12)
    np.testing.assert_allclose(limit_along(base, "controller.discretisation",
                                           ["printed"]), [4 * 3 + 2 * 500 + 2e4], rtol=1e-12)
    np.testing.assert_allclose(limit_along(base, "controller.f_d", [1.0, 2.0]),
                               [jury_limit(base.controller)] * 2, rtol=1e-12)


def test_measured_boundary():
    k = np.array([1, 2, 3, 4, 1, 2, 3, 4], dtype=float)
    b = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    out = np.array(["settled", "settled", "unstable", "unstable",
                    "settled", "settled", "settled", "settled"])
    others, k_stable, k_unstable = measured_boundary(k, b, out)
    np.testing.assert_array_equal(others, [0, 1])
    np.testing.assert_array_equal(k_stable, [2, 4])
    np.testing.assert_array_equal(k_unstable, [3, np.nan])


def test_the_failure_map_colours_each_stop_reason_apart_and_keeps_red_for_a_divergence():
    from matplotlib.colors import to_hex

    from drake_grind.sweep.plots import OUTCOME_COLOURS, plot_failure_map
    from drake_grind.sweep.table import OUTCOMES
    assert set(OUTCOME_COLOURS) == set(OUTCOMES)
    assert len(set(OUTCOME_COLOURS.values())) == len(OUTCOMES)  # one colour a reason
    rows = [{"set": i, "controller.f_d": float(i), "outcome": o} for i, o in enumerate(
        ["settled", "stopped: force limit", "stopped: sensor saturated", "unstable"])]
    fig = plot_failure_map(rows, "controller.f_d")
    ax = fig.axes[0]
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels == ["settled (1)", "stopped: sensor saturated (1)",
                      "stopped: force limit (1)", "unstable (1)"]
    colours = [to_hex(h.get_facecolor()) for h in legend.legend_handles]
    assert colours[-1] == OUTCOME_COLOURS["unstable"] == "#d62728"
    assert OUTCOME_COLOURS["stopped: force limit"] not in ("#d62728",)
    assert legend.get_bbox_to_anchor().x0 >= ax.get_window_extent().x1 - 1  # off the map
