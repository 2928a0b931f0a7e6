"""Robot, tool and fixture models of the grinding cell, for a Drake MultibodyPlant.

Every model is written by this project (primitive geometry, no meshes) under the
repository's ``urdf/`` folder, which is the ROS package ``drake_grind``; files load as
``package://drake_grind/...`` once :func:`make_parser` has registered it.

- ``kr16/kr16.urdf``: a 6-axis arm with the kinematics of a KUKA KR 16-2 (ROS-Industrial
  ``kuka_experimental``, ``kuka_kr16_support/urdf/kr16_2_macro.xacro``): links ``base_link``,
  ``link_1`` ... ``link_6``, ``flange`` (KUKA's $FLANGE: the flange face centre, +z out of the
  flange along A6); revolute joints ``joint_a1`` ... ``joint_a6``, each with a transmission so
  that Drake creates one actuator per joint; 235 kg in all. Position and velocity limits are
  the ROS-Industrial (= KR 16-2 datasheet) values; effort limits are estimates.
- ``tool/grinder.urdf``: the F/T sensor ``ft_sensor`` (0.25 kg) and the pneumatic grinder
  ``tool`` of the paper's Table 2 (3.5 kg including the bowl wheel), joined by the fixed
  measuring joint ``ft_sensor_weld``. The tool's body frame is the sensor measuring frame S
  (the measuring joint's child frame Jc), so the joint's reaction force ``F_CJc_Jc`` (the
  wrench of the sensor on the tool, about So, expressed in S; Drake's
  ``get_reaction_forces_output_port()``, indexed by JointIndex) is the sensor's measurement,
  up to the sign convention of the reading. The tool's centre of mass is off the spindle axis.
- ``fixtures/plate.urdf`` and the concave cylinder of :func:`concave_cylinder_urdf`.

Frames (monogram notation): W world, B arm base (``base_link``), S sensor measuring frame
(= ``tool`` body frame), T the TCP (:data:`X_ST`), F a fixture frame. All quantities SI.

Gravity: :func:`add_grinding_arm` disables gravity for the ARM model instance only
(``MultibodyPlant.set_gravity_enabled(model_instance, False)``, available in pydrake 1.51):
an industrial controller compensates its own links' weight, so the joint servo sees no
gravity load; the sensor and tool keep gravity, so the measuring joint carries the tool's
weight as a real sensor does.
"""

from __future__ import annotations

import dataclasses as dc
import math
import numbers
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import (
    Body,
    FixedOffsetFrame,
    Frame,
    Joint,
    ModelInstanceIndex,
    PdControllerGains,
)

from drake_grind.validation import (
    PACKAGE_NAME,
    check_choice,
    check_finite_array,
    check_nonnegative,
    check_positive,
    check_range,
    models_dir,
)

#: The robot models' folder: the ROS package :data:`PACKAGE_NAME` (``drake_grind``, see
#: :func:`drake_grind.validation.models_dir`).
MODELS_DIR = models_dir()
KR16_URL = f"package://{PACKAGE_NAME}/kr16/kr16.urdf"
GRINDER_URL = f"package://{PACKAGE_NAME}/tool/grinder.urdf"
PLATE_URL = f"package://{PACKAGE_NAME}/fixtures/plate.urdf"

#: The arm's joints, A1 to A6, in the plant's (and the KUKA controller's) order.
ARM_JOINT_NAMES = ("joint_a1", "joint_a2", "joint_a3", "joint_a4", "joint_a5", "joint_a6")

# KR 16-2 kinematics (m), from ROS-Industrial kr16_2_macro.xacro; they must equal the joint
# origins of urdf/kr16/kr16.urdf (tests/test_models.py checks the forward kinematics).
KR16_A2_HEIGHT = 0.675  # floor (base_link) to the A2 axis, m
KR16_A1_A2_OFFSET = 0.26  # A1 axis to A2 axis, horizontal, m
KR16_A2_A3 = 0.68  # A2 to A3 (link arm), m
KR16_A3_A4_OFFSET = 0.035  # A3 axis to A4 axis, perpendicular to the arm, m
KR16_A3_WRIST = 0.67  # A3 to the wrist centre, along the arm, m
KR16_WRIST_FLANGE = 0.158  # wrist centre to the flange face, along A6, m

