metrobot_test(test_robot test_kinematics.cpp)
