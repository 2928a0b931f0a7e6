"""The grinding job: dynamic trajectory compensation, removal in the loop, clear errors."""

import numpy as np
import pytest

from drake_grind.job.metrics import corrected_points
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


SMALL = ["workpiece.patch_mm=[800, 300, 60, 40]", "compensation.mode=model"]


@pytest.fixture(scope="module")
def small_job_replay(tmp_path_factory):
    """One zigzag pass over a 60 x 40 mm blade patch at 16 N, with marks and noise, and its
    Meshcat replay (the page's text)."""
    path = tmp_path_factory.mktemp("job") / "replay.html"
    result = run_job(load_scenario("blade-patch", SMALL), meshcat_html=path)
    return result, path.read_text()


@pytest.fixture(scope="module")
def small_job(small_job_replay):
    return small_job_replay[0]


def test_job_replay_draws_the_taught_path_and_animates_the_force(small_job_replay,
                                                                  replay_commands):
    """The taught points as a line 1 mm above the surface, and the force arrow over the
    whole run (one frame per replay period, 0.1 s), read back from the page."""
    from drake_grind.cell.replay import FORCE_SCALE_M_PER_N, OVERLAY_PREFIX

    r, html = small_job_replay
    cmds = replay_commands(html)
    line = next(c for c in cmds if c.get("path") == f"{OVERLAY_PREFIX}/path")
    vertices = np.frombuffer(line["object"]["geometries"][0]["data"]["attributes"]
                             ["position"]["array"].data, dtype=np.float32).reshape(-1, 3)
    taught = np.array([X.translation() - 1e-3 * X.rotation().col(2) for X in r.plan.X_WT_all])
    np.testing.assert_allclose(vertices, taught, rtol=0, atol=1e-6)  # float32 in the page
    anim = next(c for c in cmds if c["type"] == "set_animation")["animations"]
    scale = next(tr["keys"] for a in anim if a["path"] == f"{OVERLAY_PREFIX}/force/shaft"
                 for tr in a["clip"]["tracks"])
    assert len(scale) == int(np.floor(r.t[-1] / r.scenario.log.replay_period + 1e-9)) + 1
    moving = [k["value"][2] / FORCE_SCALE_M_PER_N for k in scale
              if r.motion_start_s <= k["time"] * r.scenario.log.replay_period <= r.t[-1] - 1]
    np.testing.assert_allclose(np.median(moving), F_D, atol=0.5)


def test_jobs_run_in_parallel_as_they_run_here(small_job):
    """run_jobs in two worker processes: the same samples as run_job here (each job is
    seeded by its scenario), the signals in memory, each job's progress relayed."""
    from drake_grind.job.run import run_jobs

    seen = {}
    results = run_jobs([load_scenario("blade-patch", SMALL),
                        load_scenario("blade-patch", SMALL + ["controller.f_d=8"])], jobs=2,
                       progress=lambda i, f: seen.setdefault(i, []).append(f))
    np.testing.assert_array_equal(results[0].force, small_job.force)
    np.testing.assert_array_equal(results[0].tcp_position, small_job.tcp_position)
    assert results[0].metrics["force_fluctuation_max_N"] == \
        small_job.metrics["force_fluctuation_max_N"]
    assert results[1].completed and abs(results[1].metrics["force_mean_N"] - 8.0) < 0.5
    assert all(r.spool is None and type(r.force) is np.ndarray for r in results)
    assert sorted(seen) == [0, 1]
    for fractions in seen.values():
        assert fractions == sorted(fractions) and len(fractions) > 5 and fractions[-1] > 0.9