#: Mounting face to measuring face of the F/T sensor (origin of ``ft_sensor_weld``), m.
SENSOR_MEASURING_OFFSET = 0.035
#: Measuring face S to the bowl wheel's end face (the TCP) along +z_S, m.
TCP_OFFSET = 0.22
#: Pose of the TCP frame T in the sensor measuring frame S: at the centre of the wheel's end
#: face, +z along the tool axis out of the face (into the workpiece), x and y parallel to S.
X_ST = RigidTransform([0.0, 0.0, TCP_OFFSET])
#: Bowl wheel end face (paper: 75 mm face), m.
WHEEL_OUTER_RADIUS = 0.0375
WHEEL_INNER_RADIUS = 0.0225

#: Nominal TCP position of :func:`home_joint_positions` in the arm base frame B, m.
HOME_TCP_POSITION_B = (0.95, 0.0, 0.55)

#: Default joint servo stiffness, A1..A6, N m/rad (a stiff industrial position loop: at the
#: home pose the TCP's translational stiffness is 3e5 to 1.5e6 N/m, far above the paper's
#: workpiece stiffness of 1.5e4 N/m).
DEFAULT_JOINT_KP = (1.0e6, 1.0e6, 5.0e5, 1.0e5, 1.0e5, 5.0e4)
#: Default joint servo damping, A1..A6, N m s/rad: 2 sqrt(kp M_ii), rounded, with the mass
#: matrix diagonal M_ii = (32.9, 36.4, 9.50, 0.314, 0.351, 0.0144) kg m^2 (tool included) at
#: :func:`home_joint_positions`, i.e. each joint alone critically damped.
DEFAULT_JOINT_KD = (1.2e4, 1.2e4, 4.4e3, 3.5e2, 3.7e2, 5.4e1)

_IDENTITY = RigidTransform()  # default pose; never mutated

#: Fixture kinds of :func:`add_fixture`.
FIXTURE_KINDS = ("plate", "concave_cylinder")


def make_parser(plant: MultibodyPlant) -> Parser:
    """Return a Parser for ``plant`` that resolves ``package://drake_grind/...``.

    Parameters
    ----------
    plant : MultibodyPlant
        The (not yet finalised) plant to load models into. If it is registered with a
        SceneGraph, the visual geometry is loaded too.

    Returns
    -------
    Parser
        A parser whose package map contains ``drake_grind`` (from
        ``MODELS_DIR / "package.xml"``).

    Examples
    --------
    >>> from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
    >>> plant = MultibodyPlant(time_step=1e-3)
    >>> make_parser(plant).package_map().Contains("drake_grind")
    True
    """
    parser = Parser(plant)
    _register_package(parser)
    return parser


def _register_package(parser: Parser) -> None:
    if not parser.package_map().Contains(PACKAGE_NAME):
        parser.package_map().AddPackageXml(str(MODELS_DIR / "package.xml"))


@dataclass
class ArmModel:
    """Handles of the arm, sensor and tool added by :func:`add_grinding_arm`.

    Attributes
    ----------
    arm : ModelInstanceIndex
        The arm's model instance (``kr16``); gravity is disabled for it.
    tool : ModelInstanceIndex
        The sensor-and-tool model instance (``grinder``); gravity stays on.
    joint_names : list of str
        ``joint_a1`` ... ``joint_a6``.
    flange_frame : Frame
        KUKA's $FLANGE: flange face centre, +z out of the flange along A6.
    sensor_body : Body
        The F/T sensor body ``ft_sensor`` (its frame is the mounting face on the flange).
    tool_body : Body
        The grinder body ``tool``, outboard of the measuring joint.
    sensor_frame : Frame
        S, the sensor measuring frame: the ``tool`` body frame, which is the child frame
        Jc of :attr:`measuring_joint`.
    tcp_frame : Frame
        T, a FixedOffsetFrame ``tcp`` on the tool body at :attr:`X_ST`.
    measuring_joint : Joint
        The weld ``ft_sensor_weld``; its reaction force ``F_CJc_Jc`` (sensor on tool, about
        So, in S) is what the sensor measures.
    X_ST : RigidTransform
        Pose of T in S.
    tool_mass : float
        Mass outboard of the measuring joint, kg (from the plant).
    tool_com_S : numpy.ndarray
        Its centre of mass, position from So expressed in S, m.
    q_home : numpy.ndarray
        The arm's home (start) configuration, rad: the starting guess of the inverse
        kinematics (:func:`home_joint_positions` for the KR 16).
    """

    arm: ModelInstanceIndex
    tool: ModelInstanceIndex
    joint_names: list[str]
    flange_frame: Frame
    sensor_body: Body
    tool_body: Body
    sensor_frame: Frame
    tcp_frame: Frame
    measuring_joint: Joint
    X_ST: RigidTransform
    tool_mass: float
    tool_com_S: np.ndarray
    q_home: np.ndarray = dc.field(default_factory=lambda: home_joint_positions())


