# Hand-eye calibration: closed-form solvers and a Ceres refinement.
file(GLOB HANDEYE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(handeye
  SOURCES ${HANDEYE_SOURCES}
  PUBLIC_DEPS metrobot_core
  PRIVATE_DEPS fmt::fmt Ceres::ceres)