def test_adaptive_job_on_the_blade_holds_the_force_and_removes_material(small_job):
    r = small_job
    m = r.metrics
    assert r.completed and m["contact_lost_samples"] == 0
    assert abs(m["force_mean_N"] - F_D) < 0.5
    assert m["force_fluctuation_max_N"] < 3.0
    # Material was removed where the wheel went, and the marks got lower: from the
    # configured 50 um (the map samples their cusps) to about 48 um after one pass.
    assert m["removal_depth_mean_um"] > 0.1
    np.testing.assert_allclose(m["initial_mark_height_um"], 50.0, rtol=1e-9)
    assert 45.0 < m["residual_mark_height_um"] < 49.5
    assert r.residual_history_um[-1] < r.residual_history_um[0]
    # The approach and the impact are part of the run: from the 10 mm stand-off at the
    # guarded 10 mm/s (never the interface's 12.5 mm/s, no lunge) to 1 mm before the
    # taught point, then 2 mm/s: contact after about 1 s (the part sits 0.5 mm off), the
    # touch-down to 0.9 F_d, the impact at most 10 % over F_d.
    assert m["status"] == "completed"
    assert m["approach_speed_max_mm_per_s"] <= 12.5
    assert m["approach_speed_max_mm_per_s"] == pytest.approx(10.0, rel=0.15)
    assert 0.8 < m["t_first_contact_s"] < 1.1
    assert m["t_first_contact_s"] < m["t_handover_s"] < r.motion_start_s
    assert 0.9 * F_D < m["impact_peak_N"] < 1.1 * F_D
    assert m["impact_overshoot_pct"] <= 10.0
    assert m["contact_time_fraction"] == 1.0 and m["out_of_contact_samples"] == 0
    # No free-space transient of the compensated force: noise only (0.1 N std).
    before = r.t < m["t_first_contact_s"] - 0.05
    assert np.abs(r.force_measured[before]).max() < 0.6
    # The path ends with the supervisor's retract, and the run ends there.
    events = [e["event"] for e in m["safety_event_log"]]
    assert events[-2:] == [Event.PROGRAM_END, Event.RETRACTED]
    assert r.force[-1] == 0.0


def test_job_passes_every_taught_point_at_the_feed_speed(small_job):
    r, m = small_job, small_job.metrics
    ids, samples, _ = corrected_points(r)
    np.testing.assert_array_equal(ids, np.arange(len(r.plan.X_WT_all)))
    # The taught path in 3-D (over the blade's slope, longer than its 220 mm plan) at
    # 0.09 m/s, its corners blended. At the programmed speed throughout, between the ramp
    # out of rest and the ramp into it (each v / a + a / j long, a = 2 m/s^2, j = 50 m/s^3)
    # it would take L / v + v / a + a / j; the tool's limits do not bind, but this patch
    # lies near the wrist's singularity and the joint accelerations (A4, A6) slow the
    # third corner to 71 mm/s, and the short segments next to it with it.
    assert m["path_length_m"] > r.plan.path.length
    L, a = r.timing.length, r.timing.profile.a_max
    assert a == 2.0 and L < m["path_length_planned_m"]    # the blends cut the corners
    limits = {d["limit"] for d in m["speed_dip_list"]}
    assert limits == {"joints", "length"}
    np.testing.assert_allclose(m["grinding_speed_min_mm_per_s"], 69.4, atol=0.5)
    np.testing.assert_allclose(m["grinding_time_s"], m["path_time_s"], rtol=1e-12)
    assert L / 0.09 + 0.09 / a + a / 50.0 < m["grinding_time_s"] < L / 0.069
    np.testing.assert_allclose(r.t[samples[-1]] - r.motion_start_s, m["grinding_time_s"],
                               atol=1.5e-3)
    np.testing.assert_allclose(r.pass_end_times, [r.t[samples[-1]]], atol=1.5e-3)
    # Efficiency: the patch (60 x 40 mm, all covered) over that time; for 20 passes, over
    # 20 such times (a pass runs from rest to rest).
    np.testing.assert_allclose(m["covered_area_cm2"], 24.0, rtol=1e-12)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], 24.0 / m["grinding_time_s"],
                               rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_20_passes_cm2_per_s"],
                               24.0 / (20 * m["grinding_time_s"]), rtol=1e-9)
    # The tool's moment on the sensor: the planned estimate and the reading (10 ms
    # samples) well inside the 10 N m range (the corners' velocity steps took it to 8 N m).
    assert m["tool_moment_peak_Nm"] < 0.5 * 10.0
    assert m["tool_moment_planned_Nm"] < 0.5 * 10.0


