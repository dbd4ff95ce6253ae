# The devices module's own tests: they link metrobot::devices only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_devices MODULE metrobot::devices LABEL unit SOURCES ${TEST_SOURCES})
