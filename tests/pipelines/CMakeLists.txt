# The pipelines module's own tests: they link metrobot::pipelines only.
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
metrobot_test(test_pipelines MODULE metrobot::pipelines LABEL unit SOURCES ${TEST_SOURCES}
  SLOW TurntableScan.ThreeAnglesGiveAClosedSurfaceWithinAMillimetreAndOneAngleSeesLess
       TurntableRunner.TheArmScansTheCabinetOnThePostWithinAMillimetre
       CoverageStage.TurntableSetupsCoverMoreAndEveryAssignmentHoldsIndependently
       CharacterizeAcoustics.TrueGeometryPuProbeMeetsTheBounds
       CharacterizeAcoustics.PerturbedBelievedMeshPressureProbe
       CharacterizeAcoustics.CombinedLayerRemovesTheSingleLayersInteriorResonance
       CharacterizeAcoustics.BandHoldsAsOftenAsItSaysOverTwentySeeds)
