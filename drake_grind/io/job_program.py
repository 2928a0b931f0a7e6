"""The tuned job as a robot controller sees it: the timed TCP path with the force
set-point, tool axis and tilt at every point, the tool's frame and load, and the tuned
force controller.

Frames: every pose is the TCP frame T in the robot base frame B (the job's world: x ahead
of the robot, z up). T's +z is the tool axis pointing INTO the part (the force direction);
+x follows the travel. The TOOL frame is T in the robot flange frame; the BASE frame is B.
"""

from __future__ import annotations

import dataclasses as dc
import math
import re

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from drake_grind.cell.grinding_cell import solve_start_configuration
from drake_grind.cell.robot_models import (
    SENSOR_MEASURING_OFFSET,
    TCP_OFFSET,
    add_arm_plant,
    add_grinding_arm,
)
from drake_grind.config import ControllerConfig, JobScenario
from drake_grind.job.grinding_job import motion_start_time
from drake_grind.job.planning import plan_job
from drake_grind.job.timing import plan_timing
from drake_grind.models.gravity import STANDARD_GRAVITY
from drake_grind.validation import check_range

__all__ = ["JobProgram", "ToolData", "job_program", "program_name", "tool_data",
           "reference_offset", "damping_ratio"]

@dc.dataclass(frozen=True)
class ToolData:
    """The grinding tool as a robot controller's tool and load data.

    Attributes
    ----------
    X_FT : RigidTransform
        The TCP in the flange frame F (the sensor on the flange axis, the TCP on the
        spindle axis at the wheel's end face), m.
    mass : float
        Tool mass outboard of the F/T sensor's measuring face, kg.
    com_F : ndarray (3,)
        Its centre of mass in F, m.
    com_S : ndarray (3,)
        The same in the sensor's measuring frame S (the F/T frame), m.
    joint_names : tuple of str
        The arm's joints, base to flange (for the ROS 2 parameters).
    """

    X_FT: RigidTransform
    mass: float
    com_F: np.ndarray
    com_S: np.ndarray
    joint_names: tuple = ()

    @property
    def weight(self) -> float:
        """``m g``, N."""
        return self.mass * STANDARD_GRAVITY


@dc.dataclass(frozen=True)
class JobProgram:
    """A timed TCP path in the robot base frame B (SI units).

    Attributes
    ----------
    name : str
        The scenario's name.
    t : ndarray (N,)
        When the TCP is at each point in the simulated run, s (the approach point at 0).
    X_BT : list of RigidTransform
        The TCP pose at each point.
    tilt : ndarray (N,)
        The wheel's tilt from the surface normal, rad.
    f_d : ndarray (N,)
        Force set-point along +z_T from the point on, N (0 before contact).
    speed : ndarray (N,)
        TCP speed of the motion that arrives at the point, m/s (0 at the first).
    blend : ndarray (N,)
        Approximation (blend) distance at the point, m; 0 where the TCP stops.
    kind : tuple of str
        ``approach`` (the stand-off), ``standoff`` (where the slow final approach starts,
        ``approach.standoff`` before the surface), ``contact`` (the first taught point: the force
        controller takes over, dwell), ``path``, ``stop`` (a pass reversal), ``end``,
        ``retract``.
    dwell : float
        Time at the contact point before the motion, s.
    acceleration : float
        The path's largest TCP acceleration (``path.max_acceleration``), m/s^2.
    controller : ControllerConfig
        The tuned force controller.
    tool : ToolData
    k_nominal : float
        The nominal part stiffness the job was planned with, N/m.
    """

    name: str
    t: np.ndarray
    X_BT: list
    tilt: np.ndarray
    f_d: np.ndarray
    speed: np.ndarray
    blend: np.ndarray
    kind: tuple
    dwell: float
    acceleration: float
    controller: ControllerConfig
    tool: ToolData
    k_nominal: float

    @property
    def n_points(self) -> int:
        return len(self.X_BT)

    @property
    def p_BT(self) -> np.ndarray:
        """``(N, 3)`` TCP positions, m."""
        return np.array([X.translation() for X in self.X_BT])

    @property
    def tool_axis_B(self) -> np.ndarray:
        """``(N, 3)`` unit tool axes (+z_T) in B."""
        return np.array([X.rotation().matrix()[:, 2] for X in self.X_BT])


