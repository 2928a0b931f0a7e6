# The paper's Section 3.4.1 case (Fig. 14) through the arm: the KR 16-class arm holds the
# 3.5 kg grinder 10 mm above a plate, approaches, presses at F_d = 5 N, and the plate rises
# 1 mm at 2.5 s. The normal force comes from the wrist F/T sensor after gravity (and inertia)
# compensation with a tool model identified from 12 static poses.
kind: arm
name: arm-position-step
description: "Fig. 14 through the arm: plate x_e 0.010 -> 0.009 m at 2.5 s, k_e = 15000 N/m, F_d = 5 N"
duration: 5.0                    # s
controller:
  f_d: 5.0                       # N
  period: 0.001                  # s
  adaptation:
    contact_force_threshold: 0.5 # N, above the sensor's noise floor
surface:
  kind: plate
  k_e: 15000.0                   # N/m
  x_e: 0.010                     # m ahead of the TCP start
  x_e_steps:
    - {time: 2.5, value: 0.009}  # s, m
sensor:
  force_noise_std_N: 0.0         # noise-free, to compare with the 1-D model
compensation:
  mode: identified
arm:
  interface_period: 0.004        # s (KUKA RSI)
  tcp_start_xyz: [0.95, 0.0, 0.55]       # m, in the robot base frame
  tcp_start_abc_deg: [0.0, 180.0, 0.0]   # tool axis straight down
safety:
  # The surface's instantaneous 1 mm step raises the force by 15 N within one sample; a
  # spike filter tighter than that (the default 10 N) would hold the step back 5 ms.
  spike_step: 20.0               # N
