metrobot_add_module(calibration
  SOURCES model.cpp measurements.cpp identification.cpp sampling.cpp selection.cpp simulation.cpp compliance.cpp compliance_check.cpp integration.cpp cell_survey.cpp
  PUBLIC_DEPS metrobot_robot metrobot_core
  PRIVATE_DEPS metrobot_handeye Ceres::ceres ${TINYXML_LIBRARY} fmt::fmt spdlog::spdlog)
target_include_directories(metrobot_calibration PRIVATE ${TINYXML_INCLUDE_DIR})