def program_name(name: str, max_len: int = 24) -> str:
    """A robot-language identifier from a scenario name: letters, digits and ``_``,
    starting with a letter, at most ``max_len`` characters (KRL's limit is 24)."""
    s = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not s or not s[0].isalpha():
        s = "job_" + s
    return s[:max_len]


def tool_data(scenario=None) -> ToolData:
    """The tool of ``urdf/tool/grinder.urdf`` (its mass and centre of mass from the plant)
    on the scenario's arm (``arm.model``; default the KR 16), and the arm's joint names."""
    if scenario is None:
        plant = MultibodyPlant(0.0)
        arm = add_grinding_arm(plant)
    else:
        from pydrake.systems.framework import DiagramBuilder

        plant, _, arm = add_arm_plant(DiagramBuilder(), scenario)
    plant.Finalize()
    return _tool_of(arm)


def _tool_of(arm) -> ToolData:
    """The :class:`ToolData` of a finalised plant's arm handles."""
    com_S = np.asarray(arm.tool_com_S, dtype=float)
    offset = np.array([0.0, 0.0, SENSOR_MEASURING_OFFSET])
    X_FT = RigidTransform(RotationMatrix(), offset + [0.0, 0.0, TCP_OFFSET])
    return ToolData(X_FT=X_FT, mass=float(arm.tool_mass), com_F=com_S + offset, com_S=com_S,
                    joint_names=tuple(arm.joint_names))


