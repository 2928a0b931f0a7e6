"""Tests of drake_grind.cell.robot_models: the arm, sensor, tool and fixture models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import CalcSpatialInertia, JacobianWrtVariable, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_grind.cell import robot_models as models


def _plant(time_step: float = 1e-3):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    parser = models.make_parser(plant)
    parser.SetStrictParsing()  # any parser warning is an error
    return plant, scene_graph, parser


@pytest.fixture(scope="module")
def cell():
    """Finalised plant with the arm (base at the world origin) and the default PD gains."""
    plant, scene_graph, parser = _plant()
    arm = models.add_grinding_arm(plant, parser=parser)
    models.set_joint_pd_gains(plant, arm)
    plant.Finalize()
    return plant, scene_graph, arm, plant.CreateDefaultContext()


def _bodies(plant, instance):
    return [plant.get_body(i) for i in plant.GetBodyIndices(instance)]


# --- loading --------------------------------------------------------------------------------

@pytest.mark.parametrize("relpath", ["kr16/kr16.urdf", "tool/grinder.urdf",
                                     "fixtures/plate.urdf",
                                     "fixtures/concave_cylinder_r500.urdf"])
def test_each_file_loads_strictly(relpath):
    plant, _, parser = _plant()
    (instance,) = parser.AddModelsFromUrl(f"package://drake_grind/{relpath}")
    assert plant.num_bodies() > 1
    assert instance is not None


def test_cell_loads_strictly_with_both_fixtures():
    plant, _, parser = _plant()
    arm = models.add_grinding_arm(plant, parser=parser)
    models.add_fixture(plant, "plate", RigidTransform([0.95, 0.0, 0.3]), parser=parser)
    models.add_fixture(plant, "concave_cylinder", RigidTransform([0.95, 0.0, 1.0]),
                       radius=0.5, parser=parser)
    models.add_fixture(plant, "concave_cylinder", RigidTransform([0.95, 0.0, 1.0]),
                       radius=0.8, parser=parser)
    models.add_fixture(plant, "plate", RigidTransform([0.95, 0.5, 0.3]), parser=parser)
    plant.Finalize()
    assert plant.num_positions() == 6  # everything but the arm joints is welded
    assert plant.num_actuators() == 6
    assert [plant.get_joint_actuator(i).joint().name()
            for i in plant.GetJointActuatorIndices(arm.arm)] == list(models.ARM_JOINT_NAMES)


def test_shipped_concave_cylinder_is_the_generated_one():
    path = models.MODELS_DIR / "fixtures" / "concave_cylinder_r500.urdf"
    assert path.read_text() == models.concave_cylinder_urdf(0.5)


def test_make_parser_registers_package():
    plant = MultibodyPlant(time_step=1e-3)
    parser = models.make_parser(plant)
    assert parser.package_map().GetPath("drake_grind") == str(models.MODELS_DIR)


# --- joints ----------------------------------------------------------------------------------

# ROS-Industrial kr16_2_macro.xacro (= KR 16-2 datasheet): lower, upper (deg), speed (deg/s).
EXPECTED_LIMITS = {
    "joint_a1": (-185.0, 185.0, 156.0),
    "joint_a2": (-155.0, 35.0, 156.0),
    "joint_a3": (-130.0, 154.0, 156.0),
    "joint_a4": (-350.0, 350.0, 330.0),
    "joint_a5": (-130.0, 130.0, 330.0),
    "joint_a6": (-350.0, 350.0, 615.0),
}
EXPECTED_AXES = {"joint_a1": [0, 0, -1], "joint_a2": [0, 1, 0], "joint_a3": [0, 1, 0],
                 "joint_a4": [-1, 0, 0], "joint_a5": [0, 1, 0], "joint_a6": [-1, 0, 0]}


def test_six_revolute_joints_with_limits(cell):
    plant, _, arm, _ = cell
    joints = [plant.get_joint(i) for i in plant.GetJointIndices(arm.arm)
              if plant.get_joint(i).num_velocities() > 0]
    assert [j.name() for j in joints] == list(models.ARM_JOINT_NAMES) == arm.joint_names
    for j in joints:
        lo, hi, vel = EXPECTED_LIMITS[j.name()]
        assert j.type_name() == "revolute"
        np.testing.assert_allclose(j.revolute_axis(), EXPECTED_AXES[j.name()], atol=0.0)
        np.testing.assert_allclose(j.position_lower_limits(), [math.radians(lo)], rtol=1e-12)
        np.testing.assert_allclose(j.position_upper_limits(), [math.radians(hi)], rtol=1e-12)
        np.testing.assert_allclose(j.velocity_upper_limits(), [math.radians(vel)], rtol=1e-12)
        np.testing.assert_allclose(j.velocity_lower_limits(), [-math.radians(vel)], rtol=1e-12)
    efforts = [plant.GetJointActuatorByName(f"motor_a{k}", arm.arm).effort_limit()
               for k in range(1, 7)]
    np.testing.assert_allclose(efforts, [1500.0, 2000.0, 900.0, 250.0, 250.0, 120.0], rtol=0)


def test_pd_gains_are_set(cell):
    plant, _, arm, _ = cell
    for k, name in enumerate(arm.joint_names):
        actuator = plant.get_joint_actuator(plant.GetJointActuatorIndices(arm.arm)[k])
        assert actuator.joint().name() == name
        gains = actuator.get_controller_gains()
        np.testing.assert_allclose([gains.p, gains.d], [models.DEFAULT_JOINT_KP[k],
                                                        models.DEFAULT_JOINT_KD[k]], rtol=0)
    assert plant.num_actuated_dofs(arm.arm) == 6


def test_pd_gains_errors():
    plant = MultibodyPlant(time_step=0.0)
    arm = models.add_grinding_arm(plant)
    with pytest.raises(ValueError, match="discrete"):
        models.set_joint_pd_gains(plant, arm)
    plant = MultibodyPlant(time_step=1e-3)
    arm = models.add_grinding_arm(plant)
    with pytest.raises(ValueError, match="kp must be a scalar or have 6"):
        models.set_joint_pd_gains(plant, arm, kp=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"kp\[0\] must be > 0"):
        models.set_joint_pd_gains(plant, arm, kp=0.0)
    with pytest.raises(ValueError, match=r"kd\[2\] must be >= 0"):
        models.set_joint_pd_gains(plant, arm, kd=[1, 1, -1, 1, 1, 1])
    models.set_joint_pd_gains(plant, arm, kp=4e5, kd=4e3)  # scalars broadcast
    plant.Finalize()
    with pytest.raises(RuntimeError, match="before plant.Finalize"):
        models.set_joint_pd_gains(plant, arm)


def test_gravity_disabled_for_the_arm_only(cell):
    plant, _, arm, _ = cell
    assert not plant.is_gravity_enabled(arm.arm)
    assert plant.is_gravity_enabled(arm.tool)


# --- mass properties -------------------------------------------------------------------------

def test_arm_mass_is_that_of_a_kr16(cell):
    plant, _, arm, _ = cell
    total = sum(b.default_mass() for b in _bodies(plant, arm.arm))
    np.testing.assert_allclose(total, 235.0, rtol=0.05)


def test_tool_mass_and_centre_of_mass(cell):
    plant, _, arm, _ = cell
    np.testing.assert_allclose(arm.tool_mass, 3.5, rtol=1e-9)  # paper Table 2, wheel included
    np.testing.assert_allclose(arm.tool_body.default_mass(), 3.5, rtol=1e-9)
    np.testing.assert_allclose(arm.sensor_body.default_mass(), 0.25, rtol=1e-12)
    c = arm.tool_com_S
    assert 0.020 <= math.hypot(c[0], c[1]) <= 0.030  # off the spindle axis
    assert 0.0 < c[2] < models.TCP_OFFSET
    np.testing.assert_allclose(c, arm.tool_body.default_com(), rtol=0, atol=0)
    # Nothing but the tool is outboard of the measuring joint: its child is the tool body.
    assert arm.measuring_joint.child_body().index() == arm.tool_body.index()
    assert arm.measuring_joint.parent_body().index() == arm.sensor_body.index()


def _shape_inertia(plant, scene_graph, body):
    """Spatial inertia about Bo, in B, of the body's visual shapes at one uniform density."""
    inspector = scene_graph.model_inspector()
    ids = inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kIllustration)
    assert ids, body.name()
    unit = [CalcSpatialInertia(inspector.GetShape(g), 1.0) for g in ids]
    density = body.default_mass() / sum(m.get_mass() for m in unit)
    M_BBo_B = SpatialInertia.Zero()
    for g in ids:
        X_BG = inspector.GetPoseInFrame(g)
        M_GGo_G = CalcSpatialInertia(inspector.GetShape(g), density)
        M_BBo_B += M_GGo_G.ReExpress(X_BG.rotation()).Shift(-X_BG.translation())
    return M_BBo_B


