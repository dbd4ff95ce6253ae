file(GLOB METROBOT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(metrobot ${METROBOT_CLI_SOURCES})
target_link_libraries(metrobot PRIVATE metrobot::metrobot CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(metrobot PRIVATE METROBOT_SOURCE_DATA_DIR="${METROBOT_SOURCE_DATA_DIR}"
  METROBOT_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/metrobot")
install(TARGETS metrobot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
