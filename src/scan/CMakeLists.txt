# Geometric scan: simulated depth camera, reference objects, registration and
# fusion (Open3D, only in narrow .cpp files), quality metrics.
file(GLOB SCAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(scan
  SOURCES ${SCAN_SOURCES}
  PUBLIC_DEPS metrobot_handeye metrobot_core
  PRIVATE_DEPS fmt::fmt Open3D::Open3D)
