"""Force-tracking metrics of a simulated run (the keys of ``metrics.json``)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["settling_time", "first_contact_index", "line_metrics", "approach_speed",
           "approach_speed_max", "window_force_error", "safety_events", "safety_metrics",
           "line_metrics_columns", "approach_speed_max_columns", "count_below",
           "contact_metrics", "program_contact_metrics"]


def first_contact_index(force: np.ndarray, threshold: float = 0.0) -> int | None:
    """Index of the first sample with ``force > threshold``, or None if never."""
    idx = np.flatnonzero(np.asarray(force) > threshold)
    return int(idx[0]) if idx.size else None


def settling_time(t: np.ndarray, f: np.ndarray, f_d: float, band: float, t_start: float,
                  t_end: float | None = None) -> float | None:
    """Time after ``t_start`` until ``f`` stays within ``f_d (1 +/- band)`` up to ``t_end``.

    Parameters
    ----------
    t, f : ndarray
        Sample times (s) and force (N).
    f_d : float
        Desired force, N.
    band : float
        Half-width of the band as a fraction of ``|f_d|`` (0.02 for +/- 2 %).
    t_start, t_end : float
        Window, s; ``t_end`` defaults to the last sample (exclusive bound).

    Returns
    -------
    float or None
        Seconds from ``t_start`` to the first sample after which the force never
        leaves the band within the window; 0 if it never leaves it; None if
        it is outside the band at the end of the window (did not settle).
    """
    t = np.asarray(t)
    f = np.asarray(f)
    if t_end is None:
        mask = t >= t_start
    else:
        mask = (t >= t_start) & (t < t_end)
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return None
    outside = np.abs(f[idx] - f_d) > band * abs(f_d)
    if not outside.any():
        return 0.0
    last = int(np.flatnonzero(outside)[-1])
    if last == idx.size - 1:
        return None
    return float(t[idx[last + 1]] - t_start)


def _none_if_nan(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def line_metrics(t, force, k_e_hat, x_e_hat, *, f_d: float, band: float,
                 step_times=(), wall_time_s: float | None = None) -> dict:
    """Metrics of a 1-D run, as written to ``metrics.json``.

    Keys: ``peak_force_N`` and ``impact_peak_N`` (largest force from first contact
    until the first scheduled step, i.e. the impact peak), ``peak_force_after_step_N``,
    ``t_first_contact_s``, ``settling_time_contact_s`` and
    ``settling_time_step_s`` (see :func:`settling_time`; null if the force did
    not settle or there was no contact / step), ``steady_state_error_N``
    (``f_d - f`` at the last sample), ``force_error_rms_N`` (RMS of
    ``f_d - f`` over the last 0.5 s before the first step and before the end),
    ``k_e_hat_final_N_per_m``, ``x_e_hat_final_m``, ``contact_lost`` (force
    back to zero after first contact), ``real_time_factor``.
    """
    t = np.asarray(t)
    force = np.asarray(force)
    i0 = first_contact_index(force)
    t_step = min(step_times) if step_times else None
    end = t[-1] + (t[1] - t[0] if t.size > 1 else 0.0)
    m: dict = {"f_d_N": f_d, "samples": int(t.size), "t_end_s": float(t[-1])}
    if i0 is None:
        m.update(peak_force_N=0.0, impact_peak_N=0.0, t_first_contact_s=None,
                 settling_time_contact_s=None, contact_lost=False)
    else:
        t0 = float(t[i0])
        before_step = (t >= t0) & (t < (t_step if t_step is not None else end))
        m["peak_force_N"] = float(force[before_step].max()) if before_step.any() else None
        m["impact_peak_N"] = m["peak_force_N"]
        m["t_first_contact_s"] = t0
        m["settling_time_contact_s"] = settling_time(t, force, f_d, band, t0, t_step)
        m["contact_lost"] = bool(np.any(force[i0:] <= 0.0))
    if t_step is not None and t_step < end:
        after = t >= t_step
        m["peak_force_after_step_N"] = float(force[after].max())
        m["settling_time_step_s"] = settling_time(t, force, f_d, band, t_step)
    else:
        m["peak_force_after_step_N"] = None
        m["settling_time_step_s"] = None
    windows = [w for w in (t_step, end) if w is not None]
    errs = [f_d - force[(t >= w - 0.5) & (t < w)] for w in windows]
    errs = np.concatenate(errs) if errs else np.array([])
    m["force_error_rms_N"] = float(np.sqrt(np.mean(errs**2))) if errs.size else None
    m["steady_state_error_N"] = float(f_d - force[-1])
    m["k_e_hat_final_N_per_m"] = float(np.asarray(k_e_hat)[-1])
    m["x_e_hat_final_m"] = float(np.asarray(x_e_hat)[-1])
    if wall_time_s:
        m["wall_time_s"] = float(wall_time_s)
        m["real_time_factor"] = float(end / wall_time_s)
    else:
        m["wall_time_s"] = None
        m["real_time_factor"] = None
    return {k: _none_if_nan(v) for k, v in m.items()}


def approach_speed(t, position, force, threshold: float = 0.0) -> float | None:
    """Speed of the tool along the normal just before first contact, m/s.

    The central-difference velocity (``numpy.gradient``) of ``position`` at the sample
    before the first one with ``force > threshold``; None if there is no contact.

    Examples
    --------
    >>> t = [0.0, 0.001, 0.002, 0.003]
    >>> round(approach_speed(t, [0.0, 1.25e-5, 2.5e-5, 3.75e-5], [0, 0, 1, 2]), 6)
    0.0125
    """
    t = np.asarray(t, dtype=float)
    i = first_contact_index(force, threshold)
    if i is None or t.size < 2:
        return None
    v = np.gradient(np.asarray(position, dtype=float), t)
    return float(v[max(i - 1, 0)])


def window_force_error(t, force, f_d: float, t0: float, t1: float) -> dict:
    """Force error ``f_d - f`` over ``t0 <= t < t1``: RMS, largest magnitude and mean force.

    Returns ``{"rms_N", "max_N", "mean_force_N"}`` (each None if the window is empty).

    Examples
    --------
    >>> window_force_error([0, 1, 2, 3], [5.0, 4.0, 6.0, 9.0], 5.0, 1, 3)
    {'rms_N': 1.0, 'max_N': 1.0, 'mean_force_N': 5.0}
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(force, dtype=float)
    sel = (t >= t0) & (t < t1)
    if not sel.any():
        return {"rms_N": None, "max_N": None, "mean_force_N": None}
    e = f_d - f[sel]
    return {"rms_N": float(np.sqrt(np.mean(e**2))), "max_N": float(np.abs(e).max()),
            "mean_force_N": float(f[sel].mean())}


