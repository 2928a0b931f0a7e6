"""drake_grind: simulation and analysis of robotic constant-force grinding in Drake.

Implements Luo, Qiu, Huang, "Dynamic Trajectory Planning for Automatic Grinding
of Large-Curved Forgings Based on Adaptive Impedance Control Strategy",
Actuators 2025, 14, 487, with the corrections of ``EQUATIONS.md``.
"""

import importlib.metadata as _metadata

try:
    #: The version, read from the installed package's metadata (pyproject.toml).
    __version__ = _metadata.version("drake_grind")
except _metadata.PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0+unknown"
