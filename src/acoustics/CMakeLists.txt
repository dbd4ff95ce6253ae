# Acoustics: measurement meshes, analytic sound fields, simulated microphone,
# measurement files. Depends on core only (DESIGN.md).
file(GLOB ACOUSTICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(acoustics
  SOURCES ${ACOUSTICS_SOURCES}
  PUBLIC_DEPS metrobot_core
  PRIVATE_DEPS fmt::fmt)
