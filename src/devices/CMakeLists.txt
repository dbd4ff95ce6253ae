# Every MeasurementDevice and RobotDriver implementation and their registry
# (registry.hpp): the simulated driver and file device, the simulated
# microphone (acoustics) and depth camera (scan), the loopback
# measurement-service client (protocol in docs/PROTOCOL.md).
file(GLOB DEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(devices
  SOURCES ${DEVICES_SOURCES}
  PUBLIC_DEPS metrobot_execution metrobot_scan metrobot_acoustics metrobot_robot metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt spdlog::spdlog Threads::Threads)
