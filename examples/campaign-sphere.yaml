# Simulated spherical measurement campaign: a Franka Panda on a table, a wall
# on its right, a 0.5 m measurement sphere (5 cm resolution, 361 poses) around
# the studied object; every pose is checked (IK, limits, collisions,
# singularities) and the reachable ones are visited along collision-checked
# paths. Simulated robot (realistic motion time, no faults) and a simulated
# device writing one small data file per waypoint. About 40 s in all.
#
#   metrobot campaign run examples/campaign-sphere.yaml --journal out/sphere
#   (Ctrl-C pauses cleanly; kill -9 loses nothing)
#   metrobot campaign resume --journal out/sphere
#   metrobot campaign status --journal out/sphere --json
campaign:
  id: sphere-demo
  seed: 1
robot:
  urdf: panda
  tool_link: panda_link8
  home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
cell: ../data/cells/table-wall.yaml
trajectory:
  type: sphere
  diameter: 0.5
  resolution: 0.05
execution:
  velocity_scaling: 0.3        # of the URDF joint velocity limits
  acceleration_scaling: 0.3    # of driver.acceleration_limit_rad_s2
  move_retries: 2              # after a protective stop / timeout (recover, then retry)
  measure_retries: 2
  stop_on_failure: false
driver:
  type: simulated
  time_scale: 0.05             # wall time / simulated time (1 = real time)
  acceleration_limit_rad_s2: 10.0
  protective_stop_probability: 0.0
  timeout_probability: 0.0
  seed: 3
device:
  type: simulated
  settle_time_s: 0.5           # simulated seconds (scaled by driver.time_scale)
  measure_time_s: 1.0
  failure_probability: 0.0
  seed: 4