@pytest.mark.parametrize("instance", ["arm", "tool"])
def test_inertias_valid_and_those_of_the_visual_primitives(cell, instance):
    plant, scene_graph, arm, _ = cell
    bodies = _bodies(plant, getattr(arm, instance))
    bodies = [b for b in bodies if b.default_mass() > 0.0]  # the flange link is a frame
    assert len(bodies) == (7 if instance == "arm" else 2)
    for body in bodies:
        M = body.default_spatial_inertia()
        assert M.IsPhysicallyValid(), body.name()
        expected = _shape_inertia(plant, scene_graph, body)
        np.testing.assert_allclose(M.CopyToFullMatrix6(), expected.CopyToFullMatrix6(),
                                   rtol=1e-9, atol=1e-11, err_msg=body.name())


def test_inertia_formulas_for_two_links(cell):
    plant, _, arm, _ = cell
    # link_2: solid box 0.88 x 0.18 x 0.22 m, 45 kg, centred at (0.34, 0, 0) on the link arm.
    link_2 = plant.GetBodyByName("link_2", arm.arm)
    m, (a, b, c) = 45.0, (0.88, 0.18, 0.22)
    I_expected = m / 12.0 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    M = link_2.default_spatial_inertia()
    np.testing.assert_allclose(M.get_com(), [0.34, 0.0, 0.0], atol=1e-12)
    I_com = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    np.testing.assert_allclose(I_com, I_expected, rtol=1e-10, atol=1e-12)
    # link_4: solid cylinder r = 0.07 m, 0.39 m long along x, 14 kg, centred 0.255 m behind
    # the wrist centre.
    link_4 = plant.GetBodyByName("link_4", arm.arm)
    m, r, L = 14.0, 0.07, 0.39
    I_expected = np.diag([m * r**2 / 2, m * (3 * r**2 + L**2) / 12, m * (3 * r**2 + L**2) / 12])
    M = link_4.default_spatial_inertia()
    np.testing.assert_allclose(M.get_com(), [-0.255, 0.0, 0.0], atol=1e-12)
    I_com = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    np.testing.assert_allclose(I_com, I_expected, rtol=1e-10, atol=1e-12)


