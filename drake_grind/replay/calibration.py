"""The model calibrated from what a real cell recorded, with confidence intervals.

- :func:`fit_contact`: the environment's stiffness and position from a contact log, least
  squares on ``f = k_e (x - x_e)`` over the samples in contact;
- :func:`identify_tool_from_log`: the tool's weight, centre of mass and the sensor bias
  from the static poses in a log (the existing identification,
  :func:`~drake_grind.models.gravity.identify_tool_gravity`, on each pose's mean reading);
- :func:`fit_preston`: the Preston coefficient from a measured removal (height maps or a
  profilometer line before and after) with the run's force, time and speed
  (:func:`~drake_grind.models.removal_map.calibrate_preston_coefficient`).

Intervals are two-sided Student-t intervals (default 95 %) from the least-squares
covariance, assuming independent, equal-variance errors (a real log's noise is often
correlated: decimate it first, or read the interval as a lower bound on the uncertainty).
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import numpy as np
import yaml
from scipy import stats

from drake_grind.io.logs import LogError, RecordedLog
from drake_grind.models.gravity import (
    IdentificationResult,
    ToolGravityModel,
    identification_std,
    identify_tool_gravity,
)
from drake_grind.models.removal_map import DEFAULT_SPIN_RPS, calibrate_preston_coefficient
from drake_grind.validation import check_positive, check_range

__all__ = ["Estimate", "calibrate", "fit_contact", "static_segments", "identify_tool_from_log",
           "fit_preston", "read_heights", "read_tool_yaml", "tool_yaml"]


@dc.dataclass(frozen=True)
class Estimate:
    """A calibrated value, its standard error and confidence interval (SI units)."""

    value: float
    std: float
    low: float
    high: float
    level: float = 0.95

    @classmethod
    def from_std(cls, value: float, std: float, dof: int, level: float = 0.95) -> Estimate:
        h = float(stats.t.ppf(0.5 + level / 2.0, max(dof, 1))) * std
        return cls(float(value), float(std), float(value - h), float(value + h), level)

    def covers(self, truth: float) -> bool:
        return self.low <= truth <= self.high

    def as_dict(self) -> dict:
        return dc.asdict(self)


def _line_fit(xs, fs):
    """OLS of ``f = a (x - xm) + c`` (centred: well conditioned) and its covariance."""
    n = xs.size
    xm = float(xs.mean())
    A = np.column_stack([xs - xm, np.ones(n)])
    (a, c), *_ = np.linalg.lstsq(A, fs, rcond=None)
    r = fs - A @ np.array([a, c])
    cov = float(r @ r) / (n - 2) * np.linalg.inv(A.T @ A)
    return float(a), float(c), xm, cov, r, n


def fit_contact(x, f, *, threshold: float = 0.5, level: float = 0.95) -> dict:
    """``k_e`` (N/m) and ``x_e`` (m) of ``f = k_e (x - x_e)`` from samples in contact.

    Ordinary least squares of ``f = a x + b`` (``k_e = a``, ``x_e = -b / a``), first over
    the samples with ``f > threshold``, then twice over those whose position is beyond
    the fitted ``x_e + threshold / k_e`` (selecting by the force alone would bias the fit
    near the threshold); the covariance ``s^2 (A^T A)^-1`` with
    ``s^2 = |r|^2 / (n - 2)``; ``x_e``'s standard error by the delta method. The
    samples must span positions (an impact, a step or a ramp): at one constant
    depth the stiffness is not observable.

    Returns
    -------
    dict
        ``k_e`` and ``x_e`` (:class:`Estimate`), ``n_samples``, ``residual_rms_N``.

    Parameters
    ----------
    x : array_like (N,)
        Tool position along the tool axis, into the part, m.
    f : array_like (N,)
        Normal force, N.
    threshold : float
        Samples with ``f`` above it are in contact, N, > 0.
    level : float
        Confidence level of the intervals, in (0, 1).

    Raises
    ------
    ValueError
        Fewer than 10 samples in contact, or positions spanning less than 1 um (with
        the span found).
    """
    level = check_range("level", level, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
    threshold = check_positive("threshold", threshold, "N")
    x = np.asarray(x, dtype=float).ravel()
    f = np.asarray(f, dtype=float).ravel()
    on = f > threshold
    n = int(on.sum())
    if n < 10:
        raise ValueError(f"contact fit: {n} samples above {threshold:g} N; need at least 10 "
                         "in contact")
    span = float(np.ptp(x[on]))
    if span < 1e-6:
        raise ValueError(f"contact fit: the positions in contact span {1e6 * span:.3g} um; "
                         "the stiffness needs a log that presses to different depths (an "
                         "impact, a step)")
    # Selecting samples by the force biases the fit (near the threshold only the samples
    # whose noise is positive pass); the second pass selects by position, the regressor,
    # beyond where the first fit puts the force at the threshold.
    for _ in range(2):
        a, c, xm, cov, r, n = _line_fit(x[on], f[on])
        on = x > xm - c / a + threshold / a
        n = int(on.sum())
        if n < 10:
            raise ValueError(f"contact fit: {n} samples beyond the fitted surface; need 10")
    a, c, xm, cov, r, n = _line_fit(x[on], f[on])
    x_e = xm - c / a
    g = np.array([c / a ** 2, -1.0 / a])
    sx = math.sqrt(max(float(g @ cov @ g), 0.0))
    return {"k_e": Estimate.from_std(a, math.sqrt(cov[0, 0]), n - 2, level),
            "x_e": Estimate.from_std(x_e, sx, n - 2, level),
            "n_samples": n, "residual_rms_N": math.sqrt(float(r @ r) / n)}


def static_segments(log: RecordedLog, *, min_samples: int = 20, max_rate: float = 1e-3
                    ) -> list[slice]:
    """Runs of at least ``min_samples`` samples in which the TCP's orientation changes by
    less than ``max_rate`` rad per sample and its position by less than ``max_rate`` m
    per sample (the robot holding a pose)."""
    if log.tcp_R is None:
        raise LogError(f"{log.source}: static poses need the TCP orientation (pose topic or "
                       "'tcp_abc' columns)")
    R = log.tcp_R
    dR = np.linalg.norm((R[1:] - R[:-1]).reshape(len(R) - 1, -1), axis=1)
    dp = np.linalg.norm(np.diff(log.tcp_xyz, axis=0), axis=1) if log.tcp_xyz is not None \
        else np.zeros_like(dR)
    still = np.concatenate([[False], (dR < max_rate) & (dp < max_rate)])
    segs, start = [], None
    for i, s in enumerate(np.append(still, False)):
        if s and start is None:
            start = i
        elif not s and start is not None:
            if i - start >= min_samples:
                segs.append(slice(start, i))
            start = None
    return segs


def identify_tool_from_log(log: RecordedLog, *, min_samples: int = 20, level: float = 0.95
                           ) -> tuple[IdentificationResult, dict[str, Estimate]]:
    """The tool from the static poses of a log (raw wrench, TCP orientation = sensor's).

    Each static segment's mean wrench is one pose of
    :func:`~drake_grind.models.gravity.identify_tool_gravity`. The intervals are those of
    its two linear least-squares steps (weight from the forces, centre of mass from the
    torques), from their residuals.

    Returns
    -------
    (IdentificationResult, dict)
        The identification and ``{"weight", "com_x", "com_y", "com_z"}`` estimates (N, m).

    Raises
    ------
    LogError
        No raw wrench, fewer than 3 static poses.
    """
    if log.wrench is None:
        raise LogError(f"{log.source}: the tool identification needs the raw wrench")
    segs = static_segments(log, min_samples=min_samples)
    if len(segs) < 3:
        raise LogError(f"{log.source}: {len(segs)} static pose(s) of at least {min_samples} "
                       "samples; the identification needs at least 3 (hold each pose still)")
    Rs = [log.tcp_R[s].mean(axis=0) for s in segs]
    Rs = [np.linalg.svd(R)[0] @ np.linalg.svd(R)[2] for R in Rs]  # nearest rotation
    W = np.array([log.wrench[s].mean(axis=0) for s in segs])
    ident = identify_tool_gravity(Rs, W)
    std_w, std_c, dof_f, dof_t = identification_std(Rs, W, ident)
    m = ident.model
    est = {"weight": Estimate.from_std(m.weight, std_w, dof_f, level)}
    for k, axis in enumerate("xyz"):
        est[f"com_{axis}"] = Estimate.from_std(m.com_S[k], std_c[k], dof_t, level)
    return ident, est


def read_heights(path) -> np.ndarray:
    """Heights of a measured surface, m: ``.npz`` with ``height_m`` (a run's
    ``removal_map.npz``) or ``z_mm``; ``.csv`` / ``.txt`` plain heights in um (a map, one
    row a line, or a profilometer line, one value a line; ``#`` comments)."""
    p = Path(path)
    if not p.is_file():
        raise LogError(f"{p}: no such file")
    if p.suffix == ".npz":
        with np.load(p) as z:
            if "height_m" in z.files:
                return np.asarray(z["height_m"], dtype=float)
            if "z_mm" in z.files:
                return 1e-3 * np.asarray(z["z_mm"], dtype=float)
            raise LogError(f"{p}: no 'height_m' or 'z_mm' array; it has {', '.join(z.files)}")
    try:
        return 1e-6 * np.loadtxt(p, delimiter="," if p.suffix == ".csv" else None, ndmin=1)
    except ValueError as e:
        raise LogError(f"{p}: not a table of heights in um ({str(e).splitlines()[0]})") from None


def fit_preston(before, after, *, force, duration: float, area: float,
                feed_speed: float, spin_rps: float = DEFAULT_SPIN_RPS,
                level: float = 0.95) -> dict:
    """The Preston coefficient from a measured removal, m^2/N, with its interval.

    ``K_p = d A / (F (<v> + v_f) T)`` (:func:`calibrate_preston_coefficient`) with ``d``
    the mean of ``before - after`` over the measured points. Its relative standard error
    combines the mean depth's (``std(d_i) / (d sqrt(n))``) and the force's
    (``std(F_k) / (F sqrt(m))``) when ``force`` is the run's samples.

    Parameters
    ----------
    before, after : array_like
        Heights at the same points before and after, m (same shape).
    force : float or array_like
        The run's normal force while grinding, N (a value, or its samples).
    duration : float
        Grinding time over the measured area, s.
    area : float
        The area ground in that time, m^2.
    feed_speed : float
        m/s.
    spin_rps : float
        Wheel spin, rev/s.
    level : float
        Confidence level.

    Raises
    ------
    ValueError
        Shapes differ, or no removal was measured (mean depth <= 0).
    """
    b = np.asarray(before, dtype=float)
    a = np.asarray(after, dtype=float)
    if b.shape != a.shape:
        raise ValueError(f"before {b.shape} and after {a.shape} must be measured at the same "
                         "points (same shape)")
    d = (b - a).ravel()
    d = d[np.isfinite(d)]
    if d.size < 2 or not d.mean() > 0.0:
        raise ValueError(f"no removal measured: the mean of before - after is "
                         f"{1e6 * d.mean() if d.size else math.nan:.4g} um over {d.size} points")
    fs = np.atleast_1d(np.asarray(force, dtype=float))
    F = float(fs.mean())
    k = calibrate_preston_coefficient(float(d.mean()), F, duration, area, spin_rps, feed_speed)
    rel_d = float(d.std(ddof=1)) / (d.mean() * math.sqrt(d.size))
    rel_f = float(fs.std(ddof=1)) / (F * math.sqrt(fs.size)) if fs.size > 1 else 0.0
    rel = math.sqrt(rel_d ** 2 + rel_f ** 2)
    return {"k_p": Estimate.from_std(k, k * rel, d.size - 1, level),
            "mean_depth_m": float(d.mean()), "n_points": int(d.size), "force_N": F}


def tool_yaml(ident: IdentificationResult, est: dict[str, Estimate]) -> str:
    """A tool model as YAML (read back by :func:`read_tool_yaml`), intervals as comments."""
    m = ident.model
    lines = ["# the tool identified from the static poses of a log (drake-grind calibrate)",
             f"# weight {est['weight'].value:.6g} N, {100 * est['weight'].level:g} % interval "
             f"[{est['weight'].low:.6g}, {est['weight'].high:.6g}] N",
             *(f"# com_{a} {1e3 * est[f'com_{a}'].value:.4f} mm, interval "
               f"[{1e3 * est[f'com_{a}'].low:.4f}, {1e3 * est[f'com_{a}'].high:.4f}] mm"
               for a in "xyz"),
             f"# {ident.n_poses} poses, force residual RMS {ident.force_residual_rms_N:.3g} N, "
             f"torque residual RMS {ident.torque_residual_rms_Nm:.3g} N m",
             f"weight_N: {m.weight!r}",
             f"com_S_m: {list(m.com_S)!r}",
             f"force_bias_N: {list(m.force_bias_S)!r}",
             f"torque_bias_Nm: {list(m.torque_bias_S)!r}"]
    return "\n".join(lines) + "\n"


def read_tool_yaml(path) -> ToolGravityModel:
    """The tool model of :func:`tool_yaml`'s file (``--tool``)."""
    p = Path(path)
    if not p.is_file():
        raise LogError(f"--tool {p}: no such file")
    d = yaml.safe_load(p.read_text()) or {}
    missing = [k for k in ("weight_N", "com_S_m") if k not in d]
    if missing:
        raise LogError(f"--tool {p}: missing {', '.join(missing)} (`drake-grind "
                       "calibrate LOG` writes it from a log's static poses)")
    return ToolGravityModel(weight=d["weight_N"], com_S=d["com_S_m"],
                            force_bias_S=d.get("force_bias_N", (0.0, 0.0, 0.0)),
                            torque_bias_S=d.get("torque_bias_Nm", (0.0, 0.0, 0.0)))


def _log_normal_force(log: RecordedLog, tool: ToolGravityModel | None) -> np.ndarray:
    """The normal force of a log: its own, or the wrench compensated with ``tool`` (none:
    a wrench already free of the tool's weight), ``f_n = -F_z``."""
    if log.force is not None:
        return log.force
    if tool is None:
        return -log.wrench[:, 2]
    if log.tcp_R is None:
        raise LogError(f"{log.source}: compensating the wrench needs the TCP orientation")
    return np.array([tool.normal_force(tool.compensate(w, R))
                     for w, R in zip(log.wrench, log.tcp_R, strict=True)])


def calibrate(log: RecordedLog, scenario, *, tool: ToolGravityModel | None = None,
              threshold: float = 0.5, preston: dict | None = None, level: float = 0.95
              ) -> tuple[dict, list[str], tuple | None]:
    """Everything a log (and a measured removal) calibrates, for ``drake-grind calibrate``.

    Parameters
    ----------
    log : RecordedLog
    scenario : LineScenario, ArmScenario or JobScenario
        The scenario of the run (its origin along the tool axis, its keys to set).
    tool : ToolGravityModel, optional
        To compensate a raw wrench for the contact fit (else the static poses' own).
    threshold : float
        Contact threshold of the fit, N.
    preston : dict, optional
        ``before``, ``after`` (heights, m), ``duration`` (s), ``area`` (m^2); the force is
        the log's in contact, the feed speed the scenario's.
    level : float

    Returns
    -------
    (report, overrides, tool_identification)
        ``report``: each estimate as a dict (value, std, low, high, level) by name;
        ``overrides``: ``key=value`` strings of the calibrated scenario;
        ``tool_identification``: ``(IdentificationResult, estimates)`` or None.
    """
    from drake_grind.config import ArmScenario, JobScenario, LineScenario
    from drake_grind.systems.force_controller import initial_position

    report, overrides, ident = {}, [], None
    if log.wrench is not None and log.tcp_R is not None:
        try:
            ident = identify_tool_from_log(log, level=level)
        except (LogError, ValueError) as e:
            report["tool"] = f"not identified: {e}"
        else:
            report.update({f"tool_{k}": v.as_dict() for k, v in ident[1].items()})
            if tool is None:
                tool = ident[0].model
    x = log.tool_axis_position(initial_position(scenario)) \
        if (log.position is not None or log.tcp_xyz is not None) else None
    f = _log_normal_force(log, tool if log.force is None else None)
    fit = None
    if x is None:
        report["contact"] = "not fitted: the log has no position along the tool axis"
    else:
        try:
            fit = fit_contact(x, f, threshold=threshold, level=level)
        except ValueError as e:
            report["contact"] = f"not fitted: {e}"
    if fit is not None:
        k, xe = fit["k_e"].value, fit["x_e"].value
        report["k_e_N_per_m"] = fit["k_e"].as_dict()
        report["x_e_m"] = fit["x_e"].as_dict()
        report["contact_samples"] = fit["n_samples"]
        report["contact_residual_rms_N"] = fit["residual_rms_N"]
        if isinstance(scenario, LineScenario):
            overrides += [f"environment.k_e={k!r}", f"environment.x_e={xe!r}"]
        elif isinstance(scenario, ArmScenario):
            overrides += [f"surface.k_e={k!r}", f"surface.x_e={xe!r}"]
        elif isinstance(scenario, JobScenario):
            overrides += [f"workpiece.k_e={k!r}", f"path.k_nominal={k!r}",
                          f"disturbances.part_offset_mm={-1e3 * xe!r}"]
    if preston is not None:
        on = f > threshold
        feed = scenario.path.feed_speed if isinstance(scenario, JobScenario) else \
            preston.get("feed_speed", 0.0)
        spin = getattr(getattr(scenario, "removal", None), "spin_rps", 0.0) or DEFAULT_SPIN_RPS
        pr = fit_preston(preston["before"], preston["after"], force=f[on] if on.any() else f,
                         duration=preston["duration"], area=preston["area"],
                         feed_speed=feed, spin_rps=spin, level=level)
        report["k_p_m2_per_N"] = pr["k_p"].as_dict()
        report["removal_mean_depth_um"] = 1e6 * pr["mean_depth_m"]
        report["removal_points"] = pr["n_points"]
        report["removal_force_N"] = pr["force_N"]
        if isinstance(scenario, JobScenario):
            overrides.append(f"removal.k_p={pr['k_p'].value!r}")
    return report, overrides, ident
