file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(TEST_SOURCES)
  metrobot_test(test_execution ${TEST_SOURCES})
endif()
