metrobot_test(test_cli test_calibrate_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_cli metrobot)
# The main job end to end (README figures, Chromium render, UR10e example).
metrobot_test(test_main_job test_main_job.cpp test_cli_usability.cpp)
target_link_libraries(test_main_job PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_main_job metrobot)
