"""Time-parameterisation of a blended path: jerk-limited speed plateaus within the limits.

A robot controller runs its programmed speed where it can and slows where a limit binds.
:class:`SpeedProfile` does that along a :class:`~drake_grind.models.blending.BlendedPath`:

- Each piece of the path (a straight segment or a corner's blend) gets a **speed cap**: the
  programmed feed ``v_p``; in a blend also ``sqrt(a_max / kappa_max)`` (the centripetal
  acceleration ``v^2 kappa``) and ``(j_max / max|p'''(s)|)^(1/3)`` (its rate); and any cap
  the caller adds per piece (the arm's joint speed and acceleration limits, from the joint
  path: :func:`drake_grind.job.timing.joint_limits`). Stops (the path's ends, exact
  stops, unblended corners, a job's pass reversals) have the cap 0.
- Each piece runs at a **plateau** ``w_k <= cap_k``; between plateaus the speed changes by a
  jerk-limited S-curve (jerk ``+-j_max``, acceleration up to ``a_max``, starting and ending
  at zero acceleration), always inside the piece with the higher plateau (decelerate before
  a slower piece, accelerate after it). A plateau is lowered (bisection) until its piece is
  long enough for its transitions. A blend never holds a transition (its plateau is at most
  its neighbours'), so along a blend the speed is constant and the acceleration is the
  centripetal one alone.

An S-curve from ``v0`` to ``v1`` (``dv = |v1 - v0|``) takes ``T = dv / a + a / j`` when
``dv >= a^2 / j`` (else ``2 sqrt(dv / j)``, peak acceleration ``sqrt(dv j)``) and covers
``(v0 + v1) T / 2``. The profile is stored as knots of constant jerk, so the arc length
``s(t)`` is a cubic between knots, evaluated exactly.

The result is not time-optimal (TOPP would ride the limits everywhere and switch the
acceleration in steps); it is what a controller's look-ahead does: the programmed speed
wherever the limits allow, bounded jerk everywhere.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

__all__ = ["SpeedProfile", "scurve_time", "scurve_distance"]


def scurve_time(dv: float, a_max: float, j_max: float) -> float:
    """Duration of a jerk-limited speed change of ``dv`` (m/s) from and to rest in
    acceleration, s."""
    dv = abs(float(dv))
    if dv >= a_max * a_max / j_max:
        return dv / a_max + a_max / j_max
    return 2.0 * math.sqrt(dv / j_max)


def scurve_distance(v0: float, v1: float, a_max: float, j_max: float) -> float:
    """Path length of a jerk-limited speed change from ``v0`` to ``v1`` (m/s), m."""
    return 0.5 * (v0 + v1) * scurve_time(v1 - v0, a_max, j_max)


class SpeedProfile:
    """The speed along a blended path: plateaus joined by jerk-limited S-curves.

    Parameters
    ----------
    path : BlendedPath
        The path (its pieces and its stops).
    feed_speed : float
        Programmed speed, m/s (> 0).
    max_acceleration : float
        Tool acceleration limit along and across the path, m/s^2 (> 0).
    max_jerk : float
        Tool jerk limit, m/s^3 (> 0).
    start_time : float
        When the motion starts (at rest at arc length 0), s.
    stops : iterable of int, optional
        More taught points where the motion stops (a job's pass reversals), beside the
        path's own :attr:`BlendedPath.stops`.
    caps : array_like (n_pieces,), optional
        A further speed cap of every piece, m/s (the arm's joint limits).

    Attributes
    ----------
    caps : ndarray
        Each piece's cap, m/s, and :attr:`cap_reason` what set it (``"feed"``,
        ``"acceleration"``, ``"jerk"``, ``"joints"``).
    plateau : ndarray
        Each piece's plateau speed, m/s.
    end_time : float
        When the motion ends (at rest at the path's end), s.
    """

    def __init__(self, path, feed_speed: float, max_acceleration: float, max_jerk: float,
                 start_time: float = 0.0, *, stops=(), caps=None):
        for name, v in (("feed_speed", feed_speed), ("max_acceleration", max_acceleration),
                        ("max_jerk", max_jerk)):
            if not v > 0.0:
                raise ValueError(f"{name} must be > 0, got {v!r}")
        self.path = path
        self.feed_speed = v_p = float(feed_speed)
        self.a_max = a = float(max_acceleration)
        self.j_max = j = float(max_jerk)
        self.start_time = float(start_time)
        pieces = path.pieces
        cap = np.full(len(pieces), v_p)
        reason = ["feed"] * len(pieces)
        self._curvature = np.zeros(len(pieces))  # each blend's peak curvature, 1/m
        for k, pc in enumerate(pieces):
            if pc.kind == "blend":
                k2, k3 = path.blend_derivative_bounds(pc)
                self._curvature[k] = k2
                for v, why in ((math.sqrt(a / k2) if k2 > 0 else math.inf, "acceleration"),
                               ((j / k3) ** (1.0 / 3.0) if k3 > 0 else math.inf, "jerk")):
                    if v < cap[k]:
                        cap[k], reason[k] = v, why
        if caps is not None:
            extra = np.asarray(caps, dtype=float)
            if extra.shape != cap.shape:
                raise ValueError(f"caps needs one speed per piece ({cap.size}), "
                                 f"got {extra.shape}")
            for k in np.flatnonzero(extra < cap):
                cap[k], reason[k] = extra[k], "joints"
        self.caps, self.cap_reason = cap, reason
        blended = [int(i) for i in stops if path.zones[int(i)] > 0.0]
        if blended:
            raise ValueError(f"taught point {blended[0]} is blended (zone "
                             f"{1e3 * path.zones[blended[0]]:.1f} mm): a stop there must be an "
                             "exact stop of the path")
        self.stop_points = sorted(set(path.stops) | {int(i) for i in stops})
        self._solve()
        self._knots()

    # -- the plateaus ----------------------------------------------------------------
    def _solve(self):
        """Intervals (pieces and zero-length stops) and their plateaus."""
        path = self.path
        s_stop = {float(path.s_taught[i]) for i in self.stop_points}
        ivs = []  # (s0, s1, cap, kind)
        stops_sorted = sorted(s_stop)
        j = 0
        for k, pc in enumerate(path.pieces):
            while j < len(stops_sorted) and stops_sorted[j] <= pc.s0 + 1e-12:
                ivs.append((stops_sorted[j], stops_sorted[j], 0.0, "stop"))
                j += 1
            ivs.append((pc.s0, pc.s1, float(self.caps[k]), pc.kind))
        while j < len(stops_sorted):
            ivs.append((stops_sorted[j], stops_sorted[j], 0.0, "stop"))
            j += 1
        n = len(ivs)
        L = np.array([b - a for a, b, _, _ in ivs])
        kind = [iv[3] for iv in ivs]
        w = np.array([iv[2] for iv in ivs])
        a, jm = self.a_max, self.j_max

        def need(k, wk):
            e = min(w[k - 1], wk) if k > 0 else 0.0
            x = min(w[k + 1], wk) if k < n - 1 else 0.0
            return scurve_distance(e, wk, a, jm) + scurve_distance(wk, x, a, jm)

        for _ in range(10000):
            changed = False
            for k in list(range(n)) + list(range(n - 1, -1, -1)):
                if kind[k] == "stop":
                    continue
                wk = w[k]
                if kind[k] == "blend":  # constant speed through a blend
                    lo = min(w[k - 1] if k > 0 else 0.0, w[k + 1] if k < n - 1 else 0.0)
                    wk = min(wk, lo)
                if need(k, wk) > L[k] * (1.0 + 1e-12) + 1e-15:
                    lo_w, hi_w = 0.0, wk
                    for _ in range(60):
                        mid = 0.5 * (lo_w + hi_w)
                        if need(k, mid) <= L[k]:
                            lo_w = mid
                        else:
                            hi_w = mid
                    wk = lo_w
                if wk < w[k] - 1e-15:
                    w[k] = wk
                    changed = True
            if not changed:
                break
        self._ivs, self._L, self._kind, self._w = ivs, L, kind, w
        self.plateau = np.array([w[k] for k in range(n) if kind[k] != "stop"])

    def _knots(self):
        """Knots ``(t, s, v, acc, jerk)`` of constant jerk from the plateaus."""
        a, jm = self.a_max, self.j_max
        ivs, w, n = self._ivs, self._w, len(self._ivs)
        t, s = self.start_time, 0.0
        knots = []

        def ramp(v0, v1):
            nonlocal t, s
            dv = v1 - v0
            if abs(dv) <= 0.0:
                return
            sg = 1.0 if dv > 0 else -1.0
            ap = min(a, math.sqrt(abs(dv) * jm))
            tj = ap / jm
            tc = max(abs(dv) / ap - tj, 0.0)
            v, acc = v0, 0.0
            for dur, jerk in ((tj, sg * jm), (tc, 0.0), (tj, -sg * jm)):
                if dur <= 0.0:
                    continue
                knots.append((t, s, v, acc, jerk))
                s += v * dur + 0.5 * acc * dur**2 + jerk * dur**3 / 6.0
                v += acc * dur + 0.5 * jerk * dur**2
                acc += jerk * dur
                t += dur

        for k in range(n):
            s0, s1, _, kind = ivs[k]
            if kind == "stop":
                continue
            s = s0  # absorbs the rounding of the ramps
            wk = w[k]
            e = min(w[k - 1], wk) if k > 0 else 0.0
            x = min(w[k + 1], wk) if k < n - 1 else 0.0
            ramp(e, wk)
            cruise = (s1 - s0) - scurve_distance(e, wk, a, jm) - scurve_distance(wk, x, a, jm)
            if cruise > 0.0 and wk > 0.0:
                knots.append((t, s, wk, 0.0, 0.0))
                t += cruise / wk
                s += cruise
            ramp(wk, x)
        knots.append((t, self.path.length, 0.0, 0.0, 0.0))
        k = np.array(knots)
        self._t, self._s, self._v, self._a, self._j = (k[:, i].copy() for i in range(5))
        self._knot_list = [tuple(map(float, row)) for row in knots]
        self._t_list = [row[0] for row in self._knot_list]
        self.end_time = float(t)

    def s_at(self, t: float) -> float:
        """Arc length at time ``t`` (a scalar; the 1 kHz path), m."""
        if t <= self.start_time:
            return 0.0
        if t >= self.end_time:
            return self.path.length
        t0, s0, v, acc, jerk = self._knot_list[bisect.bisect_right(self._t_list, t) - 1]
        tau = t - t0
        return min(s0 + tau * (v + tau * (0.5 * acc + tau * jerk / 6.0)), self.path.length)

    def s_at_times(self, times) -> np.ndarray:
        """:meth:`s_at` of an array of times, m: the same knots and the same operations
        (equal to it bit for bit; :meth:`s` sums the cubic otherwise)."""
        t = np.asarray(times, dtype=float)
        i = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, len(self._t) - 1)
        tau = t - self._t[i]
        out = np.minimum(self._s[i] + tau * (self._v[i] + tau * (0.5 * self._a[i]
                                                               + tau * self._j[i] / 6.0)),
                         self.path.length)
        return np.where(t <= self.start_time, 0.0,
                        np.where(t >= self.end_time, self.path.length, out))

    def peak_acceleration(self) -> float:
        """The largest acceleration of the TCP along the profile, m/s^2: the ramps'
        (tangential; the acceleration is piecewise linear in time, so its extremes are at
        the knots) or a blend's centripetal ``w^2 kappa_max`` (the blends hold no ramp)."""
        tangential = float(np.abs(self._a).max()) if self._a.size else 0.0
        normal = float(np.max(self.plateau**2 * self._curvature, initial=0.0))
        return max(tangential, normal)

    # -- evaluation ------------------------------------------------------------------
    def _at(self, times):
        t = np.asarray(times, dtype=float)
        i = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, len(self._t) - 1)
        tau = np.clip(t - self._t[i], 0.0, None)
        last = i == len(self._t) - 1
        tau = np.where(last, 0.0, np.minimum(tau, np.append(np.diff(self._t), 0.0)[i]))
        tau = np.where(t < self.start_time, 0.0, tau)
        return i, tau

    def s(self, times):
        """Arc length at ``times`` (s), m; 0 before the start, the length after the end."""
        i, tau = self._at(times)
        out = (self._s[i] + self._v[i] * tau + 0.5 * self._a[i] * tau**2
               + self._j[i] * tau**3 / 6.0)
        out = np.where(np.asarray(times) < self.start_time, 0.0, out)
        return np.clip(out, 0.0, self.path.length)

    def speed(self, times):
        """Speed along the path at ``times``, m/s."""
        i, tau = self._at(times)
        v = self._v[i] + self._a[i] * tau + 0.5 * self._j[i] * tau**2
        return np.where(np.asarray(times) < self.start_time, 0.0, np.maximum(v, 0.0))

    def acceleration(self, times):
        """Acceleration along the path (tangential) at ``times``, m/s^2."""
        i, tau = self._at(times)
        acc = self._a[i] + self._j[i] * tau
        return np.where(np.asarray(times) < self.start_time, 0.0, acc)

    def time_at(self, s_query):
        """When the path reaches arc length ``s_query`` (m) first, s (bisection on the
        cubic of its knot)."""
        sq = np.atleast_1d(np.asarray(s_query, dtype=float))
        i = np.clip(np.searchsorted(self._s, sq, side="right") - 1, 0, len(self._s) - 2)
        lo = np.zeros_like(sq)
        hi = self._t[i + 1] - self._t[i]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            val = (self._s[i] + self._v[i] * mid + 0.5 * self._a[i] * mid**2
                   + self._j[i] * mid**3 / 6.0)
            below = val < sq
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        out = self._t[i] + 0.5 * (lo + hi)
        out = np.where(sq <= 0.0, self.start_time, out)
        out = np.where(sq >= self.path.length, self.end_time, out)
        return out if np.ndim(s_query) else float(out[0])
