cmake_minimum_required(VERSION 3.22)
project(metrobot VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(METROBOT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(METROBOT_BUILD_BENCH "Build the benchmarks" ON)
option(METROBOT_BUILD_PYTHON "Build the metrobot Python module (pybind11)" ON)

# ccache (when installed) lets several build trees share compiled objects.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# The CLI lands at build/metrobot (documented path).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/metrobotPackage.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(urdfdom REQUIRED)
find_package(fcl REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(ompl REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Open3D REQUIRED)
# Frequency sweeps over processes (metrobot/core/mpi.hpp): Debian's Open MPI.
find_package(MPI REQUIRED COMPONENTS CXX)
find_path(TINYXML_INCLUDE_DIR tinyxml.h REQUIRED)
find_library(TINYXML_LIBRARY tinyxml REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)

# Data shipped with the project (robots, tools). The CLI finds it relative to
# the executable at build time and under share/metrobot once installed.
set(METROBOT_SOURCE_DATA_DIR ${CMAKE_SOURCE_DIR}/data)

# metrobot_add_module(name SOURCES ... DEPS ...)
function(metrobot_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(metrobot_${name} ${M_SOURCES})
  add_library(metrobot::${name} ALIAS metrobot_${name})
  target_include_directories(metrobot_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(metrobot_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  set_target_properties(metrobot_${name} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS metrobot_${name} EXPORT metrobot_${name}Targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  metrobot_register_module(${name})
endfunction()

add_subdirectory(src/core)
add_subdirectory(src/robot)
add_subdirectory(src/calibration)
add_subdirectory(src/planning)
add_subdirectory(src/execution)
add_subdirectory(src/devices)
add_subdirectory(src/acoustics)
add_subdirectory(src/signal)
add_subdirectory(src/handeye)
add_subdirectory(src/scan)
add_subdirectory(src/report)
add_subdirectory(src/pipelines)
add_subdirectory(src/jobs)

# Umbrella target: find_package(metrobot) -> metrobot::metrobot
add_library(metrobot_all INTERFACE)
add_library(metrobot::metrobot ALIAS metrobot_all)
set_target_properties(metrobot_all PROPERTIES EXPORT_NAME metrobot)
target_link_libraries(metrobot_all INTERFACE metrobot_core metrobot_robot metrobot_calibration metrobot_planning metrobot_execution metrobot_devices metrobot_acoustics metrobot_signal metrobot_handeye metrobot_scan metrobot_report metrobot_pipelines metrobot_jobs)
install(TARGETS metrobot_all EXPORT metrobotTargets)

add_subdirectory(apps/metrobot)

install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/metrobot)
# metrobotConfig.cmake with one component per module (cmake/metrobotPackage.cmake).
metrobot_install_package()

if(METROBOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(METROBOT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(METROBOT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
