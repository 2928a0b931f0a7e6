"""drake_grind.job.metrics.job_metrics on constructed job results with known answers:
complete, interrupted and stopped runs of one and two passes."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_grind.job.metrics import job_metrics
from drake_grind.job.paths import ScanPath
from drake_grind.models.removal_map import MillingMarks, RemovalMap
from drake_grind.systems.safety_supervisor import Event

F_D = 16.0
R = 0.0375                 # the wheel's outer radius, m
PATCH = (0.0, 0.0, 0.2, 0.1)
FEED = 0.1                 # m/s: a 0.2 m pass takes 2 s
T0 = 1.0                   # motion start, s
DT = 0.01


def _job(passes=1, t_last=None, removal_map=None, history=(), turnaround_acceleration=math.inf):
    """A straight pass along y = 50 mm across a 200 x 100 mm flat patch, taught every
    50 mm, at 0.1 m/s from t = 1 s; the passes alternate direction. The wheel (37.5 mm)
    covers the band |y - 50 mm| <= 37.5 mm: 75 % of the patch, 150 cm^2.

    Force: first contact at 0.5 s, an impact of 25 N at 0.6 s, F_d while moving except
    +1 N at 1.5 s and -2 N (the worst error, an undershoot) at 2.0 s; 0 after the path.
    """
    xy = np.array([[x, 0.05] for x in (0.0, 0.05, 0.1, 0.15, 0.2)])
    path = ScanPath(xy, patch=PATCH)
    fwd = [np.array([x, y, 0.0]) for x, y in xy]
    taught = list(fwd)
    for k in range(1, passes):
        taught += (fwd[::-1] if k % 2 else fwd)[1:]
    taught_W = np.array(taught)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(taught_W, axis=0), axis=1))])
    t_path_end = T0 + cum[-1] / FEED
    if t_last is None:
        t_last = t_path_end + 0.5
    t = np.arange(int(round(t_last / DT)) + 1) * DT
    progress = np.clip((t - T0) * FEED / cum[-1], 0.0, 1.0)
    index = np.clip(np.searchsorted(cum, progress * cum[-1], side="right") - 1, 0,
                    len(taught) - 2).astype(float)
    force = np.where((t > 0.5 - DT / 2) & (t < t_path_end - DT / 2), F_D, 0.0)
    force[np.isclose(t, 0.6)] = 25.0
    force[np.isclose(t, 1.5)] = F_D + 1.0
    force[np.isclose(t, 2.0)] = F_D - 2.0
    # (The constructed passes reverse in a step: an infinite turnaround acceleration.)
    scenario = SimpleNamespace(controller=SimpleNamespace(f_d=F_D), passes=passes,
                               settle_band=0.02,
                               safety=SimpleNamespace(force_limit=22.0,
                                                      max_out_of_contact_fraction=0.1),
                               path=SimpleNamespace(feed_speed=FEED, turnaround_acceleration=
                                                    turnaround_acceleration))
    plan = SimpleNamespace(path=path, patch=PATCH,
                           X_WT_all=[RigidTransform(p) for p in taught_W])
    return SimpleNamespace(
        scenario=scenario, plan=plan, t=t, force=force, position=np.zeros(t.size),
        progress=progress, index=index, taught_W=taught_W, motion_start_s=T0,
        removal_map=removal_map, residual_history_um=list(history), status=None,
        run_status="completed", final_status=None)


def _band_area(length):
    """Area within R of a segment of ``length`` along y = 50 mm from the patch's left
    edge, inside the patch: the band, plus the half disc at its end if inside."""
    return 2 * R * length + (0.5 * math.pi * R**2 if length < 0.2 - R else 0.0)


COV_ATOL = 0.012           # the coverage raster (1 mm cells) on the band's edges


def test_complete_job():
    m = job_metrics(_job(), wall_time_s=2.0)
    # Force while moving (t in [1, 3) s): the worst error is the -2 N undershoot, not the
    # +1 N; the RMS of the errors (sqrt(5 / 200)), not their mean magnitude (0.015 N).
    np.testing.assert_allclose(m["force_fluctuation_max_N"], 2.0, rtol=1e-12)
    np.testing.assert_allclose(m["force_fluctuation_pct"], 12.5, rtol=1e-12)
    np.testing.assert_allclose(m["force_error_rms_N"], math.sqrt(5 / 200), rtol=1e-12)
    np.testing.assert_allclose(m["force_mean_N"], F_D - 1 / 200, rtol=1e-12)
    assert m["contact_lost_samples"] == 0
    # 2 of the 200 samples leave the +-2 % band (0.32 N): the +1 N and the -2 N.
    np.testing.assert_allclose(m["force_in_band_pct"], 99.0, rtol=1e-12)
    # The impact between contact (0.5 s) and the motion (1 s).
    np.testing.assert_allclose(m["t_first_contact_s"], 0.5, rtol=1e-12)
    np.testing.assert_allclose(m["impact_peak_N"], 25.0, rtol=1e-12)
    # The path, all of it.
    assert (m["passes"], m["passes_completed"]) == (1, 1)
    assert m["taught_points"] == m["taught_points_planned"] == 5
    np.testing.assert_allclose([m["path_length_m"], m["path_length_planned_m"]], 0.2,
                               rtol=1e-12)
    np.testing.assert_allclose(m["path_coverage"], 0.75, atol=COV_ATOL)
    assert m["path_coverage"] == m["path_coverage_planned"]
    # Efficiency: covered area (150 cm^2) over the 2 s of the pass; for 20 such passes
    # (the paper's measure) 150 cm^2 / 40 s.
    np.testing.assert_allclose(m["grinding_time_s"], 2.0, rtol=1e-9)
    np.testing.assert_allclose(m["pass_time_s"], 2.0, rtol=1e-12)
    np.testing.assert_allclose(m["covered_area_cm2"], 1e4 * 0.2 * 0.1 * m["path_coverage"],
                               rtol=1e-12)
    np.testing.assert_allclose(m["covered_area_cm2"], 150.0, atol=1e2 * 2 * COV_ATOL)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], m["covered_area_cm2"] / 2.0,
                               rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_20_passes_cm2_per_s"],
                               m["covered_area_cm2"] / (20 * 2.0), rtol=1e-9)
    np.testing.assert_allclose(m["real_time_factor"], 3.5 / 2.0, rtol=1e-12)


def test_twenty_passes_include_their_nineteen_turnarounds():
    # At 0.5 m/s^2 each reversal takes v / a = 0.2 s: 20 passes take 40 s + 19 * 0.2 s.
    m = job_metrics(_job(turnaround_acceleration=0.5), None)
    np.testing.assert_allclose(m["efficiency_20_passes_cm2_per_s"],
                               m["covered_area_cm2"] / (20 * 2.0 + 19 * 0.2), rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], m["covered_area_cm2"] / 2.0,
                               rtol=1e-9)                  # one pass: no turnaround


def test_contact_lost_while_moving_is_counted():
    r = _job()
    r.force[np.isclose(r.t, 2.5)] = 0.0
    r.force[np.isclose(r.t, 0.8)] = 0.0         # during the dwell: not on the path
    m = job_metrics(r, None)
    assert m["contact_lost_samples"] == 1
    np.testing.assert_allclose(m["force_fluctuation_max_N"], F_D, rtol=1e-12)


def test_impact_peak_is_before_the_motion():
    r = _job()
    r.force[np.isclose(r.t, 2.5)] = 30.0        # on the path: a fluctuation, not the impact
    m = job_metrics(r, None)
    np.testing.assert_allclose(m["impact_peak_N"], 25.0, rtol=1e-12)
    np.testing.assert_allclose(m["force_fluctuation_max_N"], 14.0, rtol=1e-12)


def test_interrupted_job_reports_what_it_did():
    # Ctrl-C at 1.75 s: 75 mm along the path, past taught points 0 and 1.
    m = job_metrics(_job(t_last=1.75), wall_time_s=1.0)
    assert (m["passes"], m["passes_completed"]) == (1, 0)
    assert (m["taught_points"], m["taught_points_planned"]) == (2, 5)
    np.testing.assert_allclose(m["path_length_m"], 0.075, rtol=1e-9)
    np.testing.assert_allclose(m["path_length_planned_m"], 0.2, rtol=1e-12)
    np.testing.assert_allclose(m["grinding_time_s"], 0.75, rtol=1e-9)
    # Covered: the band along the 75 mm travelled and the wheel's half disc at its end
    # (39 % of the patch, not the plan's 75 %).
    np.testing.assert_allclose(m["path_coverage"], _band_area(0.075) / 0.02, atol=COV_ATOL)
    np.testing.assert_allclose(m["path_coverage_planned"], 0.75, atol=COV_ATOL)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], m["covered_area_cm2"] / 0.75,
                               rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], 1e4 * _band_area(0.075) / 0.75,
                               rtol=0.03)
    assert m["efficiency_20_passes_cm2_per_s"] is None     # no pass complete
    # The force up to the interruption: the +1 N at 1.5 s.
    np.testing.assert_allclose(m["force_fluctuation_max_N"], 1.0, rtol=1e-12)


def test_job_interrupted_before_the_motion_did_nothing_on_the_path():
    m = job_metrics(_job(t_last=0.9), wall_time_s=1.0)
    assert (m["passes_completed"], m["taught_points"]) == (0, 0)
    assert m["path_length_m"] == 0.0 and m["path_coverage"] == 0.0
    assert m["grinding_time_s"] == 0.0 and m["efficiency_cm2_per_s"] is None
    assert m["force_fluctuation_max_N"] is None and m["force_error_rms_N"] is None
    np.testing.assert_allclose(m["impact_peak_N"], 25.0, rtol=1e-12)


def test_job_stopped_by_the_supervisor_ends_at_the_stop():
    """The supervisor stops at 2.0 s (its status' stop code is set from the next sample);
    the trajectory's progress runs on during the retract, which grinds nothing."""
    r = _job()
    k_stop = int(np.flatnonzero(np.isclose(r.t, 2.01))[0])
    status = np.zeros((r.t.size, 6))
    status[:, 0] = 1.0
    status[k_stop:, :5] = [5.0, 1.0, Event.SATURATED, 16.45, Event.SATURATED]
    r.status, r.run_status = status, "stopped: sensor saturated (reading 16.45 N)"
    r.force[k_stop:] = 0.0                    # retracting
    m = job_metrics(r, None)
    np.testing.assert_allclose(m["grinding_time_s"], 1.0, rtol=1e-9)
    np.testing.assert_allclose(m["path_length_m"], 0.1, rtol=1e-9)
    assert (m["passes_completed"], m["taught_points"]) == (0, 3)
    # The retract's zero force is not a fluctuation, nor a loss of contact.
    assert m["contact_lost_samples"] == 0
    np.testing.assert_allclose(m["force_fluctuation_max_N"], 2.0, rtol=1e-12)
    assert m["status"].startswith("stopped") and m["safety_events"] == 1


def test_two_pass_job_compares_like_for_like():
    one = job_metrics(_job(passes=1), None)
    m = job_metrics(_job(passes=2), None)
    assert (m["passes"], m["passes_completed"]) == (2, 2)
    assert m["taught_points"] == m["taught_points_planned"] == 9
    np.testing.assert_allclose(m["path_length_m"], 0.4, rtol=1e-12)
    np.testing.assert_allclose(m["grinding_time_s"], 4.0, rtol=1e-9)
    np.testing.assert_allclose(m["pass_time_s"], 2.0, rtol=1e-12)
    # The second pass covers the same area again: half the efficiency of one pass; the
    # measure for 20 passes is the same for both.
    np.testing.assert_allclose(m["covered_area_cm2"], one["covered_area_cm2"], rtol=1e-12)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], one["efficiency_cm2_per_s"] / 2,
                               rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_20_passes_cm2_per_s"],
                               one["efficiency_20_passes_cm2_per_s"], rtol=1e-9)


