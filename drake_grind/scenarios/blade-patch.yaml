# The paper's constant-force grinding experiment (Section 5): a 200 x 300 mm patch near the
# tip edge of the blade, zigzag path with 20 mm track spacing, 25 mm grinding step and 20 mm
# feed step, at 16 N through the arm cell, with the paper's adaptive impedance controller
# and dynamic trajectory (correct the current taught point, compensate the next).
# Disturbances: a clamped part 0.5 mm off and tilted 0.1 / -0.05 deg from where it was
# taught, sensor noise and bias, milling marks 50 um high at 2 mm pitch (assumed; the paper
# gives none), wheel wear off. One pass by default (`drake-grind run --passes 20` for the
# paper's 20).
kind: job
name: blade-patch
description: "Paper Section 5: zigzag over a 200 x 300 mm blade patch at 16 N through the arm"
passes: 1
controller:
  f_d: 16.0                       # N
  period: 0.001                   # s
  adaptation:
    k_e_hat0: 15000.0             # N/m, the nominal part stiffness
    x_e_hat0: 0.0                 # m, the taught points lie on the nominal surface
    contact_force_threshold: 1.0  # N, above the sensor noise
sensor:
  force_noise_std_N: 0.1          # N
  torque_noise_std_Nm: 0.005      # N m
  seed: 11
compensation:
  mode: identified
workpiece:
  kind: blade
  patch_centre_xyz: [0.95, 0.0, 0.40]   # m, in the robot base frame
  k_e: 15000.0                    # N/m
  mu: 0.3
path:
  kind: zigzag
  track_spacing_mm: 20.0
  grinding_step_mm: 25.0
  feed_step_mm: 20.0
  feed_speed: 0.09                # m/s
  blend_zone_mm: 10.0             # corner zone (KUKA C_DIS); clipped at half a segment
  max_acceleration: 2.0           # m/s^2, the tool along and across the path
  max_jerk: 50.0                  # m/s^3
  approach_mm: 10.0
  dwell: 0.8                      # s
  compensate_next: true
disturbances:
  part_offset_mm: 0.5
  part_tilt_deg: [0.1, -0.05]
  milling_marks: true
  mark_height_um: 50.0
  mark_width_mm: 2.0
removal:
  enabled: true
  resolution_mm: 0.5