def approach_speed_max(t, position, force, threshold: float = 0.0) -> float | None:
    """Largest speed of the tool along the normal before first contact, m/s.

    The largest ``|numpy.gradient(position, t)|`` over the samples before the first one
    with ``force > threshold`` (all samples if there is no contact); None for fewer
    than two samples.

    Examples
    --------
    >>> approach_speed_max([0, 1, 2, 3, 4], [0, 1, 3, 4, 4.5], [0, 0, 0, 1, 1])
    1.5
    """
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return None
    i = first_contact_index(force, threshold)
    v = np.abs(np.gradient(np.asarray(position, dtype=float), t))
    v = v[:i] if i is not None else v
    return float(v.max()) if v.size else None


def safety_events(t, status, final=None) -> list[dict]:
    """The safety supervisor's events, from its logged ``status`` (N x 6).

    ``status`` rows are ``[mode, events, last code, last value, stop code, in contact]``
    (:class:`~drake_grind.systems.safety_supervisor.SafetySupervisor`); every sample at
    which the event count rises is one event. A sample logged at ``t_k`` holds the state
    before the updates at ``t_k``, so the event was decided at the update before, at
    ``t_{k-1}``: that is its time. ``final = (t, row)`` is the status after the last
    update (a run that ends by a termination has no sample after it). Returns a list of
    ``{"t_s", "event", "message"}`` in time order.
    """
    from drake_grind.systems.safety_supervisor import describe_event

    t = np.asarray(t, dtype=float)
    st = np.asarray(status, dtype=float).reshape(len(t), -1) if len(t) else np.zeros((0, 6))
    events = []
    if st.size:
        rises = np.flatnonzero(np.diff(np.concatenate([[0.0], st[:, 1]])) > 0)
        events = [{"t_s": float(t[max(i - 1, 0)]), "event": int(st[i, 2]),
                   "message": describe_event(st[i, 2], st[i, 3])} for i in rises]
    if final is not None:
        t_f, row = final
        last = st[-1, 1] if st.size else 0.0
        if row[1] > last:
            events.append({"t_s": float(t_f), "event": int(row[2]),
                           "message": describe_event(row[2], row[3])})
    return events


