find_package(GTest REQUIRED)
include(GoogleTest)
function(metrobot_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE metrobot::metrobot GTest::gtest GTest::gtest_main fmt::fmt)
  target_compile_definitions(${name} PRIVATE METROBOT_DATA_DIR="${CMAKE_SOURCE_DIR}/data"
    METROBOT_BINARY="$<TARGET_FILE:metrobot>" METROBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # CTest runs two tests at once on two cores; OpenMP's default spin-wait
  # (Open3D) then burns the other test's core: passive waiting halves the
  # wall time of concurrent scan tests (15.2 s -> 7.1 s for two seeds).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endfunction()
add_subdirectory(core)
add_subdirectory(robot)
add_subdirectory(calibration)
add_subdirectory(cli)
add_subdirectory(planning)
add_subdirectory(execution)
add_subdirectory(devices)
add_subdirectory(acoustics)
add_subdirectory(signal)
add_subdirectory(handeye)
add_subdirectory(scan)
add_subdirectory(jobs)

# The exported CMake package works from an install tree.
add_test(NAME Package.ConsumerBuildsAgainstInstalledTree
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/package/check_install.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(Package.ConsumerBuildsAgainstInstalledTree PROPERTIES TIMEOUT 600)

# URDFs against the manufacturers' DH tables, collision-shape clearances and
# the marker body, checked by an independent Python implementation.
add_test(NAME Data.UrdfMatchesDhAndMarkerBodyIsSound
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/data/check_urdf_dh.py ${CMAKE_SOURCE_DIR})

# Identification on data made by an independent generator (Python, its own
# forward kinematics and error model): validation error against its truth.
add_test(NAME Calibration.IndependentGeneratorRoundTrip
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/calibration/independent_generator.sh ${CMAKE_SOURCE_DIR}
                 $<TARGET_FILE:metrobot>)

# The report checker (headless Chromium) fails on what it claims to catch.
add_test(NAME Report.CheckerCatchesBrokenPages
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/report/test_check_report.py)
set_tests_properties(Report.CheckerCatchesBrokenPages PROPERTIES TIMEOUT 300)

# docs/CONFIG.md names every key the configuration readers accept.
add_test(NAME Docs.EveryConfigKeyIsDocumented
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/docs/check_config_doc.py ${CMAKE_SOURCE_DIR})
