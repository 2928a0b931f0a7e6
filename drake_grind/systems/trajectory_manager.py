"""Dynamic trajectory planning over taught points (paper Section 4.3).

The :class:`TrajectoryManager` holds the taught points (TCP poses on the
nominal surface), moves the TCP along their blended, time-parameterised path
(:class:`PathTiming`: corners blended within a zone, the programmed speed wherever the
tool's and the arm's limits allow), lets the force
controller correct the current point along the tool axis, and compensates the
NEXT taught point with the surface offset estimated so far::

    taught points     X_i                         (nominal surface, tool axis z_i into it)
    nominal pose      X_n(t) = X_blend(s(t))          (s(t): the speed profile along the path)
    controller input  x = (p_WT - p_n(t)) . z_n(t)             (0 on the nominal surface)
    compensation      c_{i+1} = x - f / k_nom                  measured when point i is passed
    reference_offset  c(t) ramps from c_i to c_{i+1} over the segment to point i+1

Point ``i`` is passed where the blended path comes closest to it (the middle of its blend);
the segment to point ``i+1`` runs from there to the middle of the next blend, and the
ramp of the compensation follows the arc length along it, whatever the speed.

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
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_grind.models.blending import BlendedPath
from drake_grind.models.path_timing import SpeedProfile
from drake_grind.systems._common import measure_tool_rows

__all__ = ["TrajectoryManager", "PathTiming", "SampledNominal"]


class PathTiming:
    """The timed TCP path: taught poses blended at their corners and run within the limits.

    The TCP dwells at the first pose until ``start_time``, then follows the
    :class:`~drake_grind.models.blending.BlendedPath` of the poses (straight segments, a
    quintic blend in each corner's zone, exact stops where asked) at the speed of a
    :class:`~drake_grind.models.path_timing.SpeedProfile`: the programmed ``feed_speed``
    wherever the tool's acceleration and jerk limits (and the caller's per-piece caps, the
    arm's joint limits) allow, to rest at the stops (the path's ends, exact stops, a job's
    pass reversals, any corner without a zone), and stops at the last pose.
    ``breaks[i]`` is when taught point ``i`` is passed (the middle of its blend).

    Parameters
    ----------
    poses : sequence of RigidTransform
        Taught TCP poses ``X_WT_i`` (at least 2; consecutive positions distinct).
    feed_speed : float
        Programmed speed along the path, m/s.
    start_time : float
        When the motion starts, s.
    zone : float, optional
        Every corner's blend zone, m (clipped at half of each adjacent segment; 0: no
        blending, the TCP stops at every corner).
    exact : sequence of int, optional
        Interior taught points passed exactly, at rest (``fine``).
    stops : sequence of int, optional
        Further taught points where the TCP stops (a job's pass reversals; unblended).
    max_acceleration, max_jerk : float
        The tool's acceleration (m/s^2) and jerk (m/s^3) limits along and across the path.
    caps : array_like, optional
        A speed cap per piece of the blended path, m/s (the arm's joint limits).
    blended : BlendedPath, optional
        The blended path of these poses, zone and exact stops, if already made (it does
        not depend on the speed: a planner trying several feed speeds makes it once).
    """

    def __init__(self, poses, feed_speed: float, start_time: float, *, zone: float = 0.0,
                 exact=(), stops=(), max_acceleration: float, max_jerk: float, caps=None,
                 blended: BlendedPath | None = None):
        self.path = blended if blended is not None else BlendedPath(poses, zone, exact=exact)
        self.profile = SpeedProfile(self.path, feed_speed, max_acceleration, max_jerk,
                                    start_time, stops=stops, caps=caps)
        self.feed_speed = float(feed_speed)
        self.start_time = float(start_time)
        self.length = self.path.length
        self.stops = self.profile.stop_points
        self.cumulative = self.path.s_taught  # arc length at each taught point, m
        self.breaks = np.asarray(self.profile.time_at(self.path.s_taught), dtype=float)
        self.end_time = float(self.profile.end_time)
        self._s_list = self.cumulative.tolist()
        self._last_t, self._last_X = None, None  # a cache, not state: pose(t) is pure
        self._last = len(self._s_list) - 2

    def s_at(self, times) -> np.ndarray:
        """Arc length along the blended path at ``times``, m."""
        return self.profile.s(times)

    def progress_at(self, times) -> np.ndarray:
        """:meth:`progress` of an array of times."""
        return np.clip(self.profile.s(times) / self.length, 0.0, 1.0)

    def index_at(self, times) -> np.ndarray:
        """The segment index of :meth:`locate` of an array of times (as floats)."""
        return self.path.taught_index(self.profile.s(times)).astype(float)

    def pose(self, t: float) -> RigidTransform:
        """The TCP pose on the timed path at time t (the last one is kept: the manager asks
        for each step's twice, for its output and for the measured position)."""
        if t != self._last_t:
            self._last_t, self._last_X = t, self.path.pose(self.profile.s_at(t))
        return self._last_X

    def pose_rows_at(self, times) -> np.ndarray:
        """:meth:`pose` at an array of times as 3 x 4 matrices ``[R_WT | p_WT]`` (N, 3, 4),
        equal to it (:meth:`SpeedProfile.s_at_times`, :meth:`BlendedPath.pose_rows`)."""
        return self.path.pose_rows(self.profile.s_at_times(times))

    def locate(self, t: float) -> tuple[int, float]:
        """Segment index ``i`` (from point i to i+1) and the fraction along it at time t."""
        s = self.profile.s_at(t)
        i = min(max(bisect.bisect_right(self._s_list, s) - 1, 0), self._last)
        s0, s1 = self.cumulative[i], self.cumulative[i + 1]
        return i, min(max((s - s0) / (s1 - s0), 0.0), 1.0)

    def progress(self, t: float) -> float:
        """Fraction of the path length travelled at time t (0 to 1)."""
        return min(max(self.profile.s_at(t) / self.length, 0.0), 1.0)


class SampledNominal:
    """The nominal pose of a :class:`PathTiming` on the controller's clock, computed ahead.

    On the grid ``t_k = k h`` (``h`` the manager's period; the times of the 1 kHz events,
    which Drake computes as ``k h``) the pose is read from a table of ``block`` samples
    made at once with :meth:`PathTiming.pose_rows_at` (numpy, the same operations as
    :meth:`PathTiming.pose`: equal to it, at half its cost a sample); any other time is
    computed by :meth:`PathTiming.pose`. The table is a cache of a pure function of time:
    one block is kept (a long job's memory does not grow with its length).

    Parameters
    ----------
    timing : PathTiming
        The timed path.
    period : float
        The grid's step ``h``, s.
    block : int
        Samples computed at once.
    """

    def __init__(self, timing: PathTiming, period: float, block: int = 1000):
        self._timing = timing
        self._h = float(period)
        self._block = int(block)
        self._k0 = None  # the block's first sample
        self._rows = []  # its poses, each three rows [r0, r1, r2, p] of floats
        self.misses = 0  # times off the grid (computed exactly)

    def rows(self, t: float) -> list:
        """``X_WT(t)`` as three rows ``[R_i0, R_i1, R_i2, p_i]`` of floats."""
        k = round(t / self._h)
        if k * self._h != t:
            self.misses += 1
            return self._timing.pose(t).GetAsMatrix34().tolist()
        i = k - self._k0 if self._k0 is not None else -1
        if not 0 <= i < len(self._rows):
            self._k0, i = k, 0
            times = np.arange(k, k + self._block) * self._h
            self._rows = self._timing.pose_rows_at(times).tolist()
        return self._rows[i]

    def pose(self, t: float) -> RigidTransform:
        """``X_WT(t)`` as a RigidTransform."""
        M = np.array(self.rows(t))
        return RigidTransform(RotationMatrix(M[:, :3]), M[:, 3])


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

    ``timing`` is the :class:`PathTiming` of the taught poses: the blended, time-parameterised
    path the nominal pose follows, read at the controller's steps from a
    :class:`SampledNominal` of it (computed a block of steps ahead, equal to ``timing.pose``).
    """

    def __init__(self, timing: PathTiming, X_ST: RigidTransform, tool_body_index, *,
                 period: float, k_nominal: float, compensate: bool = True,
                 contact_force_threshold: float = 0.5, approach: float = 0.0):
        super().__init__()
        self._X = list(timing.path.poses)
        self._X_ST = X_ST
        self._p_ST = X_ST.translation().tolist()
        self._body = int(tool_body_index)
        self._timing = timing
        self._nominal_samples = SampledNominal(timing, period)
        # Segment i ends at breaks[i + 1]; a little before it, the exact test runs (the
        # profile's inverse, time_at, is a bisection with a rounding error).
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

    def _calc_nominal(self, context, output):
        output.set_value(self._nominal_samples.pose(context.get_time()))

    def _calc_measured(self, context, abstract_value):
        X_WS = self._poses_port.Eval(context)[self._body]
        abstract_value.set_value(measure_tool_rows(
            X_WS.GetAsMatrix34().tolist(), self._p_ST,
            self._nominal_samples.rows(context.get_time())))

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
