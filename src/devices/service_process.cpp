// The launched measurement-service device program: fork/exec in its own
// process group, the `LISTENING <port>` announcement, stdout drained to the
// log, SIGTERM then SIGKILL to the group on stop.
#include "service_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"

extern char** environ;

namespace metrobot::dev::detail {

LaunchedDevice::LaunchedDevice(const std::vector<std::string>& argv, double timeout_s) {
  const std::string shown = join(argv);
  int out_pipe[2], err_pipe[2], in_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) < 0 || ::pipe2(err_pipe, O_CLOEXEC) < 0 || ::pipe2(in_pipe, O_CLOEXEC) < 0)
    throw std::runtime_error("pipe: " + errno_text(errno));
  // Everything the child needs is prepared before fork (only async-signal-safe calls after it).
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  std::vector<std::string> env_store;
  for (char** e = environ; e != nullptr && *e != nullptr; ++e)
    if (std::strncmp(*e, "METROBOT_LAUNCHED=", 18) != 0) env_store.emplace_back(*e);
  env_store.emplace_back("METROBOT_LAUNCHED=1");
  std::vector<char*> cenv;
  for (auto& e : env_store) cenv.push_back(e.data());
  cenv.push_back(nullptr);

  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork: " + errno_text(errno));
  if (pid_ == 0) {
    ::setpgid(0, 0);  // own process group: the whole device (and its children) is stopped together
    ::dup2(in_pipe[0], STDIN_FILENO);
    ::dup2(out_pipe[1], STDOUT_FILENO);
    ::execvpe(cargv[0], cargv.data(), cenv.data());
    const int e = errno;
    (void)!::write(err_pipe[1], &e, sizeof e);
    ::_exit(127);
  }
  ::setpgid(pid_, pid_);  // also from the parent, to avoid the race with kill(-pid)
  pgid_ = pid_;
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  ::close(in_pipe[0]);
  out_.reset(out_pipe[0]);
  stdin_.reset(in_pipe[1]);  // held open; EOF tells a watching device that metrobot is gone
  Fd errfd(err_pipe[0]);
  int child_errno = 0;
  ssize_t n;
  do n = ::read(errfd.get(), &child_errno, sizeof child_errno);
  while (n < 0 && errno == EINTR);
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    reap_blocking();
    throw InputError("", 0, "device.launch_command", "could not start the device program: " + errno_text(child_errno),
                     shown);
  }
  ::fcntl(out_.get(), F_SETFL, ::fcntl(out_.get(), F_GETFL) | O_NONBLOCK);
  const auto deadline = deadline_in(timeout_s);
  std::string buffer, line, err;
  for (;;) {
    const ReadStatus st = read_line(out_.get(), buffer, line, deadline, err);
    if (st == ReadStatus::Line) {
      int port = 0;
      char extra = 0;
      if (std::sscanf(line.c_str(), "LISTENING %d %c", &port, &extra) == 1 && port > 0 && port <= 65535) {
        port_ = port;
        break;
      }
      spdlog::info("[device] {}", line);  // lines before the announcement
      continue;
    }
    const std::string why = st == ReadStatus::Timeout ? fmt::format("no 'LISTENING <port>' line within {} s", timeout_s)
                            : st == ReadStatus::Closed ? "the program closed its stdout (exited?) before printing "
                                                         "'LISTENING <port>'"
                                                       : "could not read its stdout: " + err;
    stop();
    throw InputError("", 0, "device.launch_command", "the device program did not announce its port: " + why, shown);
  }
  drain_ = std::thread([this, rest = buffer] { drain(rest); });
}

LaunchedDevice::~LaunchedDevice() {
  stop();
  stop_drain_ = true;
  if (drain_.joinable()) drain_.join();
}

std::string LaunchedDevice::exited() {
  if (pid_ <= 0) return exit_text_;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    pid_ = -1;
    exit_text_ = describe(status);
  }
  return exit_text_;
}

void LaunchedDevice::stop() {
  if (pid_ <= 0) return;
  stdin_.reset();
  ::kill(-pid_, SIGTERM);
  ::kill(pid_, SIGTERM);
  const auto deadline = deadline_in(2.0);
  int status = 0;
  while (Clock::now() < deadline) {
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_ || (r < 0 && errno == ECHILD)) {
      pid_ = -1;
      if (pgid_ > 1) ::kill(-pgid_, SIGKILL);  // leftovers of the group, if any
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(-pid_, SIGKILL);
  ::kill(pid_, SIGKILL);
  reap_blocking();
  if (pgid_ > 1) ::kill(-pgid_, SIGKILL);
}

std::string LaunchedDevice::join(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

std::string LaunchedDevice::describe(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return fmt::format("was killed by signal {}", WTERMSIG(status));
  return "stopped";
}

void LaunchedDevice::reap_blocking() {
  if (pid_ <= 0) return;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
}

void LaunchedDevice::drain(std::string rest) {
  std::string line, err;
  for (;;) {
    if (stop_drain_) return;
    const ReadStatus st = read_line(out_.get(), rest, line, deadline_in(0.2), err);
    if (st == ReadStatus::Line) {
      spdlog::debug("[device] {}", line);
    } else if (st == ReadStatus::TooLong) {
      rest.clear();
    } else if (st != ReadStatus::Timeout) {
      return;
    }
  }
}

}  // namespace metrobot::dev::detail
