# An acoustic measurement cell: the robot stands on a table; the source under
# test sits on a thin stand in front of it, with free space around so the
# microphone can circle it. Poses [x, y, z, roll, pitch, yaw] in the robot
# base frame (m, rad); sizes in m.
objects:
  - name: table
    type: box
    pose: [0.3, 0.0, -0.025, 0, 0, 0]
    size: [1.6, 1.4, 0.05]
    allowed_base_contact: true     # the base stands on it
  - name: stand
    type: cylinder
    pose: [0.5, 0.0, 0.2, 0, 0, 0]
    size: [0.012, 0.4]             # radius, length: from the table to the source
  - name: source
    type: sphere
    pose: [0.5, 0.0, 0.45, 0, 0, 0]
    size: [0.06]                   # the loudspeaker under test (radius)
studied_object:
  pose: [0.5, 0.0, 0.45, 0, 0, 0]
  size: [0.12, 0.12, 0.12]
