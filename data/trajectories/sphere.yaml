# Spherical measurement mesh around the studied object: 0.5 m diameter, 5 cm
# between points (~370 poses), sensor axis pointing at the centre.
trajectory:
  type: sphere
  diameter: 0.5
  resolution: 0.05
