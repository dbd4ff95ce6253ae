#pragma once
// Helpers shared by the execution, devices and CLI tests: the shipped Panda,
// temp dirs, small campaign YAMLs; running the CLI (cli_runner.hpp).
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace testutil {
namespace fs = std::filesystem;

/// The shipped Panda's chain to its flange, and a start configuration.
inline metrobot::KinematicChain panda() {
  static metrobot::RobotModel m =
      metrobot::RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf");
  return m.chain("panda_link8");
}
inline Eigen::VectorXd home() {
  Eigen::VectorXd q(7);
  q << 0, 0, 0, -1.5, 0, 1.5, 0.785;
  return q;
}

inline std::string temp_dir(const std::string& tag) {
  std::string tmpl = (fs::temp_directory_path() / ("metrobot-" + tag + "-XXXXXX")).string();
  char* p = ::mkdtemp(tmpl.data());
  if (!p) std::abort();
  return tmpl;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void spit(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

using testsupport::CliResult;
using testsupport::run_cli;
using testsupport::spawn_cli;
using testsupport::wait_status;

/// sha256sum of a file through the coreutils tool (independent of the code under test).
inline std::string sha256sum(const std::string& path) {
  std::string cmd = "sha256sum '" + path + "'";
  FILE* p = ::popen(cmd.c_str(), "r");
  char buf[128] = {0};
  std::string out;
  if (p && std::fgets(buf, sizeof buf, p)) out = buf;
  if (p) ::pclose(p);
  return out.substr(0, 64);
}

/// A small campaign YAML: n Panda joint targets (plus optional unreachable
/// ones), fast simulation.
inline std::string campaign_yaml(int n, double time_scale, const std::string& extra_driver = "",
                                 const std::string& extra_device = "", int n_unreachable = 0) {
  std::ostringstream y;
  y << "campaign: {id: test-campaign}\n"
       "robot: {urdf: panda, tool_link: panda_link8}\n"
       "trajectory:\n  type: joints\n  waypoints:\n";
  for (int i = 0; i < n; ++i) {
    const double t = n > 1 ? double(i) / (n - 1) : 0.0;
    y << "    - [" << (-1.0 + 2.0 * t) << ", " << (i % 2 ? 0.3 : -0.2) << ", 0.1, " << (-2.0 + 0.4 * t)
      << ", 0.2, 1.7, 0.785]\n";
    if (i == n / 2)
      for (int k = 0; k < n_unreachable; ++k) y << "    - [0.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0]\n";  // q4 > limit
  }
  y << "execution: {velocity_scaling: 0.5, acceleration_scaling: 0.5, move_retries: 3, measure_retries: 3}\n";
  y << "driver: {type: simulated, time_scale: " << time_scale << ", seed: 3" << extra_driver << "}\n";
  y << "device: {type: simulated, settle_time_s: 0.2, measure_time_s: 0.5, seed: 4" << extra_device << "}\n";
  return y.str();
}

}  // namespace testutil
