# The scan module's own tests: they link metrobot::scan only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_scan MODULE metrobot::scan LABEL unit SOURCES ${TEST_SOURCES}
  SLOW Registration.PoseGraphPriorsKeepAbsolutePosition)
