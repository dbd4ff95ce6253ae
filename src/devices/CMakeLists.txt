# Measurement devices: the loopback measurement-service client (protocol in
# docs/PROTOCOL.md); simulated sensors of later issues.
file(GLOB DEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(devices
  SOURCES ${DEVICES_SOURCES}
  PUBLIC_DEPS metrobot_execution metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS OpenSSL::Crypto fmt::fmt spdlog::spdlog Threads::Threads)