def test_measuring_joint_carries_the_tool_weight_at_rest():
    """Held at home by the joint servo, the weld's reaction is the tool's static load only.

    F_CJc_Jc is the force on the tool from the sensor at Jc = S: it balances the weight,
    f = -m g_S, and its moment about So is -(c x m g_S); the arm's own weight does not load
    the servo (gravity off for the arm) and the sensor body is inboard of the joint.
    """
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 1e-3)
    arm = models.add_grinding_arm(plant)
    models.set_joint_pd_gains(plant, arm)
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    q = models.home_joint_positions()
    plant.SetPositions(context, arm.arm, q)
    plant.get_desired_state_input_port(arm.arm).FixValue(context, np.r_[q, np.zeros(6)])
    plant.get_actuation_input_port(arm.arm).FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.5)
    np.testing.assert_allclose(plant.GetVelocities(context, arm.arm), 0.0, atol=1e-9)
    F = plant.get_reaction_forces_output_port().Eval(context)[int(arm.measuring_joint.index())]
    R_WS = arm.sensor_frame.CalcPoseInWorld(context).rotation()
    mg_S = arm.tool_mass * (R_WS.inverse() @ np.array([0.0, 0.0, -9.81]))
    np.testing.assert_allclose(F.translational(), -mg_S, rtol=0, atol=1e-6)
    np.testing.assert_allclose(F.rotational(), -np.cross(arm.tool_com_S, mg_S), rtol=0,
                               atol=1e-7)
    # The servo sags under the tool's weight by tens of microradians only.
    np.testing.assert_allclose(plant.GetPositions(context, arm.arm), q, rtol=0, atol=1e-4)


