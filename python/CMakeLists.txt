# The `metrobot` Python module (issue 16): pybind11 bindings over the C++
# libraries, NumPy arrays in and out. Built into build/python/metrobot/ (put
# build/python on PYTHONPATH, as the tests do); scripts/setup.sh installs
# it into Debian's /usr/bin/python3.
#
# pybind11's classic finder would take the first python3 on PATH, which on
# this machine is not Debian's (numpy lives in Debian's): use Debian's.
set(METROBOT_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
set(PYTHON_EXECUTABLE ${METROBOT_PYTHON} CACHE FILEPATH "" FORCE)
find_package(pybind11 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation (it re-optimises the static libraries at every link).
pybind11_add_module(metrobot_python MODULE NO_EXTRAS src/module.cpp src/poses.cpp src/robot.cpp src/calibration.cpp src/handeye.cpp)
# BUILD_WITH_INSTALL_RPATH: its libraries are the system's, and the installed file is then the built one, byte for byte.
set_target_properties(metrobot_python PROPERTIES OUTPUT_NAME _metrobot BUILD_WITH_INSTALL_RPATH TRUE
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/metrobot)
target_link_libraries(metrobot_python PRIVATE metrobot::robot metrobot::calibration metrobot::handeye metrobot::jobs)

# The pure-Python part and the type stubs next to the extension.
set(METROBOT_PY_FILES __init__.py _metrobot.pyi calibration.pyi handeye.pyi py.typed)
foreach(f ${METROBOT_PY_FILES})
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/metrobot/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/metrobot/${f} ${CMAKE_BINARY_DIR}/python/metrobot/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/metrobot/${f})
  list(APPEND METROBOT_PY_OUTPUTS ${CMAKE_BINARY_DIR}/python/metrobot/${f})
endforeach()
add_custom_target(metrobot_python_files ALL DEPENDS ${METROBOT_PY_OUTPUTS})
add_dependencies(metrobot_python metrobot_python_files)

if(METROBOT_BUILD_TESTS)
  # One CTest entry per test file; pytest from Debian (python3-pytest).
  file(GLOB METROBOT_PY_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${METROBOT_PY_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME Python.${name}
      COMMAND ${METROBOT_PYTHON} -m pytest -q -p no:cacheprovider ${t})
    set_tests_properties(Python.${name} PROPERTIES LABELS python
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;METROBOT_DATA_DIR=${CMAKE_SOURCE_DIR}/data;OMP_WAIT_POLICY=PASSIVE;MPLBACKEND=Agg")
  endforeach()
  # The stubs are the built module's signatures (python/make_stubs.py --check).
  add_test(NAME Python.StubsMatchTheModule
    COMMAND ${METROBOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_stubs.py --check ${CMAKE_CURRENT_SOURCE_DIR}/metrobot)
  set_tests_properties(Python.StubsMatchTheModule PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  # After scripts/setup.sh: Debian's python3 imports this build's package.
  add_test(NAME Python.InstalledPackageIsThisBuild
    COMMAND ${METROBOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_installed.py ${CMAKE_BINARY_DIR}/python/metrobot)
  set_tests_properties(Python.InstalledPackageIsThisBuild PROPERTIES LABELS "python;e2e")
endif()

# `cmake --install build --component python` (scripts/setup.sh) puts the
# package into that Python's site-packages (Debian: /usr/local/lib/python3.X/
# dist-packages), so that `import metrobot` works with /usr/bin/python3.
execute_process(COMMAND ${METROBOT_PYTHON} -c "import site; print(site.getsitepackages()[0])"
                OUTPUT_VARIABLE METROBOT_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
set(METROBOT_PYTHON_SITE ${METROBOT_PYTHON_SITE} CACHE PATH "Where `cmake --install --component python` puts the package")
install(TARGETS metrobot_python LIBRARY DESTINATION ${METROBOT_PYTHON_SITE}/metrobot COMPONENT python EXCLUDE_FROM_ALL)
install(DIRECTORY metrobot/ DESTINATION ${METROBOT_PYTHON_SITE}/metrobot COMPONENT python EXCLUDE_FROM_ALL)
