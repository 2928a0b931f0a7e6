"""The benchmark of drake-grind compare: its scenarios differ only as documented, and its
table and plots show what the rows hold."""

import numpy as np
import pytest

from drake_grind.config import CONTROLLER_KINDS
from drake_grind.controller_comparison import (
    COMPARE_SCENARIOS,
    ComparisonTrace,
    comparison_scenario,
    comparison_table,
    plot_comparison_force,
)
from drake_grind.scenarios import load_scenario


def test_stiffness_variants_keep_the_force_step_at_ten_times_and_approach_guarded():
    base = load_scenario("position-step")
    stiff = comparison_scenario("k_e-x10", "rls")
    soft = comparison_scenario("k_e-div10", "rls")
    assert stiff.environment.k_e == 10 * base.environment.k_e
    assert soft.environment.k_e == pytest.approx(base.environment.k_e / 10)
    # the force jump of the step: k_e * drop = 15 N on the stiff one, as in the paper's
    for sc, jump in ((stiff, 15.0), (soft, 1.5)):
        drop = sc.environment.x_e - sc.environment.x_e_steps[0].value
        np.testing.assert_allclose(sc.environment.k_e * drop, jump, rtol=1e-9)
        assert sc.approach.mode == "guarded"
    assert stiff.controller.resolved_kind == "rls" and stiff.name == "k_e-x10-rls"


def test_every_kind_runs_the_same_scenario_but_for_its_law():
    variants = [comparison_scenario("arm-position-step", k) for k in CONTROLLER_KINDS]
    for v in variants:
        v.controller.kind, v.name = "auto", "x"
    first = variants[0]
    assert all(v == first for v in variants[1:])


def test_the_job_rows_use_the_nominal_fixed_reference_and_the_raised_limit():
    sc = comparison_scenario("blade-patch", "fixed")
    assert sc.controller.x_d == pytest.approx(sc.controller.f_d / sc.path.k_nominal)
    assert sc.safety.force_limit == 40.0


def test_unknown_names_are_refused():
    with pytest.raises(ValueError, match="unknown comparison scenario 'fig14'"):
        comparison_scenario("fig14", "rls")
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        comparison_scenario(COMPARE_SCENARIOS[0], "pid")


def test_table_prints_missing_values_as_dashes_and_x_e_in_mm():
    row = {"controller": "rls", "scenario": "position-step",
           "status": "stopped: force limit exceeded: measured 23.8 N", "impact_peak_N": 13.64,
           "peak_force_N": 20.0, "force_min_after_step_N": 4.66, "settling_time_step_s": 0.0672,
           "steady_state_error_N": -4.3e-6, "force_error_rms_N": 0.012,
           "force_fluctuation_max_N": None, "force_ripple_at_marks_N": None,
           "k_e_hat_final_N_per_m": 15004.0, "x_e_hat_final_m": 0.0090003,
           "k_e_true_N_per_m": 15000.0, "x_e_true_m": 0.009, "k_e_stable_max_N_per_m": 1.3e7}
    line = comparison_table([row]).splitlines()[2]
    assert line == ("| rls | position-step | stopped: force limit exceeded | 13.6 | 20 | 4.66 "
                    "| 0.067 | -4.3e-06 | 0.012 | - | - | 15004 | 9.0003 | 1.5e+04, 9 | "
                    "1.3e+07 |")


def test_force_plot_draws_each_controller_around_the_step():
    t = np.arange(0.0, 5.0, 1e-3)
    traces = {(k, "position-step"): ComparisonTrace(t, 5.0 + 0 * t, 2.5)
              for k in ("fixed", "rls")}
    fig = plot_comparison_force(traces)
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.get_lines()] == ["fixed", "rls"]
    x = ax.get_lines()[0].get_xdata()
    np.testing.assert_allclose([x.min(), x.max()], [2.4, 3.3], atol=1.5e-3)  # 1 ms samples
