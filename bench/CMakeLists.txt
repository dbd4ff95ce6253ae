find_package(benchmark REQUIRED)
add_executable(bench_calibration bench_calibration.cpp)
target_link_libraries(bench_calibration PRIVATE metrobot::metrobot benchmark::benchmark)
target_compile_definitions(bench_calibration PRIVATE METROBOT_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
set_target_properties(bench_calibration PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

add_executable(bench_planning bench_planning.cpp)
target_link_libraries(bench_planning PRIVATE metrobot::metrobot)
target_compile_definitions(bench_planning PRIVATE METROBOT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(bench_planning PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

add_executable(bench_bem bench_bem.cpp)
target_link_libraries(bench_bem PRIVATE metrobot::acoustics nlohmann_json::nlohmann_json Threads::Threads)
set_target_properties(bench_bem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

add_executable(bench_scan_icp bench_scan_icp.cpp)
target_link_libraries(bench_scan_icp PRIVATE metrobot::metrobot)
set_target_properties(bench_scan_icp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

add_executable(handeye_design handeye_design.cpp)
target_link_libraries(handeye_design PRIVATE metrobot::handeye)
set_target_properties(handeye_design PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

add_executable(bem_scale bem_scale.cpp)
target_link_libraries(bem_scale PRIVATE metrobot::acoustics Threads::Threads)
set_target_properties(bem_scale PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
add_executable(bem_radiate bem_radiate.cpp)
target_link_libraries(bem_radiate PRIVATE metrobot::acoustics Threads::Threads)
set_target_properties(bem_radiate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
