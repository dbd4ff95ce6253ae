# Simulated depth-camera campaign on the campaign runner: a Franka Panda
# carries a RealSense D435 (on its flange, optical axis along the flange z)
# around the Stanford bunny, one frame per view; every view is checked (IK,
# limits, singularities) and the reachable ones are visited along
# collision-checked paths. The frames (docs/SCAN_FILES.md) go to
# JOURNAL/data and can be fused afterwards. A few seconds.
#
#   metrobot campaign run examples/campaign-depth-camera.yaml --journal out/depth
#   metrobot campaign status --journal out/depth --json
#   metrobot scan reconstruct --frames out/depth/data --handeye identity --output out/depth-mesh
campaign:
  id: depth-camera-demo
  seed: 1
robot:
  urdf: panda
  tool_link: panda_link8
  home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
trajectory:
  type: rings                  # views on a ring around the object, looking at its centre
  center: [0.45, 0.0, 0.1]
  radius: 0.25
  latitudes: [0.785]
  count: 8
execution:
  velocity_scaling: 0.5
  acceleration_scaling: 0.5
  move_retries: 2
  measure_retries: 2
driver:
  type: simulated
  time_scale: 0.01             # wall time / simulated time
  seed: 3
device:
  type: depth_camera
  camera: d435                 # d435 | d405
  min_range_m: 0.11
  noise: true                  # stereo depth noise, dropouts, flying pixels
  object: bunny                # or box:SX,SY,SZ, sphere:R, cylinder:R,H, a mesh file
  object_size_m: 0.1           # largest extent after scaling
  object_pose: [0.45, 0.0, 0.1, 0, 0, 0]   # T_base_object [x, y, z, roll, pitch, yaw]
  T_tool_camera: [0, 0, 0, 0, 0, 0]        # the camera on the tool link
  sigma_translation_m: 0.0     # noise of the flange pose the frames record
  sigma_rotation_rad: 0.0
  settle_time_s: 0.3           # simulated seconds (scaled by driver.time_scale)
  measure_time_s: 0.1
  seed: 4