def safety_metrics(t, force, position, status, *, run_status: str, final=None) -> dict:
    """How the run ended and what the supervisor did, for ``metrics.json``.

    Keys: ``status`` (``completed`` or ``stopped: <reason>``, ...), ``safety_events``
    (how many), ``safety_event_log`` (each with its time and message),
    ``approach_speed_max_mm_per_s`` (the largest speed along the normal before first
    contact), ``t_handover_s`` (when the force controller first took over from the
    supervisor: the touch-down's end, or its first contact without one; None if never,
    or if the controller approached by itself).
    """
    from drake_grind.systems.safety_supervisor import Event

    events = safety_events(t, status, final) if status is not None else []
    v = approach_speed_max(t, position, force)
    handover = next((e["t_s"] for e in events if e["event"] == Event.HANDOVER), None)
    if handover is None and status is not None and len(status) \
            and np.asarray(status)[0, 0] != 1:  # guarded, without a touch-down
        handover = next((e["t_s"] for e in events if e["event"] == Event.CONTACT), None)
    return {"status": _stopped_status(run_status, status, final, events),
            "safety_events": len(events), "safety_event_log": events,
            "approach_speed_max_mm_per_s": None if v is None else 1e3 * v,
            "t_handover_s": handover}


def _stopped_status(run_status: str, status, final, events) -> str:
    """``run_status``, unless the supervisor had decided a stop that the run's end cut
    short (it was still retracting when the duration was reached): then the stop,
    ``stopped: <reason> (still retracting at the end)``. A stop is a stop whether or not
    its retract finished."""
    if run_status != "completed" or status is None or not len(status):
        return run_status
    row = final[1] if final is not None else np.asarray(status, dtype=float)[-1]
    stop = int(row[4])
    if stop == 0:
        return run_status
    reason = next((e["message"] for e in events if e["event"] == stop), None)
    if reason is None:
        from drake_grind.systems.safety_supervisor import describe_event

        reason = describe_event(stop, float("nan"))
    return f"stopped: {reason} (still retracting at the end)"


