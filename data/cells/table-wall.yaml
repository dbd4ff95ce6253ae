# A robot cell: the robot stands on a table, a wall on its right, the studied
# object on the table in front of it. Poses [x, y, z, roll, pitch, yaw] in the
# robot base frame (m, rad); sizes in m.
objects:
  - name: table
    type: box
    pose: [0.3, 0.0, -0.025, 0, 0, 0]
    size: [1.6, 1.4, 0.05]
    allowed_base_contact: true     # the base stands on it
  - name: wall
    type: box
    pose: [0.3, -0.62, 0.6, 0, 0, 0]
    size: [1.6, 0.05, 1.3]
  - name: object_stand
    type: cylinder
    pose: [0.55, 0.0, 0.06, 0, 0, 0]
    size: [0.05, 0.12]             # radius, length
studied_object:
  pose: [0.55, 0.0, 0.2, 0, 0, 0]
  size: [0.15, 0.15, 0.15]