def test_two_pass_job(small_job):
    # The pass reversal is a stop (PathTiming's ramps at path.turnaround_acceleration): a
    # step reversal swung the tool's inertia past the F/T sensor's 10 N m torque range and
    # the supervisor stopped the job 9 ms into pass 2.
    r = run_job(load_scenario("blade-patch", SMALL + ["passes=2"]))
    m, one = r.metrics, small_job.metrics
    assert m["status"] == "completed" and m["passes_completed"] == 2
    assert m["contact_lost_samples"] == 0 and m["force_fluctuation_max_N"] < 3.0
    # The marks before, after pass 1 (as in the one-pass job) and lower after pass 2.
    h = r.residual_history_um
    assert len(h) == 3
    np.testing.assert_allclose(h[:2], small_job.residual_history_um, rtol=1e-3)
    assert h[2] < h[1] - 0.5
    # Pass 1 ends half-way along the taught path; pass 2 runs it back to the start. Each
    # runs from rest to rest: the one-pass time.
    t0 = r.motion_start_s
    np.testing.assert_allclose(np.diff([t0, *r.pass_end_times]), one["grinding_time_s"],
                               rtol=1e-9)
    k1 = int(np.searchsorted(r.t, r.pass_end_times[0]))
    np.testing.assert_allclose(r.progress[k1], 0.5, atol=1e-3)
    k2 = int(np.searchsorted(r.t, r.pass_end_times[1]))
    np.testing.assert_allclose(r.progress[k2], 1.0, atol=1e-12)
    np.testing.assert_allclose(r.tcp_position[k2], r.taught_W[0], atol=3e-3)
    # The same area twice in twice the time; the same for 20 passes.
    np.testing.assert_allclose(m["path_length_m"], 2 * one["path_length_m"], rtol=1e-9)
    np.testing.assert_allclose(m["grinding_time_s"], 2 * one["grinding_time_s"], rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], one["covered_area_cm2"]
                               / (2 * one["grinding_time_s"]), rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_20_passes_cm2_per_s"],
                               one["efficiency_20_passes_cm2_per_s"], rtol=1e-9)


@pytest.mark.parametrize("kind", [["path.kind=spiral"],
                                  ["path.kind=hilbert", "path.hilbert_order=2"]])
def test_spiral_and_hilbert_jobs_hold_the_force_along_their_path(kind):
    r = run_job(load_scenario("blade-patch", SMALL + kind))
    m = r.metrics
    assert m["status"] == "completed" and m["contact_lost_samples"] == 0
    assert r.plan.path.kind == kind[0].split("=")[1]
    assert abs(m["force_mean_N"] - F_D) < 0.5 and m["force_fluctuation_max_N"] < 3.0
    ids, _, _ = corrected_points(r)
    np.testing.assert_array_equal(ids, np.arange(r.plan.path.n_points))
    np.testing.assert_allclose(m["grinding_time_s"], m["path_time_s"], rtol=1e-9)
    assert m["residual_mark_height_um"] < m["initial_mark_height_um"] - 1.0


def test_wheel_wear_slows_the_removal_by_the_volume_removed(small_job):
    """With k_eff = k_p exp(-a V) at a held force, dV/dt = k_p exp(-a V) F <v>: the volume
    is V = ln(1 + a V0) / a, V0 that of the new wheel on the same path."""
    r = run_job(load_scenario("blade-patch", SMALL + ["disturbances.wheel_wear_per_cm3=1.0"]))
    rm, rm0 = r.removal_map, small_job.removal_map
    a = 1.0e6                                        # 1 per cm^3, in 1/m^3
    np.testing.assert_allclose(rm.effective_k_p, rm.k_p * np.exp(-a * rm.removed_volume),
                               rtol=1e-12)
    v0 = rm0.removed_volume
    # The law holds to 0.055 % here (0.0035 % before the two-stage touch-down: its 1.2 s
    # of pressing at one spot, at a rising force, make the surface the wheel sees differ
    # more between the two runs).
    np.testing.assert_allclose(rm.removed_volume, np.log1p(a * v0) / a, rtol=1e-3)
    assert rm.removed_volume < v0 * (1 - 4e-4)


