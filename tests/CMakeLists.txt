find_package(GTest REQUIRED)
include(GoogleTest)

# metrobot_test(NAME MODULE target LABEL unit|e2e [SLOW Suite.Case ...] SOURCES a.cpp ...)
#
# One test executable per folder. It links only MODULE (the module under
# test, or metrobot::jobs / metrobot_cli for tests/jobs and tests/cli), so a
# test that reaches into another module's code fails to link: the layering of
# DESIGN.md is checked by the linker. LABEL: `unit` for a module's own tests
# (`ctest -L unit`: about two minutes on two cores), `e2e` for tests that run the
# CLI or whole jobs. SLOW names the few module tests that take more than ~10 s:
# they are labelled `slow` instead of `unit`. tests/support holds the shared
# helpers (cli_runner.hpp: the one way a test runs the metrobot binary).
function(metrobot_test name)
  cmake_parse_arguments(T "" "MODULE;LABEL" "SOURCES;SLOW" ${ARGN})
  if(NOT T_MODULE OR NOT T_LABEL OR NOT T_SOURCES)
    message(FATAL_ERROR "metrobot_test(${name}): MODULE, LABEL and SOURCES are required")
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_MODULE} GTest::gtest GTest::gtest_main fmt::fmt nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE METROBOT_DATA_DIR="${CMAKE_SOURCE_DIR}/data"
    METROBOT_BINARY="$<TARGET_FILE:metrobot>" METROBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(T_LABEL STREQUAL "e2e")
    add_dependencies(${name} metrobot)
  endif()
  # CTest runs two tests at once on two cores; OpenMP's default spin-wait
  # (Open3D) then burns the other test's core: passive waiting halves the
  # wall time of concurrent scan tests (15.2 s -> 7.1 s for two seeds).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 600 ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
  # Labels, set in CTest once the discovered tests are defined (${name}_TESTS;
  # CTest adds labels, so the SLOW tests must not get LABEL as well).
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE ${script} "set(slow ${T_SLOW})\n"
    "foreach(t \${slow})\n  list(FIND ${name}_TESTS \"\${t}\" i)\n"
    "  if(i EQUAL -1)\n    message(WARNING \"${name}: no test \${t} (SLOW list in tests/)\")\n  endif()\nendforeach()\n"
    "foreach(t \${${name}_TESTS})\n  list(FIND slow \"\${t}\" i)\n"
    "  if(i EQUAL -1)\n    set_tests_properties(\"\${t}\" PROPERTIES LABELS ${T_LABEL})\n"
    "  else()\n    set_tests_properties(\"\${t}\" PROPERTIES LABELS slow)\n  endif()\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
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
add_subdirectory(pipelines)
add_subdirectory(jobs)

# The exported CMake package works from an install tree: all of it, and the
# calibration components alone with Open3D and OMPL unfindable (OpenSSL is core's).
add_test(NAME Package.ConsumerBuildsAgainstInstalledTree
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/package/check_install.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} all)
add_test(NAME Package.CalibrationComponentsNeedNeitherOpen3DNorOmpl
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/package/check_install.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} components)
set_tests_properties(Package.ConsumerBuildsAgainstInstalledTree Package.CalibrationComponentsNeedNeitherOpen3DNorOmpl
                     PROPERTIES TIMEOUT 600 LABELS e2e)

# URDFs against the manufacturers' DH tables, collision-shape clearances and
# the marker body, checked by an independent Python implementation.
add_test(NAME Data.UrdfMatchesDhAndMarkerBodyIsSound
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/data/check_urdf_dh.py ${CMAKE_SOURCE_DIR})
set_tests_properties(Data.UrdfMatchesDhAndMarkerBodyIsSound PROPERTIES LABELS unit)

# Identification on data made by an independent generator (Python, its own
# forward kinematics and error model): validation error against its truth.
add_test(NAME Calibration.IndependentGeneratorRoundTrip
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/calibration/independent_generator.sh ${CMAKE_SOURCE_DIR}
                 $<TARGET_FILE:metrobot>)
set_tests_properties(Calibration.IndependentGeneratorRoundTrip PROPERTIES LABELS e2e)

# The report checker (headless Chromium) fails on what it claims to catch.
add_test(NAME Report.CheckerCatchesBrokenPages
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/report/test_check_report.py)
set_tests_properties(Report.CheckerCatchesBrokenPages PROPERTIES TIMEOUT 300 LABELS e2e)

# docs/CONFIG.md names every key the configuration readers accept.
add_test(NAME Docs.EveryConfigKeyIsDocumented
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/docs/check_config_doc.py ${CMAKE_SOURCE_DIR})
set_tests_properties(Docs.EveryConfigKeyIsDocumented PROPERTIES LABELS unit)
add_test(NAME Style.ClangFormat
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/style/check_format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(Style.ClangFormat PROPERTIES LABELS unit)
