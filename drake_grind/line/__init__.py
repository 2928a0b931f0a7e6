"""The 1-D loop along the contact normal (paper Section 3.4).

- :mod:`drake_grind.line.loop`: ``MakeLineLoop``, the controller, the robot's position loop
  and the environment spring in one DiagramBuilder;
- :mod:`drake_grind.line.simulation`: ``simulate_line`` runs a 1-D scenario in Drake and
  returns its logs and metrics;
- :mod:`drake_grind.line.reference`: the same loop in plain Python (the test oracle),
  and its linearisation;
- :mod:`drake_grind.line.batch`: the loop for N parameter sets at once;
- :mod:`drake_grind.line.explorer`: the sliders of notebook 02 (``explore_line`` is
  their callback).
"""
