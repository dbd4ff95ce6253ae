metrobot_add_module(robot
  SOURCES robot_model.cpp kinematics.cpp gravity.cpp ik.cpp self_collision.cpp
  PUBLIC_DEPS metrobot_core
  PRIVATE_DEPS urdfdom::urdfdom_model ${TINYXML_LIBRARY} fcl fmt::fmt spdlog::spdlog)
target_include_directories(metrobot_robot PRIVATE ${TINYXML_INCLUDE_DIR})
