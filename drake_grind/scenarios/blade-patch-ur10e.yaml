# blade-patch on the project's second arm: the UR10e-class 6R arm of urdf/ur10e/ur10e.urdf
# (Universal Robots' published DH kinematics and masses), standing on a 0.3 m pedestal 0.3 m
# closer to the part than the KR 16 (its reach is 1.3 m), with the same F/T sensor and grinder
# at its flange, and softer joint servos. Everything else is blade-patch's.
kind: job
name: blade-patch-ur10e
description: "blade-patch with the UR10e-class arm (URDF from UR's DH parameters) on a pedestal"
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
arm:
  model: package://drake_grind/ur10e/ur10e.urdf
  base_frame: base_link
  flange_frame: flange
  base_pose: [0.3, 0.0, 0.3, 0.0, 0.0, 0.0]             # m, m, m, deg, deg, deg
  start_joint_deg: [165.0, -94.0, 111.0, -107.0, -90.0, 75.0]   # elbow up, wrist down
  # 0.3 x the KR 16's servo stiffness (measured on a 60 x 40 mm patch: at the KR's, the light
  # arm passes the interface's 4 ms velocity steps to the tool as ~100 N inertial spikes that
  # saturate the F/T sensor's 10 N m torque range and the job stops; at 0.1 x the force
  # error RMS is 1.45 N, at 0.3 x 0.52 N)
  joint_kp: [3.0e5, 3.0e5, 1.5e5, 3.0e4, 3.0e4, 1.5e4]  # N m/rad
  # 2 sqrt(kp M_ii), M_ii = (4.00, 6.56, 4.70, 0.304, 0.224, 0.0138) kg m^2 at the home pose
  joint_kd: [2.2e3, 2.8e3, 1.7e3, 1.9e2, 1.65e2, 2.7e1]  # N m s/rad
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
