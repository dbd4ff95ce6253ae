# Jobs that chain several modules (campaign plans, acoustic campaigns on the
# runner, scan campaigns and reconstructions, config and reader mutations).
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_jobs MODULE metrobot::jobs LABEL e2e SOURCES ${TEST_SOURCES})