def test_patch_leaving_the_surface_is_a_clear_error():
    with pytest.raises(ValueError, match="workpiece.patch_mm .* leaves the surface"):
        plan_job(load_scenario("blade-patch", ["workpiece.patch_mm=[900, 300, 200, 100]"]))


def test_missing_height_grid_names_the_field():
    with pytest.raises(ValueError, match="workpiece.grid_file: no such file"):
        plan_job(load_scenario("blade-patch", ["workpiece.kind=grid",
                                               "workpiece.grid_file=/no/such/blade.csv"]))


def test_user_height_grid_runs_through_the_planner(tmp_path):
    # A user's surface: a gentle 2 m-radius trough sampled every 10 mm, in mm.
    from drake_grind.models.height_grid import HeightGridSurface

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
    r = run_job(load_scenario("blade-patch", SMALL), chunk_s=0.5)
    assert not r.completed and "interrupted" in r.error
    np.testing.assert_allclose(r.t[-1], 1.0, atol=1e-9)  # two chunks of 0.5 s ran
    m = r.metrics
    assert m["completed"] is False and r.removal_map is not None
    # Before the motion (at 1.8 s): nothing of the path was done.
    assert (m["passes_completed"], m["taught_points"], m["path_length_m"]) == (0, 0, 0.0)
    assert m["efficiency_cm2_per_s"] is None and m["path_coverage"] == 0.0


def test_job_interrupted_on_the_path_reports_what_it_did(monkeypatch, small_job):
    from pydrake.systems.analysis import Simulator

    calls, original = {"n": 0}, Simulator.AdvanceTo

    def ctrl_c_at_the_ninth(self, t):
        calls["n"] += 1
        if calls["n"] == 9:
            raise KeyboardInterrupt
        return original(self, t)

    monkeypatch.setattr(Simulator, "AdvanceTo", ctrl_c_at_the_ninth)
    r = run_job(load_scenario("blade-patch", SMALL), chunk_s=0.5)
    m, plan = r.metrics, small_job.metrics
    np.testing.assert_allclose(r.t[-1], 4.0, atol=1e-9)
    # The motion starts after the two-stage touch-down and the dwell; along the path: out of
    # rest (a ramp of v / a + a / j, half of it lost) then at 0.09 m/s; the plan is 222 mm.
    np.testing.assert_allclose(m["grinding_time_s"], 4.0 - r.motion_start_s, atol=1e-9)
    a = r.timing.profile.a_max
    ramp = 0.09 / a + a / 50.0              # at most the programmed speed after the ramp
    assert 0.069 * (m["grinding_time_s"] - ramp) < r.timing.s_at(4.0) \
        < 0.09 * (m["grinding_time_s"] - ramp / 2)
    np.testing.assert_allclose(m["path_length_m"] / m["path_length_planned_m"],
                               r.timing.s_at(4.0) / r.timing.length, rtol=1e-9)
    assert m["passes_completed"] == 0
    assert 1 < m["taught_points"] < plan["taught_points"]
    assert m["taught_points"] == int(r.index[-1]) + 1
    # The coverage and efficiency of the 63 mm travelled (94 % of this small patch is
    # within the wheel's radius of it), not of the plan's 222 mm (all of it) over the
    # 0.7 s (on the blade patch that gave 1840 cm2/s).
    assert m["path_coverage"] < 0.97 * plan["path_coverage"]
    np.testing.assert_allclose(m["covered_area_cm2"], 24.0 * m["path_coverage"], rtol=1e-12)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"],
                               m["covered_area_cm2"] / m["grinding_time_s"], rtol=1e-9)
    assert m["efficiency_20_passes_cm2_per_s"] is None
    # The marks as the interruption left them (no pass complete).
    np.testing.assert_allclose(m["residual_mark_height_um"],
                               1e6 * r.removal_map.residual_mark_height(), rtol=1e-12)
    assert m["residual_mark_height_um"] < m["initial_mark_height_um"]
