# Paper Section 3.4.1 (Fig. 14): the surface position steps 1 mm towards the tool at 2.5 s.
# Table 1 controller with the paper's own adaptive law; the robot starts at rest in free
# space 10 mm before the surface, so the impact is simulated.
name: position-step
description: "Paper Fig. 14: k_e = 15000 N/m, x_e 0.010 -> 0.009 m at 2.5 s, F_d = 5 N"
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
  x_e_steps:
    - {time: 2.5, value: 0.009}   # s, m
robot:
  model: ideal
  x0: 0.0                # m, 10 mm before the surface
safety:
  # The surface's instantaneous 1 mm step raises the force by 15 N within one sample; a
  # spike filter tighter than that (the default 10 N) would hold the step back 5 ms.
  spike_step: 20.0               # N
