# Every MeasurementDevice and RobotDriver implementation and their registry
# (registry.hpp): the simulated driver and file device, the simulated
# microphone (acoustics) and depth camera (scan), the loopback
# measurement-service client (protocol in docs/PROTOCOL.md), the Universal
# Robots driver, and the sound card (PortAudio; ALSA's and JACK's own
# libraries only to route their console messages into the log).
find_path(PORTAUDIO_INCLUDE_DIR portaudio.h REQUIRED)
find_library(PORTAUDIO_LIBRARY portaudio REQUIRED)
find_library(JACK_LIBRARY jack REQUIRED)
find_library(ASOUND_LIBRARY asound REQUIRED)
file(GLOB DEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(devices
  SOURCES ${DEVICES_SOURCES}
  PUBLIC_DEPS metrobot_execution metrobot_scan metrobot_acoustics metrobot_signal metrobot_robot metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt spdlog::spdlog Threads::Threads ${PORTAUDIO_LIBRARY} ${JACK_LIBRARY} ${ASOUND_LIBRARY})
target_include_directories(metrobot_devices PRIVATE ${PORTAUDIO_INCLUDE_DIR})