def add_grinding_arm(plant: MultibodyPlant, *, X_WB: RigidTransform = _IDENTITY,
                     parser: Parser | None = None, model: str = KR16_URL,
                     base_frame: str = "base_link", flange_frame: str = "flange",
                     q_home=None) -> ArmModel:
    """Add a 6-axis arm (by default the KR 16) with the F/T sensor and grinder to ``plant``.

    Loads ``model`` and ``grinder.urdf``, welds the arm's ``base_frame`` to the world at
    ``X_WB``, welds the sensor's mounting face (``ft_sensor`` body frame) to the arm's
    ``flange_frame`` with identity pose, adds the TCP frame ``tcp`` on the tool body at
    :data:`X_ST`, and disables gravity for the arm instance only (see the module
    docstring). Any URDF or SDF with six actuated revolute joints in a chain serves; its
    position, velocity and effort limits are the plant's (Drake reads them from the file).

    Parameters
    ----------
    plant : MultibodyPlant
        A plant that is not finalised yet. Use a discrete plant (``time_step > 0``) if the
        joints are to be servoed with :func:`set_joint_pd_gains`.
    X_WB : RigidTransform, optional
        Pose of the arm base (floor, on the A1 axis) in the world, m. Default identity.
    parser : Parser, optional
        The parser to use (its package map gets ``drake_grind`` if missing); by default
        :func:`make_parser`.
    model : str, optional
        The arm: a file path or a ``package://`` URL (``package://drake_grind/...`` is this
        project's models folder). Default the KR 16 (:data:`KR16_URL`).
    base_frame, flange_frame : str, optional
        The arm's frame welded to the world, and its tool flange (+z out of the flange,
        where the sensor mounts). Defaults ``base_link`` and ``flange``.
    q_home : array_like, optional
        Home configuration, rad (6). Default :func:`home_joint_positions` (the KR 16's).

    Returns
    -------
    ArmModel
        The handles; ``tool_mass`` and ``tool_com_S`` are read from the plant's default mass
        properties of the tool body, the only body outboard of the measuring joint.

    Raises
    ------
    ValueError
        If ``X_WB`` is not a RigidTransform, the model has not six actuated revolute joints,
        or a frame is missing (the message names the file and lists its frames).
    RuntimeError
        If the plant is finalised, or the models are already in it (their names collide).
    """
    if plant.is_finalized():
        raise RuntimeError("add_grinding_arm: the plant is already finalized")
    if not isinstance(X_WB, RigidTransform):
        raise ValueError(f"X_WB must be a RigidTransform, got {type(X_WB).__name__}")
    if parser is None:
        parser = make_parser(plant)
    else:
        _register_package(parser)
    name = model.rsplit("/", 1)[-1]
    try:
        if model.startswith("package://"):
            arms = parser.AddModelsFromUrl(model)
        else:
            arms = parser.AddModels(model)
    except RuntimeError as e:
        raise ValueError(f"{name}: the arm model cannot be loaded: {e}") from None
    if len(arms) != 1:
        raise ValueError(f"{name}: the arm model must hold one model, it holds {len(arms)}")
    (arm,) = arms
    (tool,) = parser.AddModelsFromUrl(GRINDER_URL)
    frames = {plant.get_frame(i).name() for i in plant.GetFrameIndices(arm)}
    for role, fname in (("arm.base_frame", base_frame), ("arm.flange_frame", flange_frame)):
        if fname not in frames:
            raise ValueError(f"{name}: {role} '{fname}' is not a frame of the arm; its frames: "
                             f"{', '.join(sorted(frames))}")
    joints = [plant.get_joint(i) for i in plant.GetJointIndices(arm)]
    moving = [j for j in joints if j.num_positions() > 0]
    revolute = [j for j in moving if j.type_name() == "revolute"]
    if len(moving) != 6 or len(revolute) != 6:
        raise ValueError(f"{name}: a grinding arm has six revolute joints; this model has "
                         f"{len(revolute)} revolute of {len(moving)} moving joints "
                         f"({', '.join(j.name() for j in moving) or 'none'})")
    actuated = {plant.get_joint_actuator(a).joint().index()
                for a in plant.GetJointActuatorIndices() if
                plant.get_joint_actuator(a).model_instance() == arm}
    missing = [j.name() for j in revolute if j.index() not in actuated]
    if missing:
        raise ValueError(f"{name}: joints {missing} have no actuator (a URDF needs a "
                         f"<transmission> per joint, an SDF a <drake:...> actuator or effort "
                         f"limit)")
    # Base to flange: each joint's depth is the number of joints between it and the base.
    by_child = {j.child_body().index(): j for j in joints}

    def depth(j):
        n, body = 0, j.parent_body().index()
        while body in by_child:
            n, body = n + 1, by_child[body].parent_body().index()
        return n

    revolute.sort(key=depth)

    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_frame, arm), X_WB)
    flange_frame = plant.GetFrameByName(flange_frame, arm)
    sensor_body = plant.GetBodyByName("ft_sensor", tool)
    plant.WeldFrames(flange_frame, sensor_body.body_frame(), RigidTransform())

    tool_body = plant.GetBodyByName("tool", tool)
    measuring_joint = plant.GetJointByName("ft_sensor_weld", tool)
    sensor_frame = measuring_joint.frame_on_child()
    if sensor_frame.index() != tool_body.body_frame().index():
        raise RuntimeError("grinder.urdf: the measuring joint's child frame is not the tool "
                           "body frame")
    tcp_frame = plant.AddFrame(FixedOffsetFrame("tcp", tool_body.body_frame(), X_ST))
    plant.set_gravity_enabled(arm, False)

    # Nothing is attached to the tool body in grinder.urdf, so the mass outboard of the
    # measuring joint is the tool body's own (S is its body frame).
    return ArmModel(
        arm=arm,
        tool=tool,
        joint_names=[j.name() for j in revolute],
        flange_frame=flange_frame,
        sensor_body=sensor_body,
        tool_body=tool_body,
        sensor_frame=sensor_frame,
        tcp_frame=tcp_frame,
        measuring_joint=measuring_joint,
        X_ST=RigidTransform(X_ST),
        tool_mass=float(tool_body.default_mass()),
        tool_com_S=np.array(tool_body.default_com(), dtype=float),
        q_home=home_joint_positions() if q_home is None else np.asarray(q_home, dtype=float),
    )


