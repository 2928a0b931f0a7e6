"""Typed configuration of the controller, the environment and the robot loop.

These dataclasses are the schema of the scenario YAML files (loaded with
pydrake's ``yaml_load_typed``; see :mod:`drake_grind.scenarios`) and the
parameters of the Drake systems in :mod:`drake_grind.systems`. Every field is
SI; its unit is in the comment beside it. Defaults are the paper's Table 1.

``validate()`` on each raises ``ValueError`` naming the field and its allowed
range; the systems call it, so a bad value is caught before a simulation runs.

One module per layer, every name importable from here:

- :mod:`~drake_grind.config.controller`: the force laws' parameters (impedance,
  adaptation, RLS, variable impedance, PI force) and ``ControllerConfig``;
- :mod:`~drake_grind.config.safety`: the approach, the supervisor's limits, injected faults;
- :mod:`~drake_grind.config.line`: the 1-D environment, robot loop, sensor, ``LineScenario``;
- :mod:`~drake_grind.config.cell`: the arm, the F/T sensor, compensation, ``ArmScenario``;
- :mod:`~drake_grind.config.job`: workpiece, path, removal, logs, ``JobScenario``.
"""

from drake_grind.config.cell import (  # noqa: F401
    COMPENSATION_MODES,
    DEFAULT_JOINT_KD,
    DEFAULT_JOINT_KP,
    SURFACE_KINDS,
    ArmConfig,
    ArmScenario,
    CompensationConfig,
    FTSensorConfig,
    RobotArmConfig,
    SurfaceConfig,
    SweepConfig,
)
from drake_grind.config.controller import (  # noqa: F401
    CONTROLLER_KINDS,
    DISCRETISATIONS,
    INITIALISATIONS,
    MAX_DURATION,
    MAX_REFERENCE_OFFSET,
    ROBOT_MODELS,
    AdaptationConfig,
    ControllerConfig,
    ImpedanceConfig,
    PiForceConfig,
    RlsConfig,
    VariableImpedanceConfig,
)
from drake_grind.config.job import (  # noqa: F401
    MESH_SUFFIXES,
    PATH_KINDS,
    WORKPIECE_KINDS,
    DisturbanceConfig,
    JobScenario,
    LogConfig,
    PathConfig,
    RemovalConfig,
    WorkpieceConfig,
)
from drake_grind.config.line import (  # noqa: F401
    EnvironmentConfig,
    ForceSensorConfig,
    LineScenario,
    RobotLoopConfig,
    Step,
)
from drake_grind.config.safety import (  # noqa: F401
    APPROACH_MODES,
    FAULT_KINDS,
    SENSOR_FAULTS,
    ApproachConfig,
    FaultConfig,
    SafetyConfig,
    check_fault_schedule,
)