# --- kinematics ------------------------------------------------------------------------------

def _flange_by_hand(q1, q2, q3):
    """Flange position for A4 = A5 = A6 = 0, from the link offsets (ROS kr16_2 chain)."""
    # In the arm's vertical plane (r outwards from A1, z up); a joint angle t about +y turns
    # the local x axis to (cos t, -sin t) in (r, z).
    r_a2, z_a2 = 0.26, 0.675
    r_a3 = r_a2 + 0.68 * math.cos(q2)
    z_a3 = z_a2 - 0.68 * math.sin(q2)
    q23 = q2 + q3
    # A3 -> wrist centre: 0.67 along the arm and 0.035 below it; wrist -> flange 0.158.
    r_f = r_a3 + (0.67 + 0.158) * math.cos(q23) - 0.035 * math.sin(q23)
    z_f = z_a3 - (0.67 + 0.158) * math.sin(q23) - 0.035 * math.cos(q23)
    # A1 turns about -z: positive q1 turns +x towards -y.
    return np.array([r_f * math.cos(q1), -r_f * math.sin(q1), z_f])


def test_flange_at_zero(cell):
    plant, _, arm, context = cell
    plant.SetPositions(context, arm.arm, np.zeros(6))
    X_WF = arm.flange_frame.CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WF.translation(), [1.768, 0.0, 0.64], rtol=0, atol=1e-9)
    np.testing.assert_allclose(X_WF.translation(), _flange_by_hand(0, 0, 0), rtol=0, atol=1e-9)
    # $FLANGE: z along the A6 axis, out of the flange (+x_W at q = 0); x_F = -z_W.
    np.testing.assert_allclose(X_WF.rotation().matrix(),
                               RotationMatrix.MakeYRotation(math.pi / 2).matrix(), atol=1e-12)


@pytest.mark.parametrize("q123_deg", [(90.0, -90.0, 90.0), (-30.0, -60.0, 20.0),
                                      (10.0, 20.0, -100.0)])
def test_flange_matches_hand_chain(cell, q123_deg):
    plant, _, arm, context = cell
    q1, q2, q3 = np.radians(q123_deg)
    plant.SetPositions(context, arm.arm, [q1, q2, q3, 0.0, 0.0, 0.0])
    p = arm.flange_frame.CalcPoseInWorld(context).translation()
    np.testing.assert_allclose(p, _flange_by_hand(q1, q2, q3), rtol=0, atol=1e-9)


