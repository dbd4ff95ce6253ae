# Campaign execution: RobotDriver / MeasurementDevice interfaces, simulated
# driver and file device, durable journal, campaign runner.
file(GLOB EXECUTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(execution
  SOURCES ${EXECUTION_SOURCES}
  PUBLIC_DEPS metrobot_robot metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS OpenSSL::Crypto fmt::fmt spdlog::spdlog Threads::Threads)
