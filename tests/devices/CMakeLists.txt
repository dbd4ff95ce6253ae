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
target_link_libraries(fake_natnet_server PRIVATE metrobot::robot nlohmann_json::nlohmann_json Eigen3::Eigen)
set_target_properties(fake_natnet_server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_devices fake_natnet_server)
target_compile_definitions(test_devices PRIVATE FAKE_NATNET_SERVER="$<TARGET_FILE:fake_natnet_server>")

# The sound card against JACK's dummy back-end (tests/devices/jack): each test
# starts its own jackd and the loop client tests/support/jack_loopback.cpp.
find_library(JACK_TEST_LIBRARY jack REQUIRED)
add_executable(jack_loopback ${CMAKE_SOURCE_DIR}/tests/support/jack_loopback.cpp)
target_link_libraries(jack_loopback PRIVATE ${JACK_TEST_LIBRARY})
set_target_properties(jack_loopback PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
metrobot_test(test_sound_card_jack MODULE metrobot::devices LABEL unit
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/jack/test_sound_card_jack.cpp)
target_link_libraries(test_sound_card_jack PRIVATE ${JACK_TEST_LIBRARY})
add_dependencies(test_sound_card_jack jack_loopback)
target_compile_definitions(test_sound_card_jack PRIVATE JACK_LOOPBACK="$<TARGET_FILE:jack_loopback>")
