metrobot_test(test_calibration test_model.cpp)