def test_sensor_and_tcp_frames(cell):
    plant, _, arm, context = cell
    plant.SetPositions(context, arm.arm, [0.3, -0.5, 0.8, 0.4, -0.7, 1.1])
    X_FS = plant.CalcRelativeTransform(context, arm.flange_frame, arm.sensor_frame)
    np.testing.assert_allclose(X_FS.GetAsMatrix4(),
                               RigidTransform([0, 0, models.SENSOR_MEASURING_OFFSET]).
                               GetAsMatrix4(), atol=1e-12)
    assert arm.sensor_frame.index() == arm.tool_body.body_frame().index()
    assert arm.measuring_joint.frame_on_child().index() == arm.sensor_frame.index()
    assert arm.measuring_joint.name() == "ft_sensor_weld"
    X_ST = plant.CalcRelativeTransform(context, arm.sensor_frame, arm.tcp_frame)
    np.testing.assert_allclose(X_ST.GetAsMatrix4(), arm.X_ST.GetAsMatrix4(), atol=1e-15)
    np.testing.assert_allclose(arm.X_ST.translation(), [0.0, 0.0, 0.22], atol=0)
    assert arm.tcp_frame.name() == "tcp"


def test_arm_base_pose_is_applied():
    plant, _, parser = _plant()
    X_WB = RigidTransform(RollPitchYaw(0.0, 0.0, 0.7), [0.5, -1.0, 0.2])
    arm = models.add_grinding_arm(plant, X_WB=X_WB, parser=parser)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    X_WF = arm.flange_frame.CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WF.translation(), X_WB.multiply([1.768, 0.0, 0.64]),
                               atol=1e-9)


def test_home_pose(cell):
    plant, _, arm, context = cell
    q = models.home_joint_positions()
    assert q.shape == (6,)
    joints = [plant.GetJointByName(n, arm.arm) for n in arm.joint_names]
    lo = np.array([j.position_lower_limits()[0] for j in joints])
    hi = np.array([j.position_upper_limits()[0] for j in joints])
    assert np.all(q > lo + 0.2) and np.all(q < hi - 0.2)  # 11 deg clear of every limit
    assert abs(q[4]) > math.radians(30.0)  # the wrist is bent: no wrist singularity
    plant.SetPositions(context, arm.arm, q)
    X_WT = arm.tcp_frame.CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WT.translation(), models.HOME_TCP_POSITION_B, atol=1e-9)
    assert 0.9 <= math.hypot(*X_WT.translation()[:2]) <= 1.1
    z_T = X_WT.rotation().matrix()[:, 2]
    np.testing.assert_allclose(z_T @ [0.0, 0.0, 1.0], -1.0, atol=1e-6)
    # KUKA A, B, C = 0, 180, 0 deg, the cell's nominal tool orientation.
    np.testing.assert_allclose(X_WT.rotation().matrix(),
                               RotationMatrix.MakeYRotation(math.pi).matrix(), atol=1e-12)
    J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, arm.tcp_frame,
                                          np.zeros(3), plant.world_frame(), plant.world_frame())
    sigma = np.linalg.svd(J, compute_uv=False)
    assert sigma.min() > 0.2, sigma


# --- fixtures --------------------------------------------------------------------------------

def _inner_face_centres_F(scene_graph, plant, body):
    """Centres of the staves' inner faces, in the fixture frame F."""
    inspector = scene_graph.model_inspector()
    ids = inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kIllustration)
    centres = []
    for g in ids:
        box = inspector.GetShape(g)  # Box(length along x, width, thickness)
        X_FG = inspector.GetPoseInFrame(g)
        # Local +z of a stave points at the axis: its inner face is z_G = +thickness/2.
        centres.append(X_FG.multiply([0.0, 0.0, box.height() / 2]))
    return np.array(centres)