def job_program(scenario: JobScenario, *, blend_mm: float | None = None) -> JobProgram:
    """The job's timed path, as the simulation runs it (:func:`plan_job`,
    :func:`drake_grind.job.timing.plan_timing` with the arm's joint limits), with the
    stand-off, the dwell, the pass reversals and the retract.

    Parameters
    ----------
    scenario : JobScenario
        A validated job scenario.
    blend_mm : float, optional
        Approximation distance at the path's points, mm, in [0, 50]; default the
        scenario's ``path.blend_zone_mm`` (the corner zone the simulation blends); capped at
        40 % of the shorter neighbouring segment; 0 at the contact point, the stops and the
        end.

    Raises
    ------
    ValueError
        ``blend_mm`` out of range, or the plan is impossible (from :func:`plan_job`).
    """
    pc, ap = scenario.path, scenario.approach
    if blend_mm is None:
        blend_mm = min(pc.blend_zone_mm, 50.0)
    blend_m = 1e-3 * check_range("--blend-mm", blend_mm, 0.0, 50.0, "mm")
    plan = plan_job(scenario)
    t0 = motion_start_time(scenario)
    # The times at the taught points as MakeGrindingJob plans them: the same plant, start
    # configuration and joint limits.
    from pydrake.systems.framework import DiagramBuilder

    plant, _, arm = add_arm_plant(DiagramBuilder(), scenario)
    plant.Finalize()
    X_start = plan.X_WT_all[0] @ RigidTransform([0.0, 0.0, -1e-3 * pc.approach_mm])
    timing = plan_timing(scenario, plan, plant, arm,
                         solve_start_configuration(plant, arm, X_start))
    n_pass = len(plan.taught.X_WT)
    tilt_fwd = np.asarray(plan.taught.tilt_angle, dtype=float)
    tilts = []
    for k in range(scenario.passes):
        t_k = tilt_fwd if k % 2 == 0 else tilt_fwd[::-1]
        tilts.append(t_k if k == 0 else t_k[1:])
    tilt_path = np.concatenate(tilts)
    assert tilt_path.size == len(plan.X_WT_all) == (n_pass - 1) * scenario.passes + 1

    # The plan is in the world W; the robot's base B stands at arm.base_pose in W (as
    # cell.robot_models.add_arm_plant places it): a program's poses are X_BT = X_WB^-1 X_WT.
    x, y, z, roll, pitch, yaw = scenario.arm.base_pose
    X_BW = RigidTransform(RollPitchYaw(np.radians([roll, pitch, yaw])), [x, y, z]).inverse()
    poses = [X_BW @ X_WT for X_WT in plan.X_WT_all]
    stand_off = 1e-3 * pc.approach_mm
    X_first = poses[0]
    X_app = X_first @ RigidTransform([0.0, 0.0, -stand_off])
    f_d = scenario.controller.f_d
    stops = set(plan.pass_reversals)
    n = len(poses)
    p = np.array([X.translation() for X in poses])
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    X, t, tilt, force, speed, blend, kind = [X_app], [0.0], [tilt_path[0]], [0.0], [0.0], \
        [0.0], ["approach"]
    # The supervisor's two-stage approach: at approach.speed to approach.standoff before
    # the taught surface, then at approach.final_speed into contact (motion_start_time).
    slow = min(ap.standoff, stand_off)
    guarded = scenario.safety.enabled and ap.mode == "guarded"
    if guarded and 0.0 < slow < stand_off:
        X.append(X_first @ RigidTransform([0.0, 0.0, -slow]))
        t.append((stand_off - slow) / ap.speed)
        tilt.append(tilt_path[0])
        force.append(0.0)
        speed.append(ap.speed)
        blend.append(0.0)
        kind.append("standoff")
    t_contact = t0 - pc.dwell
    for i in range(n):
        X.append(poses[i])
        tilt.append(tilt_path[i])
        force.append(f_d)
        if i == 0:
            t.append(t_contact)
            speed.append(ap.final_speed if guarded and slow > 0.0 else ap.speed)
            blend.append(0.0)
            kind.append("contact")
            continue
        t.append(float(timing.breaks[i]))
        speed.append(pc.feed_speed)
        if i in stops or i == n - 1:
            blend.append(0.0)
            kind.append("stop" if i in stops else "end")
        else:
            blend.append(min(blend_m, 0.4 * min(seg[i - 1], seg[i])))
            kind.append("path")
    if scenario.safety.enabled and ap.retract:
        X.append(poses[-1] @ RigidTransform([0.0, 0.0, -ap.retract_distance]))
        t.append(t[-1] + ap.retract_distance / ap.retract_speed)
        tilt.append(tilt_path[-1])
        force.append(0.0)
        speed.append(ap.retract_speed)
        blend.append(0.0)
        kind.append("retract")
    return JobProgram(name=scenario.name, t=np.array(t), X_BT=X, tilt=np.array(tilt),
                      f_d=np.array(force), speed=np.array(speed), blend=np.array(blend),
                      kind=tuple(kind), dwell=pc.dwell, acceleration=pc.max_acceleration,
                      controller=scenario.controller, tool=_tool_of(arm),
                      k_nominal=pc.k_nominal)


def reference_offset(program: JobProgram) -> float:
    """Where a fixed-impedance (admittance) controller's reference must lie along +z_T
    from the taught point so that its equilibrium is ``f_d``: ``x_d + f_d / k_d``, m, with
    ``x_d`` the scenario's for the ``fixed`` law and ``f_d / k_nominal`` (the nominal part)
    for the laws that estimate it.

    The law ``m x_p'' + b x_p' + k_d x_p = f_d - f`` around ``x_d`` is the admittance
    ``M a + D v + S dx = -f`` around ``x_d + f_d / k_d`` (``f_d`` constant)."""
    c = program.controller
    x_d = c.x_d if c.resolved_kind == "fixed" else c.f_d / program.k_nominal
    return x_d + c.f_d / c.impedance.k_d


def damping_ratio(m: float, b: float, k: float) -> float:
    """``zeta = b / (2 sqrt(m k))`` (ros2_controllers' admittance definition)."""
    return b / (2.0 * math.sqrt(m * k))
