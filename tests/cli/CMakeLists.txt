metrobot_test(test_cli test_calibrate_cli.cpp)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(test_cli metrobot)
