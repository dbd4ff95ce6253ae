# Simulated acoustic campaign: a Franka Panda carries a microphone over a
# 0.5 m geodesic sphere (P1, 5 cm edges: 362 points) around a source on a
# stand; every point is checked (IK, limits, collisions with the stand and the
# source, singularities) and the reachable ones are measured through the
# durable campaign runner. Then the field is reconstructed from what was
# measured and predicted on a 0.5 m circle, against the analytic source.
#
#   metrobot acoustic campaign examples/campaign-acoustic.yaml --output out/acoustic
#   (Ctrl-C pauses; the same command resumes)
campaign:
  id: acoustic-demo
  seed: 1
robot:
  urdf: panda
  tool_link: panda_link8
  home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
cell: ../data/cells/acoustic-stand.yaml
trajectory:
  type: acoustic_mesh
  diameter: 0.5
  resolution: 0.05
  elements: P1
execution:
  velocity_scaling: 0.5
  acceleration_scaling: 0.5
  move_retries: 2
  measure_retries: 2
driver:
  type: simulated
  time_scale: 0.01
  seed: 3
device:
  type: microphone
  source: "monopole:0.53,0.02,0.47+pointdipole:0.48,-0.01,0.45,1,0.5,0.2,0.05"
  frequencies: "250,500,1000,1500"
  sigma_position: 0.0002
  sigma_measure: 0.01
  settle_time_s: 0.3
  measure_time_s: 1.0
  seed: 4
