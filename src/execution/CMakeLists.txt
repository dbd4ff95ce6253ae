# Campaign execution: RobotDriver / MeasurementDevice interfaces, durable
# journal, campaign runner. The implementations live in src/devices.
file(GLOB EXECUTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(execution
  SOURCES ${EXECUTION_SOURCES}
  PUBLIC_DEPS metrobot_robot metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt spdlog::spdlog Threads::Threads)
