# The paper's Section 3.4.2 case (Fig. 15) through the arm: the plate's stiffness steps from
# 15000 to 10000 N/m at 2.5 s while the tool presses at F_d = 5 N.
kind: arm
name: arm-stiffness-step
description: "Fig. 15 through the arm: plate k_e 15000 -> 10000 N/m at 2.5 s, x_e = 0.010 m, F_d = 5 N"
duration: 5.0                    # s
controller:
  f_d: 5.0                       # N
  period: 0.001                  # s
  adaptation:
    contact_force_threshold: 0.5 # N
surface:
  kind: plate
  k_e: 15000.0                   # N/m
  x_e: 0.010                     # m
  k_e_steps:
    - {time: 2.5, value: 10000.0}  # s, N/m
sensor:
  force_noise_std_N: 0.0
compensation:
  mode: identified
arm:
  interface_period: 0.004
  tcp_start_xyz: [0.95, 0.0, 0.55]
  tcp_start_abc_deg: [0.0, 180.0, 0.0]
