#pragma once
// The fake UR controller (fake_ur_controller.cpp) as a child process of a
// test, on ephemeral loopback ports; killed and its folder removed when the
// object goes. FAKE_UR_CONTROLLER is the program's path (tests' CMake).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "fake_peer.hpp"
#include "test_util.hpp"

namespace testutil {

class FakeUr {
 public:
  explicit FakeUr(std::vector<std::string> extra) : dir_(temp_dir("fake-ur")) {
    std::vector<std::string> argv = {FAKE_UR_CONTROLLER, "--ports-file",        dir_ + "/ports.json", "--log", log(),
                                     "--commands-log",   dir_ + "/commands.log"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    pid_ = start_fake_peer(argv, dir_ + "/ports.json", dir_, "the fake UR controller");
    ports_ = nlohmann::json::parse(slurp(dir_ + "/ports.json"));
  }
  FakeUr(const FakeUr&) = delete;
  FakeUr& operator=(const FakeUr&) = delete;
  ~FakeUr() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    std::filesystem::remove_all(dir_);
  }
  /// "rtde", "script" or "dashboard".
  int port(const char* which) const { return ports_[which].get<int>(); }
  std::string log() const { return dir_ + "/targets.jsonl"; }
  /// Every command the controller received, in order: "script: <first line>"
  /// (a program's `def ...():`, or `stopj(a)`) or "dashboard: <command>".
  std::vector<std::string> commands() const {
    if (!std::filesystem::exists(dir_ + "/commands.log")) return {};
    std::vector<std::string> out;
    for (const auto& line : lines_of(slurp(dir_ + "/commands.log")))
      if (!line.empty()) out.push_back(line);
    return out;
  }
  /// The joint targets the controller received (movej), with the program each came in.
  std::vector<std::pair<int, Eigen::VectorXd>> targets() const {
    std::vector<std::pair<int, Eigen::VectorXd>> out;
    for (const auto& line : lines_of(slurp(log()))) {
      const auto j = nlohmann::json::parse(line);
      Eigen::VectorXd q(6);
      for (int k = 0; k < 6; ++k) q[k] = j["q"][size_t(k)];
      out.emplace_back(j["program"].get<int>(), q);
    }
    return out;
  }

 private:
  std::string dir_;
  pid_t pid_ = -1;
  nlohmann::json ports_;
};

}  // namespace testutil