def set_joint_pd_gains(plant: MultibodyPlant, arm_model: ArmModel, kp=DEFAULT_JOINT_KP,
                       kd=DEFAULT_JOINT_KD) -> None:
    """Give every arm actuator Drake's implicit joint PD controller (a position servo).

    With gains set, the discrete plant computes each actuator's effort as
    ``u = -kp (q - q_d) - kd (v - v_d) + u_ff``, clamped to the joint's effort limit, with
    ``(q_d, v_d)`` from the plant's ``desired_state`` input port of the arm instance and
    ``u_ff`` from its actuation port; Drake treats the PD terms implicitly, so stiff gains
    are stable at the plant's time step. Motor (reflected) inertia is not modelled.

    Parameters
    ----------
    plant : MultibodyPlant
        A discrete plant (``time_step > 0``), not finalised yet.
    arm_model : ArmModel
        From :func:`add_grinding_arm`.
    kp : float or sequence of 6 floats, optional
        Joint stiffness, A1..A6, N m/rad, each > 0. Default :data:`DEFAULT_JOINT_KP`.
    kd : float or sequence of 6 floats, optional
        Joint damping, A1..A6, N m s/rad, each >= 0. Default :data:`DEFAULT_JOINT_KD`.

    Raises
    ------
    ValueError
        If a gain is out of range or of the wrong length, or the plant is continuous.
    RuntimeError
        If the plant is already finalised.
    """
    if plant.is_finalized():
        raise RuntimeError("set_joint_pd_gains must be called before plant.Finalize()")
    if not plant.time_step() > 0.0:
        raise ValueError("set_joint_pd_gains needs a discrete plant (time_step > 0); "
                         "Drake's joint PD controllers exist only for discrete models")
    n = len(arm_model.joint_names)
    kp_v = _per_joint("kp", kp, n)
    kd_v = _per_joint("kd", kd, n)
    # GetJointActuatorIndices(model_instance) is post-finalize only: filter all actuators.
    actuators = [plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices()]
    actuators = [a for a in actuators if a.model_instance() == arm_model.arm]
    for i, name in enumerate(arm_model.joint_names):
        check_positive(f"kp[{i}]", kp_v[i], "N m/rad")
        check_nonnegative(f"kd[{i}]", kd_v[i], "N m s/rad")
        joint = plant.GetJointByName(name, arm_model.arm)
        (actuator,) = [a for a in actuators if a.joint().index() == joint.index()]
        actuator.set_controller_gains(PdControllerGains(p=float(kp_v[i]), d=float(kd_v[i])))


