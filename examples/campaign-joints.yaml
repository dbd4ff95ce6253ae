# A short simulated campaign (8 Panda joint targets, about 5 s), with a few
# injected faults: protective stops are recovered and retried, failed
# measurements are retried (execution.*_retries).
#
#   metrobot campaign run examples/campaign-joints.yaml --journal out/joints
campaign:
  id: joints-demo
robot:
  urdf: panda
  tool_link: panda_link8
trajectory:
  type: joints
  waypoints:
    - [-1.4000, -0.3000, 0.0000, -2.3000, 0.4000, 1.6000, 0.7850]
    - [-0.4667, -0.3000, 0.2598, -2.3000, 0.2000, 1.7732, 1.2180]
    - [0.4667, -0.3000, -0.2598, -2.3000, -0.2000, 1.7732, 1.2180]
    - [1.4000, -0.3000, -0.0000, -2.3000, -0.4000, 1.6000, 0.7850]
    - [1.4000, 0.2000, 0.0000, -1.9000, 0.4000, 1.9000, 0.7850]
    - [0.4667, 0.2000, 0.2598, -1.9000, 0.2000, 2.0732, 1.2180]
    - [-0.4667, 0.2000, -0.2598, -1.9000, -0.2000, 2.0732, 1.2180]
    - [-1.4000, 0.2000, -0.0000, -1.9000, -0.4000, 1.9000, 0.7850]
execution:
  velocity_scaling: 0.3
  acceleration_scaling: 0.3
  move_retries: 2
  measure_retries: 2
  stop_on_failure: false
driver:
  type: simulated
  time_scale: 0.2
  protective_stop_probability: 0.1
  timeout_probability: 0.0
  seed: 3
device:
  type: simulated
  settle_time_s: 0.5
  measure_time_s: 1.0
  failure_probability: 0.1
  seed: 4
