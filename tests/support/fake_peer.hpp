#pragma once
// A fake peer (fake_ur_controller, fake_natnet_server) as a child process of
// a test: started with its arguments, ready once it has written its
// ephemeral ports to `ports_file`; on failure it is killed, `dir` removed and
// std::runtime_error thrown (a throwing constructor runs no destructor).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace testutil {

inline pid_t start_fake_peer(std::vector<std::string> argv, const std::string& ports_file, const std::string& dir,
                             const std::string& what) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(s.data());
    a.push_back(nullptr);
    ::execv(a[0], a.data());
    ::_exit(127);
  }
  for (int i = 0; i < 500 && !std::filesystem::exists(ports_file); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!std::filesystem::exists(ports_file)) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    std::filesystem::remove_all(dir);
    throw std::runtime_error(what + " did not start");
  }
  return pid;
}

/// A loopback TCP port nobody listens on (bound, then closed): a peer that is not there.
inline int closed_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(s);
  return ntohs(a.sin_port);
}

}  // namespace testutil
