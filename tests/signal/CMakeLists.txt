# The signal module's own tests: they link metrobot::signal only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_signal MODULE metrobot::signal LABEL unit SOURCES ${TEST_SOURCES})
# The WAV round-trip test writes files with libsndfile itself.
find_path(TEST_SNDFILE_INCLUDE_DIR sndfile.h REQUIRED)
find_library(TEST_SNDFILE_LIBRARY sndfile REQUIRED)
target_include_directories(test_signal PRIVATE ${TEST_SNDFILE_INCLUDE_DIR})
target_link_libraries(test_signal PRIVATE ${TEST_SNDFILE_LIBRARY})
