"""Dynamic trajectory planning over taught points (paper Section 4.3).

The :class:`TrajectoryManager` holds the taught points (TCP poses on the
nominal surface), moves the TCP along them at the feed speed, lets the force
controller correct the current point along the tool axis, and compensates the
NEXT taught point with the surface offset estimated so far::

    taught points     X_i                         (nominal surface, tool axis z_i into it)
    nominal pose      X_n(t) = interp(X_i, X_{i+1}; s(t))      (feed speed along the path)
    controller input  x = (p_WT - p_n(t)) . z_n(t)             (0 on the nominal surface)
    compensation      c_{i+1} = x - f / k_nom                  measured when point i is passed
    reference_offset  c(t) ramps from c_i to c_{i+1} over the segment to point i+1

``x - f / k_nom`` is where the surface lies along the tool axis from the
measured position and force and a nominal stiffness ``k_nom``: the real part's
offset, which the next point anticipates. The controller's fixed (plain
impedance) reference becomes ``x_d + c(t)``; the adaptive reference ignores
it, since its estimate ``x^_e``, carried from point to point, already is that
compensation (a shifted path on top would count the offset twice). With
``compensate=False`` the offset stays 0 (the paper's "fixed trajectory").
"""

from __future__ import annotations

import bisect

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer
from pydrake.trajectories import PiecewisePose

from drake_grind.systems._common import measure_tool

__all__ = ["TrajectoryManager", "PathTiming"]


