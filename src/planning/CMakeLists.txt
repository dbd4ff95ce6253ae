# Robot cell (YAML primitives, mesh files through core/mesh_io), collision (FCL),
# IK with singularity checks, planning (OMPL), measurement trajectories.
file(GLOB PLANNING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_add_module(planning
  SOURCES ${PLANNING_SOURCES}
  PUBLIC_DEPS metrobot_robot metrobot_core
  PRIVATE_DEPS fcl ${OMPL_LIBRARIES} yaml-cpp fmt::fmt spdlog::spdlog)
target_include_directories(metrobot_planning PRIVATE ${OMPL_INCLUDE_DIRS})
