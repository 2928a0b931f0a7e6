"""The arm against its 1-D counterpart (drake_grind.cell.comparison)."""

import pytest

from drake_grind.cell.comparison import compare_with_line, comparison_report, line_counterpart
from drake_grind.scenarios import load_scenario


def test_line_counterpart_carries_the_controller_surface_and_steps():
    arm = load_scenario("arm-position-step", ["surface.b_e=3.0", "controller.f_d=7.0"])
    line = line_counterpart(arm)
    assert line.controller == arm.controller
    assert line.controller is not arm.controller
    env = line.environment
    assert (env.k_e, env.x_e, env.b_e) == (15000.0, 0.010, 3.0)
    assert [(s.time, s.value) for s in env.x_e_steps] == [(2.5, 0.009)]
    assert (line.duration, line.settle_band) == (arm.duration, arm.settle_band)
    assert (line.robot.model, line.robot.x0) == ("ideal", 0.0)
    # the shipped 1-D scenario of the same case is this one
    assert line.controller.impedance == load_scenario("position-step").controller.impedance


def test_a_sweep_has_no_1d_counterpart():
    with pytest.raises(ValueError, match="sweep.enabled"):
        line_counterpart(load_scenario("arm-reorient"))


def test_arm_approaches_at_the_guarded_speed_and_the_line_much_faster():
    arm = load_scenario("arm-position-step", ["duration=1.6", "surface.x_e_steps=[]",
                                              "compensation.mode=model"])
    cmp = compare_with_line(arm)
    arm_row, line_row = cmp.rows["arm (true force)"], cmp.rows["1-D model"]
    # the supervisor's two-stage guarded approach: 10 mm/s to 1 mm before the plate, then
    # 2 mm/s: the speed at contact is the slow one
    ap = arm.approach
    assert arm_row["approach_mm_per_s"] == pytest.approx(1e3 * ap.final_speed, rel=0.05)
    assert line_row["approach_mm_per_s"] > 50 * arm_row["approach_mm_per_s"]
    t_touch = (0.010 - ap.standoff) / ap.speed + ap.standoff / ap.final_speed
    assert arm_row["t_first_contact_s"] == pytest.approx(t_touch, abs=0.01)

    report = comparison_report(cmp)
    assert report.splitlines()[0] == "duration 1.6 s"
    assert f"{arm_row['t_first_contact_s']:.4g}" in report
    lag = 1e6 * (cmp.arm.command[-1] - cmp.arm.position[-1])
    assert f"command - TCP along the tool axis {lag:+.2f} um" in report
