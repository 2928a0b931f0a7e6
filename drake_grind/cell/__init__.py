"""The grinding cell: the arm and fixture models, :func:`MakeGrindingCell` and its simulation.

- :mod:`drake_grind.cell.robot_models`: loads ``urdf/`` (the KR 16-class arm, the F/T
  sensor and grinder, fixtures) into a MultibodyPlant;
- :mod:`drake_grind.cell.grinding_cell`: ``MakeGrindingCell`` wires the plant, the F/T
  sensor, gravity compensation, the controller, the tool-axis target and the robot
  interface in one DiagramBuilder;
- :mod:`drake_grind.cell.simulation`: ``simulate_cell`` runs an arm scenario and returns
  its logs and metrics;
- :mod:`drake_grind.cell.replay`: the Meshcat replay with the path and the contact force
  drawn in, as one offline HTML file, and ``inline_replay`` to show it in a notebook.
"""
