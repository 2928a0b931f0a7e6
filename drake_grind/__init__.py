"""drake_grind: simulation and analysis of robotic constant-force grinding in Drake.

Implements Luo, Qiu, Huang, "Dynamic Trajectory Planning for Automatic Grinding
of Large-Curved Forgings Based on Adaptive Impedance Control Strategy",
Actuators 2025, 14, 487, with the corrections of ``EQUATIONS.md``.
"""

__version__ = "0.1.0"
