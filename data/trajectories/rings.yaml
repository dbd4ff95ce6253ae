# Half-sphere rings for a 3D scan: 8 poses at each of latitudes pi/3, pi/4, pi/6, radius 0.2 m.
trajectory:
  type: rings
  radius: 0.2
  count: 8
  latitudes: [1.0471975511965976, 0.7853981633974483, 0.5235987755982988]
