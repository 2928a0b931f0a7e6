# The paper's experiment (Section 5) on a scanned part: the blade patch of blade-patch,
# exported as a triangle mesh in mm with 20 um of scanner-like noise
# (urdf/workpieces/blade_patch.stl, written by `python -m drake_grind.models.mesh_files`),
# the 200 x 300 mm patch given in the mesh's frame by its centre point, normal and width
# direction, fitted by a least-squares bicubic spline (models.mesh_surface). Everything else
# is blade-patch's: the zigzag at 16 N through the arm, the same disturbances.
kind: job
name: blade-mesh
description: "blade-patch on a scanned mesh: the patch of an STL (mm, 20 um noise) fitted by a spline"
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
  kind: mesh
  mesh_file: package://drake_grind/workpieces/blade_patch.stl
  mesh_units: mm
  patch_point_mm: [880.0, 340.0, 93.935]      # patch centre on the surface, mesh frame
  patch_normal: [0.0739, -0.2655, 0.9613]     # outward, mesh frame
  patch_x_axis: [1.0, 0.0, 0.0]               # the patch's width runs along the mesh's x
  patch_size_mm: [200.0, 300.0]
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
