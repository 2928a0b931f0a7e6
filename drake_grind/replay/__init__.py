"""Recorded logs through the package's systems (``replay_log``) and the model calibrated
from them (``calibration``)."""