@pytest.mark.parametrize("staves", [24, 7])
def test_concave_cylinder_geometry(staves):
    plant, scene_graph, parser = _plant()
    radius, arc = 0.5, math.radians(120.0)
    (instance,) = parser.AddModelsFromString(
        models.concave_cylinder_urdf(radius, staves=staves), "urdf")
    body = plant.GetBodyByName("concave_cylinder", instance)
    plant.Finalize()
    centres = _inner_face_centres_F(scene_graph, plant, body)
    assert len(centres) == staves
    step = arc / staves
    d = radius * math.cos(step / 2) if staves % 2 == 0 else radius
    np.testing.assert_allclose(np.hypot(centres[:, 1], centres[:, 2]), d, rtol=1e-12)
    assert np.all(centres[:, 2] < 0.0)  # the trough opens upwards
    # The polygon's vertex between staves k and k+1, at angle -arc/2 + (k+1) step from -z.
    phis = -arc / 2 + step * np.arange(1, staves)
    vert = d / math.cos(step / 2) * np.column_stack([np.sin(phis), -np.cos(phis)])
    lowest = min(centres[:, 2].min(), vert[:, 1].min())
    np.testing.assert_allclose(lowest, -radius, rtol=0, atol=1e-12)
    # Each vertex lies on both neighbouring staves' inner faces (the polygon is closed).
    for k, v in enumerate(vert):
        for c in centres[k:k + 2]:
            n = c[1:] / np.linalg.norm(c[1:])
            np.testing.assert_allclose(v @ n, d, rtol=1e-12)


def test_fixtures_are_welded_where_asked():
    plant, _, parser = _plant()
    X_WP = RigidTransform(RollPitchYaw(0.0, 0.1, 0.2), [0.95, 0.0, 0.3])
    X_WC = RigidTransform([1.0, 0.2, 1.05])
    plate = models.add_fixture(plant, "plate", X_WP, parser=parser)
    trough = models.add_fixture(plant, "concave_cylinder", X_WC, radius=0.5, parser=parser)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    assert plant.num_positions() == 0
    for instance, kind, X in ((plate, "plate", X_WP), (trough, "concave_cylinder", X_WC)):
        X_WF = plant.GetBodyByName(kind, instance).EvalPoseInWorld(context)
        np.testing.assert_allclose(X_WF.GetAsMatrix4(), X.GetAsMatrix4(), atol=1e-15)
    assert plant.GetModelInstanceName(trough) == "concave_cylinder_r500"


def test_fixture_errors():
    plant = MultibodyPlant(time_step=1e-3)
    with pytest.raises(ValueError, match="kind must be one of"):
        models.add_fixture(plant, "sphere", RigidTransform())
    with pytest.raises(ValueError, match="radius must be > 0 m, got 0.0"):
        models.add_fixture(plant, "concave_cylinder", RigidTransform(), radius=0.0)
    with pytest.raises(ValueError, match="radius must be > 0 m, got -0.5"):
        models.add_fixture(plant, "concave_cylinder", RigidTransform(), radius=-0.5)
    with pytest.raises(ValueError, match="radius is required"):
        models.add_fixture(plant, "concave_cylinder", RigidTransform())
    with pytest.raises(ValueError, match="radius is only used by"):
        models.add_fixture(plant, "plate", RigidTransform(), radius=0.5)
    with pytest.raises(ValueError, match="X_WF must be a RigidTransform"):
        models.add_fixture(plant, "plate", [0.0, 0.0, 0.0])
    assert plant.num_model_instances() == 2  # nothing was added


@pytest.mark.parametrize("kwargs, field", [
    ({"radius": -1.0}, "radius"), ({"radius": 0.5, "length": 0.0}, "length"),
    ({"radius": 0.5, "arc_deg": 360.0}, "arc_deg"), ({"radius": 0.5, "thickness": -0.01},
                                                     "thickness"),
    ({"radius": 0.5, "staves": 0}, "staves"), ({"radius": 0.5, "staves": 2.5}, "staves"),
])
def test_concave_cylinder_urdf_errors(kwargs, field):
    with pytest.raises(ValueError, match=f"^{field} must"):
        models.concave_cylinder_urdf(**kwargs)


def test_parser_argument_gets_the_package():
    plant = MultibodyPlant(time_step=1e-3)
    parser = Parser(plant)
    parser.SetStrictParsing()
    models.add_grinding_arm(plant, parser=parser)
    models.add_fixture(plant, "plate", RigidTransform(), parser=parser)
    assert parser.package_map().Contains("drake_grind")
    assert not parser.GetAutoRenaming()  # add_fixture restored it
