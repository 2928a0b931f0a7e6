"""Metrics of a grinding job (the keys of its ``metrics.json``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS
from drake_grind.metrics import first_contact_index, safety_metrics

if TYPE_CHECKING:
    from drake_grind.job.run import JobResult

__all__ = ["job_metrics", "corrected_points", "fluctuation_from_point"]


def job_metrics(r: JobResult, wall_time_s: float | None, grinding_time_s: float) -> dict:
    """Metrics of a job, as in ``metrics.json``.

    ``force_fluctuation_max_N``: largest ``|f - F_d|`` of the true normal force
    while the TCP moves along the path (the approach and the dwell at the first point,
    where the contact is made, are excluded); ``force_fluctuation_pct``: that over ``F_d``
    in percent, as the paper reports it (1.5 N at 4 N is 37.5 %);
    ``force_error_rms_N`` over the same window; ``efficiency_cm2_per_s``: the
    patch area the wheel covers (patch area times the path's coverage with the
    wheel's radius) over the grinding time of all passes, the paper's definition
    (600 cm^2 / 672 s for 20 passes); ``ground_area_cm2``: the cells actually
    cut (with milling marks, at first only the cusps);
    ``residual_mark_height_um`` after the last pass; ``removal_depth_mean_um``
    and ``removal_depth_std_um`` over the ground area; ``real_time_factor``;
    ``t_first_contact_s`` and ``impact_peak_N`` (the largest true force from first
    contact until the motion starts); the safety keys of
    :func:`drake_grind.metrics.safety_metrics` (``status``, ``safety_events``,
    ``approach_speed_max_mm_per_s``).
    """
    sc = r.scenario
    f_d = sc.controller.f_d
    t0 = r.motion_start_s
    moving = (r.t >= t0) & (r.progress < 1.0 - 1e-9)
    err = r.force[moving] - f_d
    m = {"f_d_N": f_d, "passes": sc.passes, "path_length_m": float(sum(r.plan.pass_lengths)),
         "taught_points": int(len(r.plan.X_WT_all)),
         "path_coverage": float(r.plan.path.coverage(WHEEL_OUTER_RADIUS, r.plan.patch)),
         "samples": int(r.t.size),
         "t_end_s": float(r.t[-1]) if r.t.size else 0.0}
    if err.size:
        m["force_fluctuation_max_N"] = float(np.abs(err).max())
        m["force_fluctuation_pct"] = float(100.0 * np.abs(err).max() / abs(f_d))
        m["force_error_rms_N"] = float(np.sqrt(np.mean(err**2)))
        m["force_mean_N"] = float(np.mean(r.force[moving]))
        m["contact_lost_samples"] = int(np.count_nonzero(r.force[moving] <= 0.0))
    else:
        m.update(force_fluctuation_max_N=None, force_fluctuation_pct=None,
                 force_error_rms_N=None, force_mean_N=None, contact_lost_samples=None)
    rm = r.removal_map
    if rm is not None:
        area = rm.ground_area()
        m["ground_area_cm2"] = 1e4 * area
        x0, y0, w, h = r.plan.patch
        covered = w * h * m["path_coverage"]
        m["covered_area_cm2"] = 1e4 * covered
        m["efficiency_cm2_per_s"] = (1e4 * covered / grinding_time_s) if grinding_time_s > 0 \
            else None
        m["residual_mark_height_um"] = float(r.residual_history_um[-1]) \
            if r.residual_history_um else None
        m["initial_mark_height_um"] = float(r.residual_history_um[0]) \
            if r.residual_history_um else None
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
    m.update(safety_metrics(r.t, r.force, r.position, r.status, run_status=r.run_status,
                            final=getattr(r, "final_status", None)))
    m["grinding_time_s"] = float(grinding_time_s)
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