def contact_metrics(t, force, *, f_d: float, force_limit: float, impact_peak,
                    grinding: tuple[float, float] | None, max_out_fraction: float,
                    run_status: str) -> dict:
    """Whether the run did its work, and the true force against the tool's rating.

    ``grinding = (t0, t1)`` is the grinding time (s) the contact is judged over (None: no
    contact was reached). Keys: ``true_force_peak_N`` (the largest true force of the whole
    run), ``time_above_force_limit_s`` (samples above ``force_limit`` times the sample
    period), ``impact_overshoot_pct`` (``100 (impact_peak - f_d) / f_d``, at least 0;
    None without contact), ``contact_time_fraction`` (share of the grinding samples with a
    true force > 0), ``out_of_contact_samples``, and ``status``: a ``completed`` run that
    never reached contact, or was out of contact for more than ``max_out_fraction`` of
    its grinding time, becomes ``incomplete: <why>``; any other status is kept.

    Examples
    --------
    >>> m = contact_metrics([0, 1, 2, 3], [0.0, 5.0, 0.0, 5.5], f_d=5.0, force_limit=22.0,
    ...                     impact_peak=5.5, grinding=(1.0, 4.0), max_out_fraction=0.5,
    ...                     run_status="completed")
    >>> round(m["contact_time_fraction"], 3), m["out_of_contact_samples"], m["status"]
    (0.667, 1, 'completed')
    """
    t = np.asarray(t, dtype=float)
    f = np.asarray(force, dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    finite = f[np.isfinite(f)]
    m = {"true_force_peak_N": float(finite.max()) if finite.size else None,
         "time_above_force_limit_s": float(np.count_nonzero(finite > force_limit) * dt),
         "impact_overshoot_pct": (None if impact_peak is None else
                                  max(0.0, 100.0 * (impact_peak - f_d) / abs(f_d))),
         "contact_time_fraction": None, "out_of_contact_samples": None,
         "status": run_status}
    if grinding is None:
        if run_status == "completed":
            m["status"] = "incomplete: never reached contact"
        return m
    sel = (t >= grinding[0]) & (t < grinding[1])
    n = int(np.count_nonzero(sel))
    out = int(np.count_nonzero(~(f[sel] > 0.0)))
    m["out_of_contact_samples"] = out
    m["contact_time_fraction"] = (n - out) / n if n else None
    if run_status == "completed" and n and out / n > max_out_fraction:
        m["status"] = (f"incomplete: out of contact {100.0 * out / n:.0f} % of the grinding "
                       f"time (at most {100.0 * max_out_fraction:.0f} %, "
                       "safety.max_out_of_contact_fraction)")
    return m


def program_contact_metrics(t, force, metrics: dict, *, f_d: float, force_limit: float,
                            duration: float, max_out_fraction: float,
                            band: float | None = None, t_step: float | None = None) -> dict:
    """:func:`contact_metrics` of a 1-D or arm run, from its other ``metrics``
    (``t_first_contact_s``, ``impact_peak_N``, ``status``, ``t_handover_s``): its grinding
    time is from first contact to the program's end, ``duration`` (s). With ``band``,
    also ``settling_time_handover_s``: :func:`settling_time` from the hand-over to the
    first step ``t_step`` (or the end); ``settling_time_contact_s`` is measured from
    first contact, through the touch-down."""
    t0 = metrics.get("t_first_contact_s")
    m = contact_metrics(
        t, force, f_d=f_d, force_limit=force_limit,
        impact_peak=metrics.get("impact_peak_N") if t0 is not None else None,
        grinding=None if t0 is None else (t0, duration),
        max_out_fraction=max_out_fraction, run_status=metrics.get("status", "completed"))
    if band is not None:
        t_h = metrics.get("t_handover_s")
        end = min(t_step, duration) if t_step is not None else duration
        sel = np.asarray(t) <= duration
        m["settling_time_handover_s"] = (
            None if t_h is None or t_h >= end else
            settling_time(np.asarray(t)[sel], np.asarray(force)[sel], f_d, band, t_h, t_step))
    return m


# --------------------------------------------------------------------------------------
# The same metrics for many runs at once (the batched 1-D engine, drake_grind.line.batch).
# --------------------------------------------------------------------------------------

def _rows_at(a: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``a[i, cols[i]]`` for every row ``i`` (cols clipped into the row)."""
    return a[np.arange(a.shape[0]), np.clip(cols, 0, a.shape[1] - 1)]


def count_below(a, period) -> np.ndarray:
    """``#{k >= 0 : k * period < a}`` per element: the first sample index at or after
    ``a`` on the grid ``t_k = k * period``, with the products compared exactly as a
    logged time array ``t >= a`` compares them."""
    a = np.asarray(a, dtype=float)
    T = np.asarray(period, dtype=float)
    with np.errstate(all="ignore"):
        n = np.where(np.isfinite(a), np.ceil(a / T), np.where(a > 0, np.inf, 0.0))
    n = np.clip(np.nan_to_num(n, nan=0.0, posinf=2.0**52), 0.0, 2.0**52)
    for _ in range(4):
        n = np.where((n > 0) & ((n - 1) * T >= a), n - 1, n)
        n = np.where(n * T < a, n + 1, n)
    return n.astype(np.int64)


def _window_reduce(ufunc, a: np.ndarray, lo: np.ndarray, hi: np.ndarray, empty):
    """``ufunc.reduce(a[i, lo[i]:hi[i]])`` of every row (``empty`` where the window is
    empty), in one pass over ``a`` (C-contiguous, (M, n))."""
    M, n = a.shape
    lo = np.clip(lo, 0, n)
    hi = np.clip(hi, 0, n)
    flat = np.concatenate([a.ravel(), np.zeros(1, dtype=a.dtype)])
    base = np.arange(M) * n
    idx = np.empty(2 * M, dtype=np.int64)
    idx[0::2] = base + lo
    idx[1::2] = base + np.maximum(hi, lo)
    out = ufunc.reduceat(flat, idx)[0::2]
    return np.where(hi > lo, out, empty)


def _settling_columns(last_outside, T, lo, hi, t_start) -> np.ndarray:
    """:func:`settling_time` of every row over the samples ``[lo, hi)`` (NaN for None);
    ``last_outside[i, k]`` is the last index <= k at which row i is outside the band."""
    has = hi > lo
    last = _rows_at(last_outside, hi - 1)
    out = np.where(last >= lo, last, -1)
    return np.where(~has, np.nan, np.where(
        out < 0, 0.0, np.where(out == hi - 1, np.nan, (out + 1) * T - t_start)))


def line_metrics_columns(force, lengths, period, *, f_d, band, step_time=None,
                         k_e_hat_final, x_e_hat_final, wall_time_s=None) -> dict:
    """:func:`line_metrics` of M runs at once, as columns (NaN where it has None).

    The time comparisons of :func:`line_metrics` (``t >= t_start``, ``t < t_end``) are
    turned into exact sample-index windows (:func:`count_below`), and each window is
    reduced in one pass.

    Parameters
    ----------
    force : ndarray (M, n)
        Each run's force, N, sampled at ``t_k = k * period``; only the first
        ``lengths[i]`` samples of row ``i`` are read.
    lengths : ndarray (M,) of int
        Samples of each run (>= 1).
    period : ndarray (M,)
        Sample time of each run, s.
    f_d, band : ndarray (M,)
        Desired force (N) and settling band (fraction of ``f_d``).
    step_time : ndarray (M,), optional
        The first scheduled step of each run, s (``min(step_times)``; None: no steps).
    k_e_hat_final, x_e_hat_final : ndarray (M,)
        The estimates at each run's last sample.
    wall_time_s : ndarray (M,), optional
        Wall time charged to each run, s.

    Returns
    -------
    dict of str to ndarray (M,)
        The keys of :func:`line_metrics`; floats are NaN where it gives None.
    """
    M, n = np.shape(force)
    lengths = np.asarray(lengths, dtype=np.int64)
    K = np.arange(n)
    valid = K[None, :] < lengths[:, None]
    force = np.ascontiguousarray(np.where(valid, force, 0.0), dtype=float)
    T = np.asarray(period, dtype=float)
    f_d = np.broadcast_to(np.asarray(f_d, dtype=float), (M,))
    band = np.broadcast_to(np.asarray(band, dtype=float), (M,))
    rows = np.arange(M)
    last = lengths - 1
    t_last = last * T
    end = t_last + np.where(lengths > 1, T, 0.0)
    contact = force > 0.0  # zero past each run's end
    has_contact = contact.any(axis=1)
    i0 = np.where(has_contact, np.argmax(contact, axis=1), lengths)
    t0 = i0 * T
    has_step = step_time is not None
    t_step = np.asarray(step_time, dtype=float) if has_step else np.full(M, np.nan)
    i_step = count_below(t_step, T) if has_step else lengths
    i_end = count_below(end, T)
    hi_before = np.minimum(i_step if has_step else i_end, lengths)
    peak = _window_reduce(np.maximum, force, i0, hi_before, np.nan)
    m = {"f_d_N": f_d.copy(), "samples": lengths.copy(), "t_end_s": t_last}
    m["peak_force_N"] = np.where(has_contact, peak, 0.0)
    m["impact_peak_N"] = m["peak_force_N"].copy()
    m["t_first_contact_s"] = np.where(has_contact, t0, np.nan)
    outside = np.abs(force - f_d[:, None]) > (band * np.abs(f_d))[:, None]
    last_outside = np.maximum.accumulate(np.where(outside, K[None, :], -1), axis=1)
    settle = _settling_columns(last_outside, T, i0, hi_before, t0)
    m["settling_time_contact_s"] = np.where(has_contact, settle, np.nan)
    lost = _window_reduce(np.logical_or, force <= 0.0, i0, lengths, False)
    m["contact_lost"] = has_contact & lost
    if has_step:
        stepped = t_step < end
        peak_after = _window_reduce(np.maximum, force, i_step, lengths, np.nan)
        m["peak_force_after_step_N"] = np.where(stepped, peak_after, np.nan)
        m["settling_time_step_s"] = np.where(
            stepped, _settling_columns(last_outside, T, np.minimum(i_step, lengths),
                                       lengths, t_step), np.nan)
    else:
        m["peak_force_after_step_N"] = np.full(M, np.nan)
        m["settling_time_step_s"] = np.full(M, np.nan)
    sq = (f_d[:, None] - force) ** 2
    total, count = np.zeros(M), np.zeros(M, dtype=np.int64)
    for w, i_w in ([(t_step, i_step)] if has_step else []) + [(end, i_end)]:
        lo = np.minimum(count_below(w - 0.5, T), lengths)
        hi = np.minimum(i_w, lengths)
        total += _window_reduce(np.add, sq, lo, hi, 0.0)
        count += np.maximum(hi - lo, 0)
    m["force_error_rms_N"] = np.where(count > 0, np.sqrt(total / np.maximum(count, 1)),
                                      np.nan)
    m["steady_state_error_N"] = f_d - force[rows, last]
    m["k_e_hat_final_N_per_m"] = np.asarray(k_e_hat_final, dtype=float)
    m["x_e_hat_final_m"] = np.asarray(x_e_hat_final, dtype=float)
    if wall_time_s is not None:
        wall = np.broadcast_to(np.asarray(wall_time_s, dtype=float), (M,))
        ok = wall > 0
        m["wall_time_s"] = np.where(ok, wall, np.nan)
        m["real_time_factor"] = np.where(ok, end / np.where(ok, wall, 1.0), np.nan)
    else:
        m["wall_time_s"] = np.full(M, np.nan)
        m["real_time_factor"] = np.full(M, np.nan)
    return m


def approach_speed_max_columns(position, force, lengths, period) -> np.ndarray:
    """:func:`approach_speed_max` of M runs at once, m/s (NaN where it gives None).

    ``position`` and ``force`` are (M, n), sampled at ``k * period[i]``; row ``i`` has
    ``lengths[i]`` samples. The velocity is ``numpy.gradient`` of each run on its own
    samples (its last sample's one-sided difference included).
    """
    position = np.asarray(position, dtype=float)
    force = np.asarray(force, dtype=float)
    M, n = position.shape
    lengths = np.asarray(lengths)
    T = np.asarray(period, dtype=float)
    out = np.full(M, np.nan)
    if n < 2:
        return out
    idx = np.arange(n)[None, :]
    valid = idx < lengths[:, None]
    contact = valid & (force > 0.0)
    i0 = np.where(contact.any(axis=1), np.argmax(contact, axis=1), lengths)
    with np.errstate(all="ignore"):
        for period_value in np.unique(T):
            rows = np.flatnonzero(T == period_value)
            # v[:i0] needs the positions up to i0 only (a central difference each)
            c = int(min(n, i0[rows].max() + 2))
            t = np.arange(c, dtype=float) * period_value
            v = np.gradient(position[rows, :c], t, axis=1)
            idx = np.arange(c)[None, :]
            # a run shorter than the array: its last sample's one-sided difference
            L = lengths[rows]
            short = np.flatnonzero((L < c) & (L >= 2))
            if short.size:
                r, j = rows[short], L[short] - 1
                v[short, j] = ((position[r, j] - position[r, j - 1])
                               / (t[j] - t[j - 1]))
            speed = np.abs(v)
            before = idx < i0[rows, None]
            has = before.any(axis=1) & (L >= 2)
            best = np.max(np.where(before, speed, -np.inf), axis=1)
            out[rows] = np.where(has, best, np.nan)
    return out
