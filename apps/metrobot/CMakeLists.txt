# The command line: one cmd_<verb>.cpp per top-level verb (commands.hpp). The
# verbs are a library so that tests can walk the whole command tree
# (tests/cli/test_cli_help.cpp); main.cpp only parses and dispatches.
file(GLOB METROBOT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_library(metrobot_cli STATIC cli.cpp ${METROBOT_CLI_SOURCES})
target_include_directories(metrobot_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(metrobot_cli PUBLIC metrobot::jobs CLI11::CLI11 PRIVATE spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
add_executable(metrobot main.cpp)
target_link_libraries(metrobot PRIVATE metrobot_cli metrobot::core CLI11::CLI11 spdlog::spdlog fmt::fmt)
install(TARGETS metrobot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