class PathTiming:
    """Arc-length timing of taught TCP poses at a feed speed, and the pose between.

    The TCP dwells at the first pose until ``start_time``, then moves at ``feed_speed``
    along the path and stops at the last pose. Drake's ``PiecewisePose.MakeLinear``
    interpolates between the poses (position linear, orientation slerp) in the path's
    constant-speed time ``tau = start_time + s / feed_speed`` (``s`` the path length).

    At the taught points listed in ``stops`` (a zigzag's pass reversals) the TCP comes to
    rest and sets off again: it decelerates at ``acceleration`` over the last
    ``v^2 / (2 a)`` of path before the point and accelerates over the same length after
    it, so the speed is continuous and each stop adds ``v / a`` of time. Elsewhere the
    speed is constant (the motion's start and end, and the path's corners, are steps).
    ``breaks[i]`` is when pose ``i`` is passed.

    Parameters
    ----------
    poses : sequence of RigidTransform
        Taught TCP poses ``X_WT_i`` (at least 2; consecutive positions distinct).
    feed_speed : float
        Speed along the path, m/s.
    start_time : float
        When the motion starts, s.
    stops : sequence of int, optional
        Interior taught points (``0 < i < len(poses) - 1``) where the TCP stops.
    acceleration : float, optional
        The ramp into and out of a stop, m/s^2 (> 0; needed with ``stops``).
    """

    def __init__(self, poses, feed_speed: float, start_time: float, *, stops=(),
                 acceleration: float | None = None):
        poses = list(poses)
        if len(poses) < 2:
            raise ValueError(f"a path needs at least 2 taught points, got {len(poses)}")
        p = np.array([X.translation() for X in poses])
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        same = np.flatnonzero(seg <= 0.0)
        if same.size:
            i = int(same[0])
            raise ValueError(f"taught points {i} and {i + 1} coincide "
                             f"(p = {np.round(p[i], 6).tolist()} m); remove the repeated point")
        self.cumulative = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self.cumulative[-1])
        self.feed_speed = v = float(feed_speed)
        self.start_time = float(start_time)
        tau_breaks = self.start_time + self.cumulative / v
        self._pose = PiecewisePose.MakeLinear(tau_breaks.tolist(), poses)
        self._tau_end = float(tau_breaks[-1])
        self.stops = sorted(int(i) for i in stops)
        self._ramps = []  # (t_stop, tau_stop): the stop's time and its constant-speed time
        if self.stops:
            if acceleration is None or not acceleration > 0.0:
                raise ValueError(f"path.turnaround_acceleration must be > 0 m/s^2 to stop "
                                 f"at taught points, got {acceleration!r}")
            n = len(poses)
            if self.stops[0] <= 0 or self.stops[-1] >= n - 1 or \
                    len(set(self.stops)) != len(self.stops):
                raise ValueError(f"stops must be distinct interior taught points (1 to {n - 2}), "
                                 f"got {self.stops}")
            a = float(acceleration)
            self.acceleration = a
            ramp = v * v / (2.0 * a)  # path length of each ramp, m
            edges = [0.0] + [float(self.cumulative[i]) for i in self.stops] + [self.length]
            gaps = np.diff(edges)
            if np.any(gaps < 2.0 * ramp - 1e-12):
                k = int(np.argmin(gaps))
                raise ValueError(
                    f"a ramp of {1e3 * ramp:.1f} mm (v^2 / 2a at {v} m/s and "
                    f"{a} m/s^2) into and out of each stop needs {2e3 * ramp:.1f} mm between "
                    f"stops; there are {1e3 * gaps[k]:.1f} mm; raise "
                    f"path.turnaround_acceleration")
            self._ramp_tau = v / (2.0 * a)  # constant-speed time of a ramp's length
            self._ramp_t = v / a  # real time of a ramp
            for k, i in enumerate(self.stops):
                tau_k = float(tau_breaks[i])
                # A stop is reached half a stop's extra time (v / 2a) late, after the
                # whole extra time v / a of the stops before it.
                self._ramps.append((tau_k + k * self._ramp_t + self._ramp_tau, tau_k))
            self._ramp_times = [t for t, _ in self._ramps]
            self.breaks = np.array([self.time_at(tau) for tau in tau_breaks])
        else:
            self.acceleration = acceleration
            self.breaks = tau_breaks
        self.end_time = float(self.breaks[-1])

    def time_at(self, tau: float) -> float:
        """When the TCP is where constant speed from ``start_time`` puts it at ``tau``, s."""
        r = self._ramp_tau if self._ramps else 0.0
        for k, (t_k, tau_k) in enumerate(self._ramps):
            if tau <= tau_k - r:
                return float(tau) + k * self._ramp_t
            if tau < tau_k + r:  # on the ramps around stop k
                dt = (2.0 * abs(tau - tau_k) / self.acceleration * self.feed_speed) ** 0.5
                return t_k - dt if tau < tau_k else t_k + dt
        return float(tau) + len(self._ramps) * (self._ramp_t if self._ramps else 0.0)

    def tau(self, t: float) -> float:
        """The constant-speed time of the path's point at time ``t``: ``t`` without stops."""
        if not self._ramps:
            return t
        k = bisect.bisect_right(self._ramp_times, t)  # stops already reached (t_k <= t)
        dt_ramp = self._ramp_t
        if k < len(self._ramps):  # approaching stop k?
            t_k, tau_k = self._ramps[k]
            if t > t_k - dt_ramp:
                d = t_k - t
                return tau_k - 0.5 * self.acceleration * d * d / self.feed_speed
        if k > 0:  # leaving stop k - 1?
            t_k, tau_k = self._ramps[k - 1]
            if t < t_k + dt_ramp:
                d = t - t_k
                return tau_k + 0.5 * self.acceleration * d * d / self.feed_speed
        return t - k * dt_ramp

    def taus(self, times) -> np.ndarray:
        """:meth:`tau` of an array of times."""
        t = np.asarray(times, dtype=float)
        if not self._ramps:
            return t.copy()
        t_k = np.array(self._ramp_times)
        tau_k = np.array([tau for _, tau in self._ramps])
        k = np.searchsorted(t_k, t, side="right")  # stops reached
        out = t - k * self._ramp_t
        a_over_v = 0.5 * self.acceleration / self.feed_speed
        nxt = k < len(t_k)
        kn = np.minimum(k, len(t_k) - 1)
        d = t_k[kn] - t
        approach = nxt & (d < self._ramp_t)
        out = np.where(approach, tau_k[kn] - a_over_v * d * d, out)
        kp = np.maximum(k - 1, 0)
        d = t - t_k[kp]
        leave = (k > 0) & (d < self._ramp_t)
        return np.where(leave, tau_k[kp] + a_over_v * d * d, out)

    def progress_at(self, times) -> np.ndarray:
        """:meth:`progress` of an array of times."""
        return np.clip((self.taus(times) - self.start_time) * self.feed_speed / self.length,
                       0.0, 1.0)

    def index_at(self, times) -> np.ndarray:
        """The segment index of :meth:`locate` of an array of times (as floats)."""
        tau_breaks = self.start_time + self.cumulative / self.feed_speed
        i = np.searchsorted(tau_breaks, self.taus(times), side="right") - 1
        return np.clip(i, 0, len(tau_breaks) - 2).astype(float)

    def pose(self, t: float) -> RigidTransform:
        """The interpolated TCP pose at time t."""
        return self._pose.GetPose(self.tau(t))

    def locate(self, t: float) -> tuple[int, float]:
        """Segment index ``i`` (from point i to i+1) and the fraction along it at time t."""
        tau = self.tau(t)
        i = self._pose.get_segment_index(tau)
        s0, s1 = self.cumulative[i], self.cumulative[i + 1]
        s = (tau - self.start_time) * self.feed_speed
        return i, min(max((s - s0) / (s1 - s0), 0.0), 1.0)

    def progress(self, t: float) -> float:
        """Fraction of the path length travelled at time t (0 to 1)."""
        return min(max((self.tau(t) - self.start_time) * self.feed_speed / self.length, 0.0),
                   1.0)


