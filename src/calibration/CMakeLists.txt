metrobot_add_module(calibration
  SOURCES model.cpp measurements.cpp identification.cpp
  PUBLIC_DEPS metrobot_robot metrobot_core
  PRIVATE_DEPS Ceres::ceres fmt::fmt spdlog::spdlog)
