# The robot module's own tests: they link metrobot::robot only.
metrobot_test(test_robot MODULE metrobot::robot LABEL unit SOURCES test_kinematics.cpp test_gravity.cpp)
