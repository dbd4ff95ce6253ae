# The cell of `metrobot characterize` (issue 12): the robot stands on a table;
# in front of it a turntable (its drive under the table) turns the object on a
# thin post (axis vertical through (0.55, 0, z), the post's top at z = 0.30 m), so that the probe can
# reach under the object as well as around it. The object is not part of the
# cell: the software scans it and adds the scanned mesh, grown by a safety
# distance, as a collision object. Poses [x, y, z, roll, pitch, yaw] in the
# robot base frame (m, rad); sizes in m.
objects:
  - name: table
    type: box
    pose: [0.3, 0.0, -0.025, 0, 0, 0]
    size: [1.6, 1.4, 0.05]
    allowed_base_contact: true     # the base stands on it
  - name: post
    type: cylinder
    pose: [0.55, 0.0, 0.15, 0, 0, 0]
    size: [0.02, 0.30]             # the turntable's shaft, from the table to the object's seat (z 0.30)
