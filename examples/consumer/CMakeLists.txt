# Builds against an installed metrobot: find_package(metrobot), metrobot::metrobot.
cmake_minimum_required(VERSION 3.22)
project(metrobot_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(metrobot REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE metrobot::metrobot)
