"""Metrics of a grinding job (the keys of its ``metrics.json``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS
from drake_grind.job.paths import ScanPath
from drake_grind.metrics import contact_metrics, first_contact_index, safety_metrics
from drake_grind.models.removal import grinding_efficiency_cm2_per_s
from drake_grind.models.removal_map import PAPER_PASSES

if TYPE_CHECKING:
    from drake_grind.job.run import JobResult

__all__ = ["job_metrics", "path_done", "PathDone", "grinding_end_index", "corrected_points",
           "fluctuation_from_point"]


class PathDone(NamedTuple):
    """How much of the planned path a job travelled (see :func:`path_done`).

    Attributes
    ----------
    length_m : float
        Path length travelled, m (along the taught TCP positions, as the trajectory
        manager times them).
    taught_points : int
        Taught points passed: 0 before the motion starts, 1 at its start (point 0), all
        of them at the end.
    passes_completed : int
        Whole passes travelled.
    coverage : float
        Fraction of the patch within the wheel's radius of the path travelled (the
        plan's one-pass coverage once a pass is complete).
    """

    length_m: float
    taught_points: int
    passes_completed: int
    coverage: float


def grinding_end_index(r: JobResult) -> int | None:
    """The last sample of the grinding: the run's last, or the one before the safety
    supervisor's stop (its status' stop code, column 4, is set from the sample after the
    update that decided it; the retract that follows grinds nothing). None: no samples."""
    if r.t.size == 0:
        return None
    k = r.t.size - 1
    if r.status is not None and np.size(r.status):
        stopped = np.flatnonzero(np.asarray(r.status)[:, 4] != 0)
        if stopped.size:
            k = min(k, max(int(stopped[0]) - 1, 0))
    return k


def path_done(r: JobResult) -> PathDone:
    """What a job (complete, stopped or interrupted) did of its plan, up to the end of its
    grinding (:func:`grinding_end_index`).

    The travelled length is ``progress * L`` with ``L`` the length of the taught path of
    all passes (the trajectory manager's ``progress`` is that fraction); a pass ends at
    its last taught point (pass ``k`` at point ``(k + 1) (n - 1)``, ``n`` the points of a
    pass, the passes alternating direction). The coverage of a part of the first pass is
    that of the path up to where the TCP was (:meth:`ScanPath.coverage`).
    """
    taught = np.asarray(r.taught_W, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(taught, axis=0), axis=1))])
    total = float(cum[-1])
    n_pass = int(r.plan.path.n_points)
    k = grinding_end_index(r)
    if k is None or float(r.t[k]) < r.motion_start_s:
        return PathDone(0.0, 0, 0, 0.0)
    frac = float(r.progress[k])
    s = total if frac >= 1.0 - 1e-9 else frac * total
    tol = 1e-9 * max(total, 1e-12)
    passed = int(np.searchsorted(cum, s + tol, side="right"))
    ends = cum[(n_pass - 1) * np.arange(1, r.scenario.passes + 1)]
    passes = int(np.count_nonzero(ends <= s + tol))
    patch = r.plan.patch
    if passes >= 1:
        cov = float(r.plan.path.coverage(WHEEL_OUTER_RADIUS, patch))
    else:
        xy = r.plan.path.xy
        i = passed - 1                   # the last taught point passed, in the first pass
        u = (s - cum[i]) / (cum[i + 1] - cum[i])
        sub = np.vstack([xy[:i + 1], xy[i] + u * (xy[i + 1] - xy[i])])
        cov = float(ScanPath(sub).coverage(WHEEL_OUTER_RADIUS, patch))
    return PathDone(s, passed, passes, cov)


def job_metrics(r: JobResult, wall_time_s: float | None) -> dict:
    """Metrics of a job, as in ``metrics.json``; of a partial run, of what it did.

    Force, while the TCP moves along the path (the approach and the dwell at the first
    point, where the contact is made, are excluded, and so is a retract after a stop):
    ``force_fluctuation_max_N``, the largest ``|f - F_d|`` of the true normal force
    (over- or undershoot); ``force_fluctuation_pct``, that over ``F_d`` in percent, as
    the paper reports it (1.5 N at 4 N is 37.5 %); ``force_error_rms_N``, the RMS of
    ``f - F_d``; ``force_mean_N``; ``contact_lost_samples``, the samples with no contact
    force; ``force_in_band_pct``, the share of samples within ``settle_band`` of F_d.

    The path (of a stopped or interrupted run, what it travelled; :func:`path_done`):
    ``path_length_m``, ``taught_points`` (passed), ``passes_completed``,
    ``path_coverage`` (fraction of the patch within the wheel's radius of the path
    travelled), beside the plan's ``passes``, ``path_length_planned_m``,
    ``taught_points_planned``, ``path_coverage_planned``.

    Efficiency, the paper's definition (600 cm^2 over the 672 s of 20 passes, 0.89
    cm^2/s), for the passes actually run: ``efficiency_cm2_per_s`` is
    ``covered_area_cm2`` (patch area times ``path_coverage``) over ``grinding_time_s``
    (from the start of the motion to the end of the path, of the run or the supervisor's
    stop). To compare like for like with the paper: ``pass_time_s``, the time of one
    pass at the feed speed, and ``efficiency_20_passes_cm2_per_s``, the same measure for
    the paper's 20 passes of this path (a pass's covered area over 20 pass times and the
    19 turnarounds between them, ``v / a`` each; None before a pass is complete).

    Removal: ``initial_mark_height_um`` (before the job), ``residual_mark_height_um``
    (after the last pass; of a partial run, at its end), ``ground_area_cm2`` (the cells
    actually cut: with milling marks, at first only the cusps), ``removal_depth_mean_um``
    and ``removal_depth_std_um`` over those, ``removal_uniformity_cv``,
    ``overgrind_depth_um``, ``removed_volume_mm3``.

    A mesh workpiece adds its fit (:meth:`~drake_grind.models.mesh_surface.MeshPatchSurface.
    residual_summary`): ``mesh_fit_rms_um``, ``mesh_fit_max_um``, ``mesh_n_fit_points``,
    ``mesh_n_triangles``, ``mesh_max_edge_mm``.

    Also ``real_time_factor``, ``t_first_contact_s`` and ``impact_peak_N`` (the largest
    true force from first contact until the motion starts), and the safety keys of
    :func:`drake_grind.metrics.safety_metrics` (``status``, ``safety_events``,
    ``approach_speed_max_mm_per_s``).
    """
    sc = r.scenario
    f_d = sc.controller.f_d
    t0 = r.motion_start_s
    k_end = grinding_end_index(r)
    # Grinding along the path: from the start of the motion to the path's end or a stop.
    moving = ((r.t >= t0) & (r.progress < 1.0 - 1e-9)
              & (np.arange(r.t.size) <= (-1 if k_end is None else k_end)))
    err = r.force[moving] - f_d
    done = path_done(r)
    _, _, w, h = r.plan.patch
    cum = np.linalg.norm(np.diff(np.asarray(r.taught_W, dtype=float), axis=0), axis=1)
    n_pass = int(r.plan.path.n_points)
    planned_cov = float(r.plan.path.coverage(WHEEL_OUTER_RADIUS, r.plan.patch))
    pass_time = float(cum[:n_pass - 1].sum()) / sc.path.feed_speed
    # Each reversal between passes adds v / a to the constant-speed time (PathTiming).
    turnaround = sc.path.feed_speed / sc.path.turnaround_acceleration
    path_end = t0 + float(cum.sum()) / sc.path.feed_speed + (sc.passes - 1) * turnaround
    grinding_time_s = (0.0 if k_end is None
                       else max(0.0, min(float(r.t[k_end]), path_end) - t0))
    m = {"f_d_N": f_d, "passes": sc.passes, "passes_completed": done.passes_completed,
         "path_length_m": done.length_m, "path_length_planned_m": float(cum.sum()),
         "taught_points": done.taught_points, "taught_points_planned": int(len(r.taught_W)),
         "path_coverage": done.coverage, "path_coverage_planned": planned_cov,
         "samples": int(r.t.size),
         "t_end_s": float(r.t[-1]) if r.t.size else 0.0}
    if err.size:
        m["force_fluctuation_max_N"] = float(np.abs(err).max())
        m["force_fluctuation_pct"] = float(100.0 * np.abs(err).max() / abs(f_d))
        m["force_error_rms_N"] = float(np.sqrt(np.mean(err**2)))
        m["force_mean_N"] = float(np.mean(r.force[moving]))
        m["contact_lost_samples"] = int(np.count_nonzero(r.force[moving] <= 0.0))
        m["force_in_band_pct"] = float(
            100.0 * np.count_nonzero(np.abs(err) <= sc.settle_band * abs(f_d)) / err.size)
    else:
        m.update(force_fluctuation_max_N=None, force_fluctuation_pct=None,
                 force_error_rms_N=None, force_mean_N=None, contact_lost_samples=None,
                 force_in_band_pct=None)
    covered = w * h * done.coverage
    m["covered_area_cm2"] = 1e4 * covered
    m["grinding_time_s"] = float(grinding_time_s)
    m["pass_time_s"] = pass_time
    m["efficiency_cm2_per_s"] = (float(grinding_efficiency_cm2_per_s(covered, grinding_time_s))
                                 if grinding_time_s > 0 else None)
    m["efficiency_20_passes_cm2_per_s"] = (
        float(grinding_efficiency_cm2_per_s(
            w * h * planned_cov, PAPER_PASSES * pass_time + (PAPER_PASSES - 1) * turnaround))
        if done.passes_completed >= 1 else None)
    rm = r.removal_map
    if rm is not None:
        m["ground_area_cm2"] = 1e4 * rm.ground_area()
        hist = r.residual_history_um
        if done.passes_completed >= sc.passes and len(hist) > sc.passes:
            m["residual_mark_height_um"] = float(hist[-1])
        else:
            m["residual_mark_height_um"] = (1e6 * rm.residual_mark_height()
                                            if rm.marks is not None else None)
        m["initial_mark_height_um"] = float(hist[0]) if hist else None
        depth = np.asarray(rm.removal_depth)
        ground = depth[depth > 1e-7]  # the map's default ground threshold, 0.1 um
        m["removal_depth_mean_um"] = 1e6 * float(ground.mean()) if ground.size else 0.0
        m["removal_depth_std_um"] = 1e6 * float(ground.std()) if ground.size else 0.0
        m["removal_uniformity_cv"] = float(rm.uniformity().cv) if ground.size else None
        m["overgrind_depth_um"] = 1e6 * float(rm.overgrind_depth())
        m["removed_volume_mm3"] = 1e9 * float(rm.removed_volume)
    i0 = first_contact_index(r.force)
    m["t_first_contact_s"] = None if i0 is None else float(r.t[i0])
    impact = ((np.arange(r.t.size) >= i0) & (r.t < t0) if i0 is not None
              else np.zeros(r.t.size, bool))
    m["impact_peak_N"] = float(r.force[impact].max()) if impact.any() else None
    fit = getattr(getattr(r.plan, "surface", None), "residual_summary", None)
    if fit is not None:  # a mesh workpiece: how well the spline fits the mesh under the patch
        m.update({f"mesh_{k}": v for k, v in fit().items()})
    m.update(safety_metrics(r.t, r.force, r.position, r.status, run_status=r.run_status,
                            final=getattr(r, "final_status", None)))
    # the work: in contact along the path, from the start of the motion to its end
    m.update(contact_metrics(
        r.t, r.force, f_d=f_d, force_limit=sc.safety.force_limit,
        impact_peak=m["impact_peak_N"], grinding=None if i0 is None else (t0, path_end),
        max_out_fraction=sc.safety.max_out_of_contact_fraction, run_status=m["status"]))
    if wall_time_s:
        m["wall_time_s"] = float(wall_time_s)
        m["real_time_factor"] = float(r.t[-1] / wall_time_s) if r.t.size else None
    else:
        m["wall_time_s"] = m["real_time_factor"] = None
    return m


def corrected_points(r: JobResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the TCP was, along each taught tool axis, as it passed the taught points.

    The samples are: the start of the motion (taught point 0, at ``motion_start_s``), each
    sample at which the trajectory manager's segment index steps up (taught point
    ``index`` has just been passed) and, if the path was finished, the first sample at
    the end (the last taught point).

    Returns
    -------
    ids : ndarray of int
        Taught point of each passage (into ``r.plan.X_WT_all``).
    samples : ndarray of int
        Sample index of each passage.
    distance : ndarray
        ``(p_TCP - p_taught) . z_taught``, m: the correction along the tool axis
        (positive into the part).
    """
    k0 = int(np.argmax(r.t >= r.motion_start_s))
    ks = [k0] + list(np.flatnonzero(np.diff(r.index) > 0) + 1)
    ids = [0] + [int(r.index[k]) for k in ks[1:]]
    end = np.flatnonzero(r.progress >= 1.0 - 1e-9)
    if end.size:
        ks.append(int(end[0]))
        ids.append(len(r.taught_W) - 1)
    ks, ids = np.array(ks, dtype=int), np.array(ids, dtype=int)
    z = np.array([X.rotation().col(2) for X in r.plan.X_WT_all])
    dist = np.einsum("ij,ij->i", r.tcp_position[ks] - r.taught_W[ids], z[ids])
    return ids, ks, dist


def fluctuation_from_point(r: JobResult, first_point: int = 2) -> float | None:
    """Largest ``|f - F_d|`` while moving, from taught point ``first_point`` on, N.

    With the default 2: after the offset learnt at point 1 has ramped in over segment 1,
    i.e. the fixed impedance's fluctuation once the compensation of the next point acts
    (its start-up, before anything is learnt, is left out). None if no sample qualifies.
    """
    sel = ((r.t >= r.motion_start_s) & (r.progress < 1.0 - 1e-9)
           & (r.index >= first_point))
    if not sel.any():
        return None
    return float(np.abs(r.force[sel] - r.scenario.controller.f_d).max())