def test_two_pass_job_interrupted_in_its_second_pass():
    # 3.5 s: pass 1 done (at 3 s), 50 mm back along pass 2, past taught point 5 of 9.
    m = job_metrics(_job(passes=2, t_last=3.5), None)
    assert (m["passes_completed"], m["taught_points"]) == (1, 6)
    np.testing.assert_allclose(m["path_length_m"], 0.25, rtol=1e-9)
    np.testing.assert_allclose(m["path_coverage"], m["path_coverage_planned"], rtol=0)
    np.testing.assert_allclose(m["efficiency_cm2_per_s"], m["covered_area_cm2"] / 2.5,
                               rtol=1e-9)
    np.testing.assert_allclose(m["efficiency_20_passes_cm2_per_s"],
                               m["covered_area_cm2"] / 40.0, rtol=1e-9)


@pytest.mark.parametrize("t_last, passes_done", [(None, 1), (1.75, 0)])
def test_residual_marks_after_the_last_pass_or_at_the_end(t_last, passes_done):
    rm = RemovalMap((0.0, 0.0, 0.1, 0.1), 0.5e-3, initial=MillingMarks())
    rm.apply((0.05, 0.05), (1.0, 0.0), 16.0, 2.0, tilt=0.03, feed_speed=0.0)
    history = [50.0, 40.0][:passes_done + 1]
    m = job_metrics(_job(t_last=t_last, removal_map=rm, history=history), None)
    assert m["passes_completed"] == passes_done
    np.testing.assert_allclose(m["initial_mark_height_um"], 50.0, rtol=1e-12)
    if passes_done:          # complete: after the last pass (the history's)
        np.testing.assert_allclose(m["residual_mark_height_um"], 40.0, rtol=1e-12)
    else:                    # interrupted in its first pass: the map as it is now
        h = 1e6 * rm.residual_mark_height()
        assert h < 49.0
        np.testing.assert_allclose(m["residual_mark_height_um"], h, rtol=1e-12)
    np.testing.assert_allclose(m["removed_volume_mm3"], 1e9 * rm.removed_volume, rtol=1e-12)


@pytest.mark.parametrize("n_out, status", [(20, "completed"), (21, "incomplete")])
def test_a_job_out_of_contact_for_more_than_a_tenth_of_its_path_is_incomplete(n_out, status):
    # the path's 200 samples (1 s to 3 s); at most 10 % (20) out of contact
    r = _job()
    on_path = np.flatnonzero((r.t >= T0 - 1e-9) & (r.t < 3.0 - DT / 2))
    r.force[on_path[50:50 + n_out]] = 0.0
    m = job_metrics(r, None)
    assert m["out_of_contact_samples"] == n_out
    np.testing.assert_allclose(m["contact_time_fraction"], 1 - n_out / 200, rtol=1e-12)
    assert m["status"].startswith(status)
    # the impact, before the motion: 25 N over F_d = 16 N
    np.testing.assert_allclose(m["impact_overshoot_pct"], 100 * (25.0 - F_D) / F_D,
                               rtol=1e-12)
