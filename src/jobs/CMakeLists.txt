# Command implementations: read the user's files, call the library, write
# results and reports. The CLI only maps flags onto these job structs.
file(GLOB JOBS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(jobs
  SOURCES ${JOBS_SOURCES}
  PUBLIC_DEPS metrobot_pipelines metrobot_calibration metrobot_planning metrobot_execution metrobot_devices metrobot_acoustics metrobot_signal metrobot_handeye metrobot_scan metrobot_report
              metrobot_robot metrobot_core nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp fmt::fmt spdlog::spdlog)
target_compile_definitions(metrobot_jobs PRIVATE METROBOT_SOURCE_DATA_DIR="${METROBOT_SOURCE_DATA_DIR}"
  METROBOT_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/metrobot")
