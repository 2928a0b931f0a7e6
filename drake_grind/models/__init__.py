"""The pure models: physics and maths of the paper, no Drake systems.

- :mod:`~drake_grind.models.contact`: bowl-wheel geometry on a curved surface (h_max,
  theta_min, the annular contact sector; Fig. 5 and Fig. 8);
- :mod:`~drake_grind.models.removal`: Preston removal, sliding speed, the Werner-type
  grinding force, ``F_t = mu F_n``, grinding efficiency;
- :mod:`~drake_grind.models.impedance`: position-based impedance, its steady-state error,
  the corrected and the printed (Eq. 38) discretisations and their stability limits;
- :mod:`~drake_grind.models.adaptive`: the online estimator of ``k_e`` and ``x_e``;
- :mod:`~drake_grind.models.gravity`: KUKA A/B/C, the tool's weight in the sensor frame,
  its compensation and least-squares identification;
- :mod:`~drake_grind.models.workpiece`: graph surfaces with curvatures, the blade, user
  height grids, curvature zones;
- :mod:`~drake_grind.models.discretise`: exact zero-order-hold discretisation;
- :mod:`~drake_grind.models.scalar`: branches that work for every Drake scalar type.

Everything is SI. The Drake systems in :mod:`drake_grind.systems` call these functions.
"""
