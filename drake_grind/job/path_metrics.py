"""Metrics of the timed path a job ran: the tool moment on the F/T sensor, the times, the
speed's dips and the extra removal they cause, the blends' deviation.
"""

from __future__ import annotations

import numpy as np

from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS

__all__ = ["path_metrics", "dwell_extra_removal", "speed_dips"]

# A piece whose plateau is below the programmed speed by more than this share is a dip.
_DIP = 1e-6
# At most this many dips are listed in metrics.json (all are counted).
_MAX_LISTED = 20


def dwell_extra_removal(timing, window: float = WHEEL_OUTER_RADIUS, step: float = 1e-3):
    """Preston's dwell along the path: the extra removal where the speed dips, fraction.

    Preston's removal at a spot is proportional to the time the wheel's footprint spends
    over it; along the path that is the time ``T(s)`` the TCP takes over the window
    ``[s - window, s + window]`` (the wheel's radius each side). At the programmed speed
    ``v_p`` it is ``2 window / v_p``; the extra removal is ``T(s) v_p / (2 window) - 1``
    (0 at the programmed speed, 1 where the TCP takes twice as long). The windows of the
    path's first and last ``window`` (the start and the end, where the wheel rests) are
    left out. A 1-D measure: where the path folds back within the wheel's diameter (a
    zigzag's tracks) the footprints of neighbouring tracks add on top.

    Returns
    -------
    s : ndarray
        Arc lengths of the windows' centres, m.
    extra : ndarray
        Extra removal at each, fraction.
    """
    L = timing.length
    if L <= 2.0 * window:
        return np.zeros(0), np.zeros(0)
    s = np.arange(window, L - window + 0.5 * step, step)
    t = timing.profile.time_at(np.concatenate([s - window, s + window]))
    T = t[s.size:] - t[:s.size]
    return s, T * timing.feed_speed / (2.0 * window) - 1.0


def speed_dips(timing) -> list[dict]:
    """The pieces of the path run below the programmed speed (not counting the ramps into
    and out of stops): ``{"point", "speed_mm_per_s", "limit"}`` each, ``point`` the taught
    point of a blend (or the first of a segment), ``limit`` what capped it (``acceleration``
    or ``jerk``: the blend's curvature; ``joints``; ``length``: too short to reach the
    speed between its neighbours)."""
    prof = timing.profile
    out = []
    for k, pc in enumerate(timing.path.pieces):
        w = float(prof.plateau[k])
        if w < timing.feed_speed * (1.0 - _DIP):
            why = prof.cap_reason[k] if w >= prof.caps[k] * (1.0 - 1e-9) else "length"
            out.append({"point": int(pc.corner), "speed_mm_per_s": 1e3 * w, "limit": why})
    return out


def path_metrics(timing, *, t=None, wrench_raw=None, moving=None, torque_range: float) -> dict:
    """The motion's metrics (keys of ``metrics.json``).

    ``tool_moment_peak_Nm``: the largest ``|tau|`` on any axis of the F/T sensor's raw
    reading while the TCP moves along the path (sampled at ``log.detail_period``; None
    without the detail), ``tool_moment_range_pct`` that over ``sensor.torque_range_Nm``, and
    ``tool_moment_planned_Nm`` the planning's estimate; ``path_time_s``, the planned time
    from the start of the motion to the path's end; ``grinding_speed_min_mm_per_s``, the
    slowest plateau (the ramps into stops excluded), ``speed_dips`` (how many pieces run
    below the feed speed) and ``speed_dip_list`` (the first 20: taught point, speed, the
    limit that set it); ``speed_below_feed_pct``, the share of the path's length run below
    the feed speed (the ramps included); ``blend_deviation_max_mm`` (the largest distance
    of the blended path from a taught point); ``dwell_extra_removal_max_pct`` and
    ``dwell_extra_removal_at_m`` (:func:`dwell_extra_removal`: where along the path);
    ``exact_stops`` (taught points passed at rest, the pass reversals and the path's ends
    included).
    """
    prof = timing.profile
    m = {"path_time_s": float(timing.end_time - timing.start_time),
         "blend_deviation_max_mm": 1e3 * float(np.max(timing.path.deviation)),
         "exact_stops": len(prof.stop_points)}
    est = getattr(timing, "moment_estimate", None)
    m["tool_moment_planned_Nm"] = None if est is None else float(est.peak_Nm)
    if wrench_raw is not None and moving is not None and np.any(moving):
        peak = float(np.nanmax(np.abs(np.asarray(wrench_raw)[moving, 3:6])))
        m["tool_moment_peak_Nm"] = peak
        m["tool_moment_range_pct"] = 100.0 * peak / torque_range
    else:
        m["tool_moment_peak_Nm"] = m["tool_moment_range_pct"] = None
    dips = speed_dips(timing)
    m["grinding_speed_min_mm_per_s"] = 1e3 * float(prof.plateau.min())
    m["speed_dips"] = len(dips)
    m["speed_dip_list"] = dips[:_MAX_LISTED]
    ts = np.linspace(timing.start_time, timing.end_time, 20001)
    v = prof.speed(ts)
    slow = v < timing.feed_speed * (1.0 - _DIP)  # by length: the samples weighted by speed
    m["speed_below_feed_pct"] = 100.0 * float(v[slow].sum() / v.sum()) if v.sum() > 0 else 0.0
    s, extra = dwell_extra_removal(timing)
    if extra.size:
        k = int(np.argmax(extra))
        m["dwell_extra_removal_max_pct"] = 100.0 * float(extra[k])
        m["dwell_extra_removal_at_m"] = float(s[k])
    else:
        m["dwell_extra_removal_max_pct"] = m["dwell_extra_removal_at_m"] = None
    return m
