# The planning module's own tests: they link metrobot::planning only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_planning MODULE metrobot::planning LABEL unit SOURCES ${TEST_SOURCES}
  SLOW TrajectoryPlan.SphereCampaignInTableAndWallCellHasPathOrReasonForEveryWaypoint)
