# Jobs that chain several modules: acoustic campaigns on the runner, reports.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_jobs ${TEST_SOURCES})
target_link_libraries(test_jobs PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_jobs metrobot)
