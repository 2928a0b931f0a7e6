"""Scenario YAML loading: shipped names, overrides, and errors that name the key."""

import pytest

from drake_grind.config import LineScenario
from drake_grind.scenarios import (
    ScenarioError,
    load_scenario,
    scenario_to_yaml,
    shipped_scenarios,
)


def test_shipped_paper_scenarios_have_table1_values():
    assert {"position-step", "stiffness-step"} <= set(shipped_scenarios())
    for name in ("position-step", "stiffness-step"):
        s = load_scenario(name)
        assert isinstance(s, LineScenario)
        c = s.controller
        assert (c.f_d, c.period) == (5.0, 1e-3)
        assert (c.impedance.m_d, c.impedance.b_d, c.impedance.k_d) == (3.0, 500.0, 2e4)
        a = c.adaptation
        assert (a.k_e_hat0, a.x_e_hat0, a.r1, a.r2) == (2e4, 0.013, 10.0, 20.0)
        assert s.duration == 5.0 and s.robot.x0 == 0.0
        assert s.environment.x_e - s.robot.x0 == pytest.approx(0.010, abs=1e-15)
    ps = load_scenario("position-step").environment
    assert (ps.k_e, ps.x_e, ps.x_e_steps[0].time, ps.x_e_steps[0].value) == \
        (15000.0, 0.010, 2.5, 0.009)
    ss = load_scenario("stiffness-step").environment
    assert (ss.k_e, ss.k_e_steps[0].time, ss.k_e_steps[0].value) == (15000.0, 2.5, 10000.0)


def test_overrides_and_round_trip(tmp_path):
    s = load_scenario("position-step", ["controller.f_d=8", "robot.model=delay",
                                        "duration=1.25"])
    assert s.controller.f_d == 8.0 and s.robot.model == "delay" and s.duration == 1.25
    path = tmp_path / "mine.yaml"
    path.write_text(scenario_to_yaml(s))
    again = load_scenario(str(path))
    assert again == s


@pytest.mark.parametrize("yaml_text, match", [
    ("controler: {f_d: 3}", "unknown key 'controler'"),
    ("controller: {impedance: {k_dd: 3}}", "unknown key 'controller.impedance.k_dd'"),
    ("environment: {x_e_steps: [{time: 1, valu: 2}]}",
     r"unknown key 'environment.x_e_steps\[0\].valu'"),
    ("controller: {f_d: five}", "controller.f_d: expected float"),
    ("robot: {delay_samples: 1.5}", "robot.delay_samples: expected int"),
    ("controller: {adaptation: {enabled: 3}}", "controller.adaptation.enabled: expected bool"),
    ("controller: {impedance: {m_d: -3}}", "controller.impedance.m_d must be > 0 kg"),
    ("environment: {k_e: 0}", "environment.k_e must be > 0"),
    ("controller: {period: 0}", "controller.period must be in"),
    ("kind: gantry", "unknown kind .gantry."),
    ("- 1\n- 2", "top level must be a mapping"),
])
def test_bad_yaml_names_the_key(tmp_path, yaml_text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml_text)
    with pytest.raises(ScenarioError, match=match):
        load_scenario(str(path))


@pytest.mark.parametrize("override, match", [
    ("controller.impedance.k_dd=3", "unknown key 'controller.impedance.k_dd'"),
    ("controller.f_d", "must look like dotted.key=value"),
    ("duration=-1", r"duration must be in \(0.0"),
])
def test_bad_override_names_the_key(override, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario("position-step", [override])


def test_unknown_scenario_lists_shipped_ones():
    with pytest.raises(ScenarioError, match="shipped scenarios: .*position-step"):
        load_scenario("no-such-scenario")
