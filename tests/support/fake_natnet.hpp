#pragma once
// The fake NatNet server (fake_natnet_server.cpp) as a child process of a
// test, on ephemeral loopback ports, with a scene the test writes; stopped
// with SIGTERM (SIGKILL if it does not exit) and its folder removed when the
// object goes. FAKE_NATNET_SERVER is the program's path (tests' CMake).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "fake_peer.hpp"
#include "test_util.hpp"

namespace testutil {

/// The scene the fake streams: what the tests compare the client's frames with.
struct NatNetSceneBody {
  int id;
  std::string name;
  Eigen::Vector3d position;
  Eigen::Quaterniond orientation;
  std::vector<Eigen::Vector3d> markers;  ///< offsets in the body frame, m
  Eigen::Vector3d marker(size_t i) const { return position + orientation * markers[i]; }
};
struct NatNetScene {
  std::vector<NatNetSceneBody> bodies;
  std::vector<std::pair<int, Eigen::Vector3d>> loose;  ///< point-cloud id, position

  /// The fake's CSV (fake_natnet_server.cpp): 17 significant digits.
  std::string csv() const {
    std::string s = "# a test scene\nkind,id,name,x,y,z,qx,qy,qz,qw\n";
    char line[512];
    for (const auto& b : bodies) {
      const auto& p = b.position;
      const auto& q = b.orientation;
      std::snprintf(line, sizeof line, "body,%d,%s,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", b.id, b.name.c_str(),
                    p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
      s += line;
      for (size_t i = 0; i < b.markers.size(); ++i) {
        std::snprintf(line, sizeof line, "marker,%d,%s_m%zu,%.17g,%.17g,%.17g\n", b.id, b.name.c_str(), i + 1,
                      b.markers[i].x(), b.markers[i].y(), b.markers[i].z());
        s += line;
      }
    }
    for (const auto& [id, p] : loose) {
      std::snprintf(line, sizeof line, "loose,%d,,%.17g,%.17g,%.17g\n", id, p.x(), p.y(), p.z());
      s += line;
    }
    return s;
  }
};

class FakeNatNet {
 public:
  FakeNatNet(const NatNetScene& scene, std::vector<std::string> extra) : dir_(temp_dir("fake-natnet")) {
    spit(dir_ + "/scene.csv", scene.csv());
    std::vector<std::string> argv = {FAKE_NATNET_SERVER, "--ports-file",     dir_ + "/ports.json", "--log", log(),
                                     "--scene",          dir_ + "/scene.csv"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    pid_ = start_fake_peer(argv, dir_ + "/ports.json", dir_, "the fake NatNet server");
    ports_ = nlohmann::json::parse(slurp(dir_ + "/ports.json"));
  }
  FakeNatNet(const FakeNatNet&) = delete;
  FakeNatNet& operator=(const FakeNatNet&) = delete;
  ~FakeNatNet() {
    if (pid_ > 0) terminate();
    std::filesystem::remove_all(dir_);
  }
  /// Sends SIGTERM and waits (SIGKILL after 3 s): the wait status.
  int terminate() {
    int status = -1;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 300; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  int command_port() const { return ports_["command"].get<int>(); }
  int data_port() const { return ports_["data"].get<int>(); }
  std::string log() const { return dir_ + "/events.jsonl"; }
  /// The logged events of one kind ("connect", "modeldef", "keepalive", "exit").
  std::vector<nlohmann::json> events(const std::string& kind) const {
    std::vector<nlohmann::json> out;
    for (const auto& line : lines_of(slurp(log()))) {
      auto j = nlohmann::json::parse(line);
      if (j.value("event", "") == kind) out.push_back(j);
    }
    return out;
  }

 private:
  std::string dir_;
  pid_t pid_ = -1;
  nlohmann::json ports_;
};

}  // namespace testutil
