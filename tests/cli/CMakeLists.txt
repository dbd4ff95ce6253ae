# The command line as a user runs it (tests/support/cli_runner.hpp), and the
# command tree itself (metrobot_cli: every subcommand's help, the dispatcher).
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_main_job.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_usability.cpp ${CMAKE_CURRENT_SOURCE_DIR}/test_characterize_cli.cpp)
metrobot_test(test_cli MODULE metrobot_cli LABEL e2e SOURCES ${TEST_SOURCES})
# The main job end to end (README figures, Chromium render, UR10e example).
metrobot_test(test_main_job MODULE metrobot::jobs LABEL e2e SOURCES test_main_job.cpp test_cli_usability.cpp)
# The whole-system chain end to end (issue 12): its own executable, the example run labelled slow.
metrobot_test(test_characterize MODULE metrobot_cli LABEL e2e SOURCES test_characterize_cli.cpp
  SLOW CharacterizeCli.ShippedCabinetMeetsTheIssuesBoundsAndItsModelPredicts)
# The UR driver's campaign runs against the fake controller (tests/devices builds it).
add_dependencies(test_cli fake_ur_controller)
target_compile_definitions(test_cli PRIVATE FAKE_UR_CONTROLLER="$<TARGET_FILE:fake_ur_controller>")
# calibrate measure against the fake NatNet server (tests/devices builds it).
add_dependencies(test_cli fake_natnet_server)
target_compile_definitions(test_cli PRIVATE FAKE_NATNET_SERVER="$<TARGET_FILE:fake_natnet_server>")
