# Gravity compensation where it matters: the tool keeps F_d = 10 N on a concave cylinder
# (R = 500 mm, axis along the robot's y) while it travels 40 degrees around the trough and
# rolls 60 degrees about its own axis, so the sensor's A, B, C change by tens of degrees and
# the tool's weight moves between the sensor axes. The wheel is tilted by theta_min of the
# radius (EQUATIONS.md 2.2: about 2.15 deg at R = 500 mm, D = 75 mm). Sensor noise on.
kind: arm
name: arm-reorient
description: "10 N on a concave cylinder R = 0.5 m while the tool sweeps 40 deg and rolls 60 deg"
duration: 7.0                    # s
controller:
  f_d: 10.0                      # N
  period: 0.001                  # s
  adaptation:
    contact_force_threshold: 1.0 # N
surface:
  kind: concave_cylinder
  radius: 0.5                    # m
  k_e: 15000.0                   # N/m
  x_e: 0.010                     # m
  mu: 0.3                        # F_t / F_n while sliding (paper: 0.2 to 0.5)
sensor:
  force_noise_std_N: 0.05        # N
  torque_noise_std_Nm: 0.003     # N m
  seed: 3
compensation:
  mode: identified
arm:
  tcp_start_xyz: [0.95, 0.0, 0.55]
  tcp_start_abc_deg: [90.0, 180.0, 0.0]   # tool down; tool x along the robot's y
  tilt_deg: 2.15                 # deg, theta_min(R = 0.5 m, D = 75 mm)
sweep:
  enabled: true
  start_time: 2.5                # s, after the touch-down's hand-over (1.96 s) has settled
  duration: 3.5                  # s
  angle_deg: 40.0                # deg about the cylinder axis
  roll_deg: 60.0                 # deg about the tool axis
