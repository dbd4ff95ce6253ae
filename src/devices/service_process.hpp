#pragma once
// Private to the devices module: a measurement-service device program that
// metrobot starts and stops (device.launch_command).
#include <sys/types.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "service_socket.hpp"

namespace metrobot::dev::detail {

class LaunchedDevice {
 public:
  /// Starts argv (own process group, stdin held open, stdout piped) and waits
  /// for `LISTENING <port>`. InputError (field device.launch_command) if it
  /// cannot be started or does not announce its port within timeout_s.
  LaunchedDevice(const std::vector<std::string>& argv, double timeout_s);
  LaunchedDevice(const LaunchedDevice&) = delete;
  LaunchedDevice& operator=(const LaunchedDevice&) = delete;
  ~LaunchedDevice();

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  /// Nonempty if the program has exited (reaps it).
  std::string exited();
  /// SIGTERM to the process group, up to 2 s grace, then SIGKILL.
  void stop();

 private:
  static std::string join(const std::vector<std::string>& argv);
  static std::string describe(int status);
  void reap_blocking();
  /// Forwards the device's later stdout to the log so the pipe never fills up.
  void drain(std::string rest);

  pid_t pid_ = -1;
  pid_t pgid_ = -1;
  int port_ = 0;
  std::string exit_text_;
  Fd out_, stdin_;
  std::atomic<bool> stop_drain_{false};
  std::thread drain_;
};

}  // namespace metrobot::dev::detail
