# Rigid marker body: 7 reflective spheres (motion-capture / laser-tracker targets)
# rigidly attached to the robot's tool link (panda_link8 for the Panda, tool0 for
# the UR10e; the same body is used on both robots).
# Coordinates are marker-sphere centres in the tool-link frame, units: metres
# (z points away from the flange; all markers at z >= 0.03 on the tool side).
# Non-coplanar, no three nearly colinear, all pairwise distances distinct, so the
# pose of the body is unambiguous.
markers:
  - [0.050, 0.020, 0.045]
  - [-0.045, 0.055, 0.050]
  - [-0.055, -0.060, 0.065]
  - [0.085, -0.050, 0.090]
  - [0.005, 0.100, 0.130]
  - [-0.100, -0.015, 0.155]
  - [0.040, 0.025, 0.175]
