"""Every Drake LeafSystem of the package, one a file, named after it.

1-D loop (``TemplateSystem`` s, so they linearise and convert to symbolic):

- :class:`~drake_grind.systems.adaptive_impedance.AdaptiveImpedanceController` (and
  ``CompiledAdaptiveImpedanceController``, its law in C++: a small Diagram,
  :mod:`drake_grind.systems.compiled_law`, what the cell and the job run)
- :class:`~drake_grind.systems.environment_spring.EnvironmentSpring`
- :class:`~drake_grind.systems.robot_position_loop.RobotPositionLoop`

The grinding cell and the job:

- :class:`~drake_grind.systems.ft_sensor.FTSensor` (the F/T sensor with gravity bias)
- :class:`~drake_grind.systems.gravity_compensator.GravityCompensator`
- :class:`~drake_grind.systems.environment_spring_3d.EnvironmentSpring3D` and
  :class:`~drake_grind.systems.environment_spring_3d.WorkpieceSpring3D`
- :class:`~drake_grind.systems.tool_axis_target.ToolAxisTarget`
- :class:`~drake_grind.systems.robot_interface.RobotInterface`
- :class:`~drake_grind.systems.trajectory_manager.TrajectoryManager`
- :class:`~drake_grind.systems.material_removal.MaterialRemoval`
- :class:`~drake_grind.systems.tool_pose_servo.ToolPoseServo` (the reduced job engine's
  robot: the TCP exactly where the interface sends it, no arm)

Each is importable from its module or from here. Sign convention (EQUATIONS.md): ``x``
along the contact normal, positive INTO the workpiece; ``f = k_e max(x - x_e, 0)``;
``e = f_d - f``.
"""

from drake_grind.systems.adaptive_impedance import (
    AdaptiveImpedanceController,
    AdaptiveImpedanceController_,
    CompiledAdaptiveImpedanceController,
)
from drake_grind.systems.environment_spring import EnvironmentSpring, EnvironmentSpring_
from drake_grind.systems.environment_spring_3d import EnvironmentSpring3D, WorkpieceSpring3D
from drake_grind.systems.ft_sensor import FTSensor
from drake_grind.systems.gravity_compensator import GravityCompensator
from drake_grind.systems.material_removal import MaterialRemoval
from drake_grind.systems.robot_interface import RobotInterface
from drake_grind.systems.robot_position_loop import RobotPositionLoop, RobotPositionLoop_
from drake_grind.systems.tool_axis_target import ToolAxisTarget
from drake_grind.systems.tool_pose_servo import ToolPoseServo
from drake_grind.systems.trajectory_manager import PathTiming, TrajectoryManager

__all__ = [
    "AdaptiveImpedanceController",
    "AdaptiveImpedanceController_",
    "CompiledAdaptiveImpedanceController",
    "EnvironmentSpring",
    "EnvironmentSpring_",
    "EnvironmentSpring3D",
    "FTSensor",
    "GravityCompensator",
    "MaterialRemoval",
    "PathTiming",
    "RobotInterface",
    "RobotPositionLoop",
    "RobotPositionLoop_",
    "ToolAxisTarget",
    "ToolPoseServo",
    "TrajectoryManager",
    "WorkpieceSpring3D",
]