def _per_joint(name: str, value, n: int) -> np.ndarray:
    a = check_finite_array(name, value)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have {n} entries, got shape {a.shape}")
    return a


def home_joint_positions() -> np.ndarray:
    """Joint positions of the home pose: TCP ahead of the robot, tool axis straight down.

    The TCP is at :data:`HOME_TCP_POSITION_B` (0.95 m ahead of the A1 axis, 0.55 m above the
    floor, in the arm base frame B), the tool axis +z_T along -z_B and the TCP frame's
    orientation ``R_BT = Ry(180 deg)`` (KUKA A, B, C = 0, 180, 0 deg) for the tool mounted
    as in :func:`add_grinding_arm`. Elbow up, A1 = A4 = A6 = 0; A5 = 90 deg - A2 - A3 keeps
    the wrist well bent, away from the wrist singularity at A5 = 0: about
    (0, -78.47, 109.80, 0, 58.67, 0) deg. Solved in closed form from the KR 16 dimensions and
    the tool length (:data:`SENSOR_MEASURING_OFFSET` + :data:`TCP_OFFSET`).

    Returns
    -------
    numpy.ndarray
        ``q`` (6,), rad, A1..A6.
    """
    x, y, z = HOME_TCP_POSITION_B
    if y != 0.0:
        raise ValueError("HOME_TCP_POSITION_B must lie in the x-z plane of B (A1 = 0)")
    # Wrist centre: above the TCP by the tool (sensor + TCP offset) and the flange distance.
    wx = x - KR16_A1_A2_OFFSET
    wz = z + SENSOR_MEASURING_OFFSET + TCP_OFFSET + KR16_WRIST_FLANGE - KR16_A2_HEIGHT
    # In the x-z plane, with w = x + i z, a joint angle t about +y maps w to exp(-i t) w:
    #   w_wrist - w_A2 = exp(-i q2) (L2 + exp(-i q3) b),  b = L3 - i a3 = |b| exp(-i beta).
    b = complex(KR16_A3_WRIST, -KR16_A3_A4_OFFSET)
    d = complex(wx, wz)
    c = (abs(d) ** 2 - KR16_A2_A3**2 - abs(b) ** 2) / (2.0 * KR16_A2_A3 * abs(b))
    if not -1.0 < c < 1.0:
        raise ValueError("HOME_TCP_POSITION_B is out of the arm's reach")
    beta = -np.angle(b)
    q3 = math.acos(c) - beta  # elbow up: the arm bends down relative to the link arm
    q2 = np.angle(KR16_A2_A3 + b * np.exp(-1j * q3)) - np.angle(d)
    q5 = 0.5 * math.pi - q2 - q3  # A6 axis (flange +z) along -z_B
    return np.array([0.0, q2, q3, 0.0, q5, 0.0])


