# Paper Section 3.4.2 (Fig. 15): the environment stiffness steps from 15000 to 10000 N/m at
# 2.5 s (the text prints "K_e = 10"; read as 10,000 N/m, EQUATIONS.md). Table 1 controller with
# the paper's own adaptive law; the robot starts at rest 10 mm before the surface.
name: stiffness-step
description: "Paper Fig. 15: x_e = 0.010 m, k_e 15000 -> 10000 N/m at 2.5 s, F_d = 5 N"
duration: 5.0            # s
controller:
  f_d: 5.0               # N
  period: 0.001          # s
  discretisation: corrected
  initialisation: at_rest
  impedance: {m_d: 3.0, b_d: 500.0, k_d: 20000.0}
  # controller.kind: the default, auto, runs the paper's adaptive law (paper-adaptive)
  adaptation:
    k_e_hat0: 20000.0    # N/m
    x_e_hat0: 0.013      # m
    r1: 10.0
    r2: 20.0
environment:
  k_e: 15000.0           # N/m
  x_e: 0.010             # m
  k_e_steps:
    - {time: 2.5, value: 10000.0}  # s, N/m
robot:
  model: ideal
  x0: 0.0                # m, 10 mm before the surface
