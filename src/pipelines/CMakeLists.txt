# Measurement pipelines as stages: each stage takes a struct and returns one
# (world set-up, on-robot hand-eye, campaign, reconstruction, evaluation), with
# no CLI flags, no YAML and no HTML. The jobs read the user's files into these
# structs, call the stages and write the outputs; Python can call them too.
file(GLOB PIPELINES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(pipelines
  SOURCES ${PIPELINES_SOURCES}
  PUBLIC_DEPS metrobot_calibration metrobot_planning metrobot_execution metrobot_devices metrobot_acoustics metrobot_signal metrobot_handeye metrobot_scan
              metrobot_robot metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt spdlog::spdlog)