def concave_cylinder_urdf(radius: float, length: float = 0.4, arc_deg: float = 120.0,
                          thickness: float = 0.02, staves: int = 24) -> str:
    """URDF text of a concave cylindrical trough built from flat staves (visual only).

    URDF has no concave primitive, so the trough is ``staves`` boxes along an arc. Frame F of
    the link ``concave_cylinder``: origin on the cylinder axis, which is F's x axis; the
    trough opens upwards (+z_F) and spans ``arc_deg`` symmetrically about -z_F. The staves'
    inner faces form a polygon whose lowest point is exactly ``(0, 0, -radius)``: with an even
    number of staves its vertices lie on the circle of ``radius`` (chords; the bottom is a
    vertex), with an odd number its faces touch the circle (tangents; the bottom stave is
    centred). Either way it departs from the true cylinder by at most
    ``radius (1/cos(d/2) - 1)``, ``d = arc_deg / staves`` (0.5 mm at 0.5 m, 24 staves over
    120 deg). Each stave is widened to close the gaps on the outer side; the overlap is inside
    the material. No mass properties: the fixture is welded to the world.

    Parameters
    ----------
    radius : float
        Radius of the inner (concave) surface, m, > 0.
    length : float, optional
        Length along the axis (x_F), m, > 0. Default 0.4.
    arc_deg : float, optional
        Angle the inner surface spans about the axis, deg, in (0, 360). Default 120.
    thickness : float, optional
        Radial wall thickness, m, > 0. Default 0.02.
    staves : int, optional
        Number of boxes, >= 1. Default 24.

    Returns
    -------
    str
        URDF of a model ``concave_cylinder_r<radius in mm>`` with one link
        ``concave_cylinder``.

    Raises
    ------
    ValueError
        Naming the offending argument.
    """
    radius = check_positive("radius", radius, "m")
    length = check_positive("length", length, "m")
    arc_deg = check_range("arc_deg", arc_deg, 0.0, 360.0, "deg", low_inclusive=False,
                          high_inclusive=False)
    thickness = check_positive("thickness", thickness, "m")
    if (isinstance(staves, bool) or not isinstance(staves, numbers.Integral)
            or staves < 1):
        raise ValueError(f"staves must be an integer >= 1, got {staves!r}")
    arc = math.radians(arc_deg)
    step = arc / staves
    inner = radius * math.cos(0.5 * step) if staves % 2 == 0 else radius
    width = 2.0 * (inner + thickness) * math.tan(0.5 * step)
    centre = inner + 0.5 * thickness
    mm = f"{radius * 1e3:.6g}".replace(".", "p")
    lines = [
        '<?xml version="1.0"?>',
        "<!--",
        "  Concave cylindrical trough for drake_grind, written by",
        f"  drake_grind.cell.robot_models.concave_cylinder_urdf(radius={radius!r}, "
        f"length={length!r},",
        f"  arc_deg={arc_deg!r}, thickness={thickness!r}, staves={staves}).",
        "  Frame: origin on the cylinder axis (= x), trough open towards +z, lowest point of",
        "  the inner surface at (0, 0, -radius). Visual only; welded to the world.",
        "-->",
        f'<robot name="concave_cylinder_r{mm}">',
        '  <material name="workpiece_steel"><color rgba="0.70 0.72 0.75 1"/></material>',
        '  <link name="concave_cylinder">',
    ]
    for i in range(staves):
        phi = -0.5 * arc + (i + 0.5) * step  # angle of the stave's normal from -z, about +x
        y, z = centre * math.sin(phi), -centre * math.cos(phi)
        lines += [
            f'    <visual name="stave_{i}">',
            f'      <origin xyz="0 {y!r} {z!r}" rpy="{phi!r} 0 0"/>',
            f'      <geometry><box size="{length!r} {width!r} {thickness!r}"/></geometry>',
            '      <material name="workpiece_steel"/>',
            "    </visual>",
        ]
    lines += ["  </link>", "</robot>", ""]
    return "\n".join(lines)


