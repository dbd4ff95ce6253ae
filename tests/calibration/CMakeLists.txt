# The calibration module's own tests: they link metrobot::calibration only.
metrobot_test(test_calibration MODULE metrobot::calibration LABEL unit SOURCES test_model.cpp test_identification.cpp test_cell_survey.cpp test_compliance.cpp)
