# The devices module's own tests: they link metrobot::devices only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_devices MODULE metrobot::devices LABEL unit SOURCES ${TEST_SOURCES})

# The fake UR controller (tests/support/fake_ur_controller.cpp) the UR driver's tests run against.
add_executable(fake_ur_controller ${CMAKE_SOURCE_DIR}/tests/support/fake_ur_controller.cpp)
target_link_libraries(fake_ur_controller PRIVATE Threads::Threads)
set_target_properties(fake_ur_controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_devices fake_ur_controller)
target_compile_definitions(test_devices PRIVATE FAKE_UR_CONTROLLER="$<TARGET_FILE:fake_ur_controller>")

# The fake NatNet server (tests/support/fake_natnet_server.cpp) the NatNet client's tests run against.
add_executable(fake_natnet_server ${CMAKE_SOURCE_DIR}/tests/support/fake_natnet_server.cpp)
target_link_libraries(fake_natnet_server PRIVATE Eigen3::Eigen)
set_target_properties(fake_natnet_server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_devices fake_natnet_server)
target_compile_definitions(test_devices PRIVATE FAKE_NATNET_SERVER="$<TARGET_FILE:fake_natnet_server>")
