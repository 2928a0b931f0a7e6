"""The grinding job: dynamic trajectory compensation, removal in the loop, clear errors."""

import numpy as np
import pytest

from drake_grind.job.planning import plan_job
from drake_grind.job.run import run_job
from drake_grind.models.impedance import equivalent_stiffness
from drake_grind.scenarios import load_scenario
from drake_grind.systems.safety_supervisor import Event

F_D = 16.0
K_E = 15000.0
K_D = 2.0e4

# A flat part displaced 1 mm towards the tool from where it was taught; no tilt, no marks,
# no noise: the simplest case where the offset is known exactly.
PLATE = ["workpiece.kind=plate", "workpiece.patch_mm=[-30, -20, 60, 40]",
         "compensation.mode=model", "sensor.force_noise_std_N=0", "sensor.torque_noise_std_Nm=0",
         "disturbances.part_offset_mm=1.0", "disturbances.part_tilt_deg=[0, 0]",
         "disturbances.milling_marks=false", "workpiece.mu=0.0",
         f"controller.x_d={F_D / K_E}", "controller.adaptation.enabled=false",
         # Uncompensated, the offset pushes the force to 24.6 N, above the tool's 22 N
         # rating: the supervisor would stop the run, as it should. The limit is raised
         # here to see the law's own offset error.
         "safety.force_limit=40"]


def _force_at_taught_points(r):
    """True force just before each taught point is passed (index changes)."""
    changes = np.flatnonzero(np.diff(r.index) > 0)
    return r.force[changes]


@pytest.fixture(scope="module")
def fixed_runs():
    return {comp: run_job(load_scenario("blade-patch", PLATE + [
        f"path.compensate_next={'true' if comp else 'false'}"])) for comp in (True, False)}


def test_fixed_impedance_without_compensation_has_the_closed_form_offset_error(fixed_runs):
    r = fixed_runs[False]
    assert r.completed
    # e_ss = k_eq (f_d / k_e + x_e - x_d), x_d = f_d / k_e, x_e = -1 mm (towards the tool):
    # the force settles at f_d + k_eq * 1 mm = 24.6 N.
    expected = F_D + equivalent_stiffness(K_D, K_E) * 1e-3
    f_pts = _force_at_taught_points(r)
    np.testing.assert_allclose(np.median(f_pts), expected, atol=0.3)


def test_compensation_of_the_next_point_removes_the_offset_error(fixed_runs):
    on, off = (_force_at_taught_points(fixed_runs[c]) for c in (True, False))
    assert on.size == off.size and on.size >= 8
    # From the second taught point on, the learnt offset shifts the reference: the force
    # error at every later taught point is smaller than without compensation ...
    err_on, err_off = np.abs(on - F_D), np.abs(off - F_D)
    assert np.all(err_on[2:] < err_off[2:])
    # ... and close to zero (servo compliance leaves a few tenths of a newton).
    assert np.median(err_on[2:]) < 0.5
    # The learnt compensation is the part offset, -1 mm along the tool axis.
    np.testing.assert_allclose(fixed_runs[True].compensation[-1, 1], -1e-3, atol=0.1e-3)


def test_adaptive_job_on_the_blade_holds_the_force_and_removes_material():
    r = run_job(load_scenario("blade-patch", ["workpiece.patch_mm=[800, 300, 60, 40]",
                                              "compensation.mode=model"]))
    m = r.metrics
    assert r.completed and m["contact_lost_samples"] == 0
    assert abs(m["force_mean_N"] - F_D) < 0.5
    assert m["force_fluctuation_max_N"] < 3.0
    # Material was removed where the wheel went, and the marks got lower.
    assert m["removal_depth_mean_um"] > 0.1
    assert r.residual_history_um[-1] < r.residual_history_um[0]
    # The approach and the impact are part of the run: from the 10 mm stand-off at the
    # guarded 10 mm/s (never the interface's 12.5 mm/s, no lunge), contact after about
    # 1 s, the impact peak reported and under the tool's 22 N.
    assert m["status"] == "completed"
    assert m["approach_speed_max_mm_per_s"] <= 12.5
    assert m["approach_speed_max_mm_per_s"] == pytest.approx(10.0, rel=0.15)
    assert 0.8 < m["t_first_contact_s"] < 1.1
    assert F_D < m["impact_peak_N"] < 22.0
    # No free-space transient of the compensated force: noise only (0.1 N std).
    before = r.t < m["t_first_contact_s"] - 0.05
    assert np.abs(r.force_measured[before]).max() < 0.6
    # The path ends with the supervisor's retract, and the run ends there.
    events = [e["event"] for e in m["safety_event_log"]]
    assert events[-2:] == [Event.PROGRAM_END, Event.RETRACTED]
    assert r.force[-1] == 0.0


def test_patch_leaving_the_surface_is_a_clear_error():
    with pytest.raises(ValueError, match="workpiece.patch_mm .* leaves the surface"):
        plan_job(load_scenario("blade-patch", ["workpiece.patch_mm=[900, 300, 200, 100]"]))


def test_missing_height_grid_names_the_field():
    with pytest.raises(ValueError, match="workpiece.grid_file: no such file"):
        plan_job(load_scenario("blade-patch", ["workpiece.kind=grid",
                                               "workpiece.grid_file=/no/such/blade.csv"]))


def test_user_height_grid_runs_through_the_planner(tmp_path):
    # A user's surface: a gentle 2 m-radius trough sampled every 10 mm, in mm.
    from drake_grind.models.workpiece import HeightGridSurface

    x = np.arange(0.0, 301.0, 10.0)
    y = np.arange(0.0, 201.0, 10.0)
    X, Y = np.meshgrid(x, y)
    Z = 2000.0 - np.sqrt(2000.0**2 - (Y - 100.0) ** 2)
    path = tmp_path / "trough.csv"
    HeightGridSurface.from_arrays(x, y, Z).save(path)
    plan = plan_job(load_scenario("blade-patch", [
        "workpiece.kind=grid", f"workpiece.grid_file={path}",
        "workpiece.patch_mm=[50, 50, 200, 100]"]))
    # Tilt = theta_min of the 2 m radius everywhere (D / (4 R) to first order).
    np.testing.assert_allclose(plan.taught.tilt_angle, 0.075 / (4 * 2.0), rtol=0.02)
    assert plan.path.coverage(0.0375, plan.patch) > 0.95


def test_unreachable_path_names_the_first_bad_point():
    sc = load_scenario("blade-patch", [
        "workpiece.kind=plate", "workpiece.patch_mm=[-400, -100, 800, 200]",
        "workpiece.patch_centre_xyz=[1.25, 0.0, 0.4]", "compensation.mode=model"])
    from drake_grind.job.grinding_job import MakeGrindingJob

    with pytest.raises(ValueError, match=r"TCP pose \d+ at p_WT = .* mm is not reachable"):
        MakeGrindingJob(sc)


def test_interrupted_job_keeps_what_it_computed(interrupt_third_advance):
    r = run_job(load_scenario("blade-patch", ["workpiece.patch_mm=[800, 300, 60, 40]",
                                              "compensation.mode=model"]), chunk_s=0.5)
    assert not r.completed and "interrupted" in r.error
    np.testing.assert_allclose(r.t[-1], 1.0, atol=1e-9)  # two chunks of 0.5 s ran
    assert r.metrics["completed"] is False and r.removal_map is not None
