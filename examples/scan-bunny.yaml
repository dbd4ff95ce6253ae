# metrobot scan run examples/scan-bunny.yaml --output out/scan-bunny
# A simulated 10-view ring scan of the 10 cm Stanford bunny with a RealSense
# D435 on a Panda. Units: m, rad. Frames: robot base.
scan:
  id: scan-bunny
  seed: 7                 # camera noise, hand-eye error direction, calibration noise (echoed in report.json)
object:
  mesh: bunny             # bunny | sphere:R | box:SX,SY,SZ | cylinder:R,H | composite[:L] | a mesh file
  size_m: 0.1             # largest extent
  pose: [0.45, 0.0, 0.1, 0.0, 0.0, 0.0]   # T_base_object: x, y, z, roll, pitch, yaw
camera:
  model: d435
  min_range_m: 0.11       # the bunny is 0.15-0.25 m from the camera: needs the close-range disparity shift
  noise: true
trajectory:
  type: ring              # ring | half-sphere (uses latitudes)
  latitude: 0.7853981634  # pi/4
  radius: 0.2
  count: 10
handeye:
  truth: [0.035, -0.02, 0.06, 0.05, -0.08, 1.6]   # T_flange_camera: x, y, z, roll, pitch, yaw
  error_translation_m: 0.002   # what the robot believes before calibration
  error_rotation_rad: 0.0045
  calibrate: true              # the robot moves the camera around a target where the object will be
  method: refined
  # 8 azimuths x 3 latitudes x 3 rolls = 72 poses: 24 half-sphere stations, each
  # at three rolls 120 deg apart (build/bench/handeye_design compares designs;
  # rolls [0] is the plain look-at set, whose error has a long tail)
  calibration_azimuths: 8
  calibration_latitudes: [1.0471975512, 0.7853981634, 0.5235987756]
  calibration_rolls: [0.0, 2.1, -2.1]   # rad about the optical axis (the nearest reachable roll if not)
  calibration_tilt: 0.0                 # rad, optical axis off the target, alternating sign
  calibration_radius_m: 0.2
robot:
  urdf: panda             # the model the software believes (nominal or calibrated URDF)
  # true_urdf: out/run/calibration/true.urdf   # the simulated arm that really moves (default: urdf)
  placement: runner       # runner: IK + paths + simulated driver + journal; direct: flange poses set directly
  sigma_translation_m: 0.0001  # repeatability at the flange, per axis: noise of every reported flange pose
  sigma_rotation_rad: 0.0005   # (scan frames and hand-eye poses alike)
  # model_error_m: 0.0003      # the believed model's own error (RMS); default: calibration.json's validation
  #                            # RMS next to robot.urdf, else 5 mm (a nominal URDF). Sets the registration
  #                            # priors and the cell survey's residual check.
  time_scale: 0.001
reconstruction:
  method: pose-graph      # none | sequential | pose-graph
  noise_floor: false      # true: also reconstruct with the true camera poses
evaluation:
  samples: 100000