def add_fixture(plant: MultibodyPlant, kind: str, X_WF: RigidTransform, *,
                radius: float | None = None, parser: Parser | None = None) -> ModelInstanceIndex:
    """Add a workpiece fixture welded to the world.

    Parameters
    ----------
    plant : MultibodyPlant
        A plant that is not finalised yet.
    kind : {"plate", "concave_cylinder"}
        ``plate``: ``fixtures/plate.urdf``, 400 x 400 x 20 mm, frame F at the centre of the
        top face, +z_F out of it. ``concave_cylinder``: :func:`concave_cylinder_urdf` with
        ``radius``, frame F on the cylinder axis (x_F), open towards +z_F.
    X_WF : RigidTransform
        Pose of the fixture frame F in the world, m.
    radius : float, optional
        Inner radius of the concave cylinder, m, > 0; required for (and only for)
        ``concave_cylinder``.
    parser : Parser, optional
        The parser to use; by default :func:`make_parser`. Models are loaded with
        auto-renaming, so several fixtures of one kind may be added.

    Returns
    -------
    ModelInstanceIndex
        The fixture's model instance; its body is named like ``kind``.

    Raises
    ------
    ValueError
        For an unknown ``kind``, a missing, superfluous or non-positive ``radius``, or an
        ``X_WF`` that is not a RigidTransform.
    """
    check_choice("kind", kind, FIXTURE_KINDS)
    if not isinstance(X_WF, RigidTransform):
        raise ValueError(f"X_WF must be a RigidTransform, got {type(X_WF).__name__}")
    if kind == "concave_cylinder":
        if radius is None:
            raise ValueError("radius is required for kind='concave_cylinder' (m, > 0)")
        text = concave_cylinder_urdf(radius)
    elif radius is not None:
        raise ValueError(f"radius is only used by kind='concave_cylinder', got radius={radius!r} "
                         f"for kind={kind!r}")
    if parser is None:
        parser = make_parser(plant)
    else:
        _register_package(parser)
    renaming = parser.GetAutoRenaming()
    parser.SetAutoRenaming(True)
    try:
        if kind == "plate":
            (instance,) = parser.AddModelsFromUrl(PLATE_URL)
        else:
            (instance,) = parser.AddModelsFromString(text, "urdf")
    finally:
        parser.SetAutoRenaming(renaming)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(kind, instance), X_WF)
    return instance


def add_arm_plant(builder, scenario):
    """Add the discrete plant (``scenario.arm.plant_time_step``) with its SceneGraph, the arm,
    sensor and grinder, and the joint servos (``scenario.arm.joint_kp`` / ``joint_kd``).

    Returns ``(plant, scene_graph, arm_model)``; the plant is not finalised.
    """
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, scenario.arm.plant_time_step)
    plant.set_name("plant")
    # Live output ports: the reaction force at the measuring weld is that of the
    # step about to be taken from the current state, so the sensor has a true
    # reading at initialisation too (sampled ports are zero until the first step).
    plant.SetUseSampledOutputPorts(False)
    a = scenario.arm
    x, y, z, roll, pitch, yaw = a.base_pose
    X_WB = RigidTransform(RollPitchYaw(np.radians([roll, pitch, yaw])), [x, y, z])
    arm_model = add_grinding_arm(
        plant, X_WB=X_WB, model=a.model, base_frame=a.base_frame, flange_frame=a.flange_frame,
        q_home=np.radians(a.start_joint_deg) if a.start_joint_deg else None)
    set_joint_pd_gains(plant, arm_model, scenario.arm.joint_kp, scenario.arm.joint_kd)
    return plant, scene_graph, arm_model


def static_sag(plant, q, kp) -> np.ndarray:
    """Joint positions at which the joint servos (stiffness ``kp``, N m/rad) hold the tool's
    weight when commanded to ``q`` (rad): ``q + tau_g(q_eq) / kp``, three fixed-point steps."""
    ctx = plant.CreateDefaultContext()
    q_eq = np.array(q, dtype=float)
    for _ in range(3):
        plant.SetPositions(ctx, q_eq)
        tau_g = plant.CalcGravityGeneralizedForces(ctx)
        q_eq = np.asarray(q) + tau_g / np.asarray(kp, dtype=float)
    return q_eq
