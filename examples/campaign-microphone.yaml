# Simulated microphone campaign on the campaign runner: a Franka Panda carries
# a microphone over a coarse geodesic sphere (0.5 m, 12 cm edges, P0: one
# point per triangle) around a monopole on a stand; each reachable point is
# measured at three frequencies into JOURNAL/data/wp_NNNNN.csv (x, y, z,
# frequency, re, im; p(t) = Re{P e^{+i w t}}). A few seconds.
#
#   metrobot campaign run examples/campaign-microphone.yaml --journal out/mic
#   metrobot acoustic collect --journal out/mic --output out/mic.csv
campaign:
  id: microphone-demo
  seed: 1
robot:
  urdf: panda
  tool_link: panda_link8
  home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
cell: ../data/cells/acoustic-stand.yaml
trajectory:
  type: acoustic_mesh
  diameter: 0.5
  resolution: 0.12
  elements: P0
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
  source: "monopole:0.5,0,0.45"
  frequencies: "500,1000,2000"
  sigma_position: 0.0          # m per axis
  sigma_measure: 0.02          # relative, complex circular
  settle_time_s: 0.3
  measure_time_s: 0.5
  seed: 4
