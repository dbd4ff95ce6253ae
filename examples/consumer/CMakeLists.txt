# Builds against an installed metrobot with only the modules it uses:
# find_package(metrobot COMPONENTS core robot calibration) loads those
# modules and looks for their dependencies only (neither Open3D nor OMPL).
# -DMETROBOT_COMPONENTS= (empty) loads every module and links metrobot::metrobot.
cmake_minimum_required(VERSION 3.22)
project(metrobot_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
set(METROBOT_COMPONENTS "core;robot;calibration" CACHE STRING "metrobot components to load (empty: all)")
add_executable(consumer main.cpp)
if(METROBOT_COMPONENTS)
  find_package(metrobot REQUIRED COMPONENTS ${METROBOT_COMPONENTS})
  target_link_libraries(consumer PRIVATE metrobot::calibration)
else()
  find_package(metrobot REQUIRED)
  target_link_libraries(consumer PRIVATE metrobot::metrobot)
endif()
