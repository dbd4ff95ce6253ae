# The handeye module's own tests: they link metrobot::handeye only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_handeye MODULE metrobot::handeye LABEL unit SOURCES ${TEST_SOURCES})

# Same 100 trials through Debian's OpenCV (python3-opencv): our refined median
# error must be below cv2.calibrateHandEye(CALIB_HAND_EYE_PARK)'s.
add_test(NAME HandEye.BelowOpenCvParkMedian
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_opencv_park.py $<TARGET_FILE:metrobot>)
set_tests_properties(HandEye.BelowOpenCvParkMedian PROPERTIES TIMEOUT 300 LABELS e2e)
