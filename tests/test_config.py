"""controller.kind: the default keeps today's law, the old selector keeps working, and
contradictory or bad settings are one error naming the keys."""

import pytest

from drake_grind.config import CONTROLLER_KINDS, ControllerConfig
from drake_grind.scenarios import ScenarioError, load_scenario, scenario_to_yaml


@pytest.mark.parametrize("overrides, kind", [
    ([], "paper-adaptive"),
    (["controller.adaptation.enabled=true"], "paper-adaptive"),
    (["controller.adaptation.enabled=false"], "fixed"),
    (["controller.kind=fixed", "controller.adaptation.enabled=false"], "fixed"),
    (["controller.kind=paper-adaptive", "controller.adaptation.enabled=true"],
     "paper-adaptive"),
    *[([f"controller.kind={k}"], k) for k in CONTROLLER_KINDS],
])
def test_the_kind_that_runs(overrides, kind):
    assert load_scenario("position-step", overrides).controller.resolved_kind == kind


@pytest.mark.parametrize("overrides, implied", [
    (["controller.kind=fixed", "controller.adaptation.enabled=true"], "paper-adaptive"),
    (["controller.kind=paper-adaptive", "controller.adaptation.enabled=false"], "fixed"),
    (["controller.kind=rls", "controller.adaptation.enabled=true"], "paper-adaptive"),
    (["controller.kind=pi-force", "controller.adaptation.enabled=false"], "fixed"),
])
def test_a_contradiction_names_both_keys(overrides, implied):
    with pytest.raises(ScenarioError, match=rf"controller.adaptation.enabled = \w+ \(which "
                                            rf"selects '{implied}'\) contradicts "
                                            r"controller.kind"):
        load_scenario("position-step", overrides)


def test_show_prints_the_kind_and_an_unknown_one_is_refused():
    assert "  kind: auto\n" in scenario_to_yaml(load_scenario("position-step"))
    with pytest.raises(ScenarioError, match=r"controller.kind must be one of .*'pi-force'.*"
                                            r"got 'pid'"):
        load_scenario("position-step", ["controller.kind=pid"])


@pytest.mark.parametrize("override, match", [
    ("controller.variable_impedance.sigma=0.2",
     r"controller.variable_impedance.sigma must be in \(0, 0.1667\)"),
    ("controller.pi_force.lowpass_hz=600", r"controller.pi_force.lowpass_hz must be below"),
    ("controller.pi_force.k_i=0", r"controller.pi_force.k_i must be > 0"),
    ("controller.pi_force.max_lead=0", r"controller.pi_force.max_lead must be in \(0.0, 0.02\]"),
])
def test_bad_law_parameters_name_the_field(override, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario("position-step", ["controller.kind=variable-impedance", override])


def test_the_variable_impedance_bound_binds_only_where_that_law_runs():
    # b_d = 0 closes the Routh range (0, b_d T / m_d) of the variable-impedance law to
    # nothing; the impedance laws with b_d = 0 are still a valid scenario (a stability sweep)
    for kind in ("fixed", "paper-adaptive", "rls", "pi-force"):
        load_scenario("position-step", [f"controller.kind={kind}",
                                        "controller.impedance.b_d=0"])
    with pytest.raises(ScenarioError, match=r"variable_impedance.sigma must be in \(0, 0\)"):
        load_scenario("position-step", ["controller.kind=variable-impedance",
                                        "controller.impedance.b_d=0"])


def test_the_estimating_laws():
    assert [k for k in CONTROLLER_KINDS
            if ControllerConfig(kind=k).estimates_environment] == ["paper-adaptive", "rls"]


def test_an_optional_field_takes_null_or_its_type_only():
    with pytest.raises(ScenarioError, match="controller.adaptation.enabled: expected bool"):
        load_scenario("position-step", ["controller.adaptation.enabled=3"])
    assert load_scenario("position-step", ["controller.adaptation.enabled=null"]) \
        .controller.adaptation.enabled is None


@pytest.mark.parametrize("kind", [k for k in CONTROLLER_KINDS if k != "rls"])
def test_the_rls_period_bound_binds_only_where_rls_runs(kind):
    # 4 ms: phi' P phi of a tool at rest settles at 0.06725 > excitation_min 0.05 for RLS
    sc = load_scenario("position-step", ["controller.period=0.004", f"controller.kind={kind}"])
    assert sc.controller.period == 0.004
    with pytest.raises(ScenarioError, match=r"controller.rls.excitation_min must be above "
                                            r".* = 0.06725 .*got 0.05"):
        load_scenario("position-step", ["controller.period=0.004", "controller.kind=rls"])
    # at its boundary: floor = sqrt(q) + q with q = (k_x_walk / force_std)^2 T = T / s
    # reaches excitation_min = 0.05 at T = 2.284 ms
    load_scenario("position-step", ["controller.period=0.00227", "controller.kind=rls"])
    with pytest.raises(ScenarioError, match=r"= 0.05014 .*got 0.05"):
        load_scenario("position-step", ["controller.period=0.00229", "controller.kind=rls"])
    # a bad RLS parameter is the RLS law's business only
    load_scenario("position-step", [f"controller.kind={kind}", "controller.rls.k_x_walk=10"])
    with pytest.raises(ScenarioError, match=r"controller.rls.excitation_min must be above"):
        load_scenario("position-step", ["controller.kind=rls", "controller.rls.k_x_walk=10"])


def test_on_the_arm_a_period_shows_the_arm_message():
    with pytest.raises(ScenarioError, match=r"arm.interface_period \(0.004 s\) and "
                                            r"controller.period \(0.003 s\) must be integer"):
        load_scenario("arm-position-step", ["controller.period=0.003"])
    assert load_scenario("arm-position-step", ["controller.period=0.004"]).controller.period \
        == 0.004
