// Minimal program using the installed metrobot package: loads a URDF and
// prints the size of its minimal calibration model.
#include <cstdio>

#include "metrobot/calibration/model.hpp"
#include "metrobot/core/yaml_util.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: consumer URDF TOOL_LINK MARKERS_YAML\n");
    return 2;
  }
  auto robot = metrobot::RobotModel::from_urdf_file(argv[1]);
  auto markers = metrobot::read_point_list_yaml(argv[3], "markers");
  auto model =
      metrobot::calib::CalibrationModel::build(robot.chain(argv[2]), markers, metrobot::calib::MeasurementKind::Points);
  std::printf("%d\n", model.n_free());
  return 0;
}
