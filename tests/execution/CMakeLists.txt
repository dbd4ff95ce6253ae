# The execution module's own tests: they link metrobot::execution only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_execution MODULE metrobot::execution LABEL unit SOURCES ${TEST_SOURCES})