class TrajectoryManager(LeafSystem):
    """Moves the TCP along taught points; corrects the current one, compensates the next.

    .. pydrake_system::

        name: TrajectoryManager
        input_ports:
        - body_poses
        - position_command
        - force_measured
        output_ports:
        - X_WT_nominal
        - correction_T
        - normal_position
        - sensor_abc
        - index
        - progress
        - compensation
        - reference_offset
        - tcp_position_W

    See the module docstring for the law. Every controller period the manager
    checks whether a taught point has been passed; if so it records the surface
    offset ``x - f / k_nom`` (when ``f`` exceeds ``contact_force_threshold``;
    otherwise nothing is learnt there) and sets the compensation of the next
    point. ``correction_T = [0, 0, x_c]`` is the controller's command, applied
    by the robot interface in the nominal tool frame. ``index`` is the current
    segment (from point i to i+1); ``progress`` the fraction of path length done.

    State: ``[last passed index, c_i, c_{i+1}, learnt offsets count]``; the
    compensations are logged through the ``compensation`` port
    (``[c_i, c_{i+1}]``, m) and fed to the controller as ``reference_offset``.

    ``stops`` and ``acceleration`` are :class:`PathTiming`'s: taught points where the TCP
    comes to rest (a job's pass reversals) and the ramp into and out of them, m/s^2.
    """

    def __init__(self, X_WT_taught: list, X_ST: RigidTransform, tool_body_index, *,
                 feed_speed: float, start_time: float, period: float, k_nominal: float,
                 compensate: bool = True, contact_force_threshold: float = 0.5,
                 approach: float = 0.0, stops=(), acceleration: float | None = None):
        super().__init__()
        self._X = list(X_WT_taught)
        self._X_ST = X_ST
        self._body = int(tool_body_index)
        self._timing = PathTiming(self._X, feed_speed, start_time, stops=stops,
                                  acceleration=acceleration)
        # Segment i ends at breaks[i + 1]; a little before it, the exact test runs (PathTiming's
        # clock maps t to the path's time with a rounding error).
        self._last_segment = len(self._X) - 2
        self._next_break = [b - 1e-9 for b in self._timing.breaks[1:].tolist()]
        self._k_nom = float(k_nominal)
        self._compensate = bool(compensate)
        self._threshold = float(contact_force_threshold)
        self._approach = float(approach)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._cmd_port = self.DeclareVectorInputPort("position_command", 1)
        self._force_port = self.DeclareVectorInputPort("force_measured", 1)
        self._state = self.DeclareDiscreteState(np.array([0.0, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        xd_t = {self.xd_ticket(), self.time_ticket()}
        self._nominal_port = self.DeclareAbstractOutputPort(
            "X_WT_nominal", lambda: AbstractValue.Make(RigidTransform()), self._calc_nominal,
            prerequisites_of_calc=xd_t)
        self._correction_port = self.DeclareVectorOutputPort(
            "correction_T", 3,
            lambda c, o: o.SetFromVector([0.0, 0.0, self._cmd_port.Eval(c)[0]]))
        self._measured = self.DeclareCacheEntry(
            "measured", ValueProducer(allocate=AbstractValue.Make(
                (0.0, (0.0, 0.0, 0.0), np.zeros(3))).Clone,
                                      calc=self._calc_measured),
            prerequisites_of_calc={self.input_port_ticket(self._poses_port.get_index()),
                                   self.xd_ticket(), self.time_ticket()})
        dep = {self._measured.ticket()}
        self._x_port = self.DeclareVectorOutputPort(
            "normal_position", 1, lambda c, o: o.SetAtIndex(0, self._measured.Eval(c)[0]),
            prerequisites_of_calc=dep)
        self._abc_port = self.DeclareVectorOutputPort(
            "sensor_abc", 3, lambda c, o: o.SetFromVector(self._measured.Eval(c)[1]),
            prerequisites_of_calc=dep)
        self._tcp_port = self.DeclareVectorOutputPort(
            "tcp_position_W", 3, lambda c, o: o.SetFromVector(self._measured.Eval(c)[2]),
            prerequisites_of_calc=dep)
        self._index_port = self.DeclareVectorOutputPort(
            "index", 1, lambda c, o: o.SetAtIndex(0, self._timing.locate(c.get_time())[0]),
            prerequisites_of_calc={self.time_ticket()})
        self._progress_port = self.DeclareVectorOutputPort(
            "progress", 1, lambda c, o: o.SetAtIndex(0, self._timing.progress(c.get_time())),
            prerequisites_of_calc={self.time_ticket()})
        self._comp_port = self.DeclareVectorOutputPort(
            "compensation", 2,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).value()[1:3]),
            prerequisites_of_calc={self.xd_ticket()})
        self._offset_port = self.DeclareVectorOutputPort(
            "reference_offset", 1,
            lambda c, o: o.SetAtIndex(0, self._offset(c.get_time(),
                                                      c.get_discrete_state(self._state).value())),
            prerequisites_of_calc=xd_t)

    # Port getters.
    def get_body_poses_input_port(self):
        return self._poses_port

    def get_position_command_input_port(self):
        return self._cmd_port

    def get_force_measured_input_port(self):
        return self._force_port

    def get_X_WT_nominal_output_port(self):
        return self._nominal_port

    def get_correction_T_output_port(self):
        return self._correction_port

    def get_normal_position_output_port(self):
        return self._x_port

    def get_sensor_abc_output_port(self):
        return self._abc_port

    def get_index_output_port(self):
        return self._index_port

    def get_progress_output_port(self):
        return self._progress_port

    def get_compensation_output_port(self):
        return self._comp_port

    def get_tcp_position_W_output_port(self):
        return self._tcp_port

    def get_reference_offset_output_port(self):
        return self._offset_port

    @property
    def timing(self) -> PathTiming:
        return self._timing

    @property
    def taught_poses(self) -> list:
        return list(self._X)

    def _offset(self, t: float, state) -> float:
        """The compensation c(t), m: ramps from c_i to c_{i+1} over the segment after the
        point where c_{i+1} was learnt."""
        i, frac = self._timing.locate(t)
        passed = int(state[0])
        c_i, c_next = float(state[1]), float(state[2])
        if i > passed:
            return c_next
        return c_i + frac * (c_next - c_i)

    def _nominal(self, t: float) -> RigidTransform:
        """The taught path interpolated at time t (position linear, orientation slerp)."""
        return self._timing.pose(t)

    def _calc_nominal(self, context, output):
        output.set_value(self._nominal(context.get_time()))

    def _calc_measured(self, context, abstract_value):
        X_WS = self._poses_port.Eval(context)[self._body]
        abstract_value.set_value(measure_tool(X_WS, self._X_ST,
                                              self._nominal(context.get_time())))

    def _update(self, context, discrete_state):
        t = context.get_time()
        passed = int(context.get_discrete_state(self._state).GetAtIndex(0))
        # Cheap test first (a 1 kHz path): no taught point is passed before the next break.
        if passed >= self._last_segment or t < self._next_break[passed]:
            return
        s = context.get_discrete_state(self._state).value().copy()
        i, _ = self._timing.locate(t)
        if i > passed:
            # Point i has just been passed: the compensation ramping in over the segment
            # that ended there is now fully applied; learn the offset for the next point.
            c_now = s[2]
            new_next = c_now
            f = self._force_port.Eval(context)[0]
            if self._compensate and f > self._threshold:
                x = self._measured.Eval(context)[0]
                new_next = x - f / self._k_nom
                s[3] += 1.0
            s[0], s[1], s[2] = float(i), c_now, new_next
            discrete_state.get_mutable_vector(self._state).SetFromVector(s)
