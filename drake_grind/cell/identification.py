"""Identifying the tool in the cell: the arm holds static wrist poses, the F/T sensor model
reads the tool's weight, least squares gives weight, centre of mass and sensor bias."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, RandomSource

from drake_grind.cell.robot_models import add_arm_plant, static_sag
from drake_grind.config import ArmScenario
from drake_grind.models.gravity import identify_tool_gravity
from drake_grind.systems.ft_sensor import FTSensor

__all__ = ["SensorRig", "MakeSensorRig", "identify_tool_in_cell", "identification_report",
           "identification_comparison"]


@dc.dataclass
class SensorRig:
    """The arm and its F/T sensor alone, held in static poses (for identification and tests)."""

    diagram: Diagram
    plant: MultibodyPlant
    arm_model: object
    sensor: FTSensor
    hold: ConstantVectorSource
    simulator: object
    scenario: ArmScenario

    def read_static(self, q, *, settle_s: float = 0.1, samples: int = 1):
        """Hold joint positions ``q`` (rad), wait ``settle_s``, average ``samples`` readings.

        The arm is started at the configuration where its servos hold the
        tool's weight, so it is at rest from the start.

        Returns
        -------
        (R_WS, wrench) : (ndarray (3, 3), ndarray (6,))
            The sensor frame's orientation and the mean ``wrench_measured``.
        """
        plant, sim = self.plant, self.simulator
        ctx = sim.get_mutable_context()
        n = plant.num_positions()
        q = np.asarray(q, dtype=float)
        plant_ctx = plant.GetMyMutableContextFromRoot(ctx)
        self.hold.get_mutable_source_value(self.hold.GetMyMutableContextFromRoot(ctx)
                                           ).SetFromVector(np.concatenate([q, np.zeros(n)]))
        plant.SetPositions(plant_ctx, static_sag(plant, q,
                                                  self.scenario.arm.joint_kp))
        plant.SetVelocities(plant_ctx, np.zeros(n))
        sim.AdvanceTo(ctx.get_time() + settle_s)
        T = 1.0 / self.scenario.sensor.rate_hz
        acc = np.zeros(6)
        sensor_ctx = self.sensor.GetMyContextFromRoot(ctx)
        for _ in range(samples):
            sim.AdvanceTo(ctx.get_time() + T)
            acc += self.sensor.get_wrench_measured_output_port().Eval(sensor_ctx)
        R = plant.EvalBodyPoseInWorld(plant_ctx, self.arm_model.tool_body).rotation().matrix()
        return R, acc / samples


def MakeSensorRig(scenario: ArmScenario, *, seed_offset: int = 7919) -> SensorRig:
    """The arm, its joint servos holding a set-point, and the F/T sensor model; no contact.

    The sensor noise is seeded with ``sensor.seed + seed_offset`` (so that an
    identification does not reuse the noise of the run it serves).
    """
    from pydrake.systems.analysis import Simulator

    builder = DiagramBuilder()
    plant, _, arm_model = add_arm_plant(builder, scenario)
    plant.Finalize()
    n = plant.num_positions()
    hold = builder.AddNamedSystem("hold", ConstantVectorSource(np.zeros(2 * n)))
    builder.Connect(hold.get_output_port(), plant.get_desired_state_input_port(arm_model.arm))
    sensor = builder.AddNamedSystem(
        "ft_sensor", FTSensor(scenario.sensor, arm_model.measuring_joint.index()))
    noise = builder.AddNamedSystem(
        "ft_noise", RandomSource(RandomDistribution.kGaussian, 6, 1.0 / scenario.sensor.rate_hz))
    builder.Connect(plant.get_reaction_forces_output_port(),
                    sensor.get_reaction_forces_input_port())
    builder.Connect(noise.get_output_port(), sensor.get_noise_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    noise.SetRandomContext(noise.GetMyMutableContextFromRoot(ctx),
                           RandomGenerator(scenario.sensor.seed + seed_offset))
    return SensorRig(diagram=diagram, plant=plant, arm_model=arm_model, sensor=sensor,
                     hold=hold, simulator=sim, scenario=scenario)


def identify_tool_in_cell(scenario: ArmScenario, q_center, *, progress=None):
    """Identify tool weight, centre of mass and sensor bias from static poses of the arm.

    The arm holds ``compensation.poses`` wrist configurations around ``q_center``
    (A4, A5, A6 turned by up to 90, 50 and 90 degrees; seeded), waits for the
    transient to die out, and averages ``compensation.samples_per_pose`` readings
    of the same sensor model (bias, noise, quantisation) at each; the least
    squares of :func:`drake_grind.models.gravity.identify_tool_gravity` does the rest.

    Returns
    -------
    IdentificationResult
    """
    rig = MakeSensorRig(scenario)
    plant = rig.plant
    rng = np.random.default_rng(scenario.sensor.seed)
    cfg = scenario.compensation
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    R_list, wrenches = [], []
    q_center = np.asarray(q_center, dtype=float)
    for i in range(cfg.poses):
        q = q_center.copy()
        if i > 0:
            q[3:6] += np.radians(rng.uniform([-90, -50, -90], [90, 50, 90]))
        q = np.clip(q, lo + 0.05, hi - 0.05)
        R, w = rig.read_static(q, samples=cfg.samples_per_pose)
        R_list.append(R)
        wrenches.append(w)
        if progress is not None:
            progress((i + 1) / cfg.poses)
    return identify_tool_gravity(R_list, wrenches)


def identification_report(cell) -> dict:
    """Identified vs true tool weight, centre of mass and sensor bias (errors in SI) of a
    :class:`~drake_grind.cell.grinding_cell.GrindingCell` built with an identification."""
    est, true = cell.identification.model, cell.true_gravity_model
    return {
        "identified_weight_N": est.weight,
        "identification_weight_error_N": est.weight - true.weight,
        "identification_com_error_mm": 1e3 * float(np.linalg.norm(
            np.subtract(est.com_S, true.com_S))),
        "identification_force_bias_error_N": float(np.linalg.norm(
            np.subtract(est.force_bias_S, true.force_bias_S))),
        "identification_torque_bias_error_Nm": float(np.linalg.norm(
            np.subtract(est.torque_bias_S, true.torque_bias_S))),
    }


def identification_comparison(cell) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """True and identified tool parameters side by side, in display units.

    Returns ``{"weight G [N]": (true, identified), "com_S [mm]": ..., "force bias [N]": ...,
    "torque bias [N m]": ...}``, each a pair of arrays; ``cell`` is a
    :class:`~drake_grind.cell.grinding_cell.GrindingCell` built with an identification.
    """
    est, true = cell.identification.model, cell.true_gravity_model
    return {
        "weight G [N]": (np.array([true.weight]), np.array([est.weight])),
        "com_S [mm]": (1e3 * np.array(true.com_S), 1e3 * np.array(est.com_S)),
        "force bias [N]": (np.array(true.force_bias_S), np.array(est.force_bias_S)),
        "torque bias [N m]": (np.array(true.torque_bias_S), np.array(est.torque_bias_S)),
    }
