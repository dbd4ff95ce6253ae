// Loopback measurement-service client, protocol v1 (docs/PROTOCOL.md).
//
// One TCP connection at a time, newline-delimited JSON. Every failure inside
// measure() (refused connection, timeout, closed socket, garbage, device
// "failed", missing file or hash mismatch) becomes a failed try; tries are
// repeated options.retries times with exponential backoff; the last try's
// outcome is returned. The connection is dropped after any failed try so a
// late or stray reply can never be taken for the answer to a later request.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <openssl/evp.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/devices/service_device.hpp"

extern char** environ;

namespace metrobot::dev {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kProtocol = "metrobot-measure";
constexpr int kVersion = 1;
constexpr const char* kClient = "metrobot 0.1.0";
constexpr std::size_t kMaxLine = std::size_t{1} << 20;  // 1 MiB

Clock::time_point deadline_in(double s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

int ms_left(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  if (left <= 0) return 0;
  return left > 1000000 ? 1000000 : static_cast<int>(left) + 1;
}

std::string errno_text(int e) { return std::strerror(e); }

std::string excerpt(const std::string& s, std::size_t n = 80) {
  std::string out = s.size() > n ? s.substr(0, n) + "..." : s;
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  return out;
}

// ---------------------------------------------------------------- hashing

std::optional<std::string> sha256_file(const fs::path& path, std::string& err) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    err = "cannot be opened";
    return std::nullopt;
  }
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (ctx == nullptr || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx);
    err = "SHA-256 unavailable";
    return std::nullopt;
  }
  std::vector<char> buf(1 << 16);
  bool ok = true;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize n = in.gcount();
    if (n > 0 && EVP_DigestUpdate(ctx, buf.data(), static_cast<std::size_t>(n)) != 1) ok = false;
  }
  if (in.bad()) ok = false;
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_DigestFinal_ex(ctx, md, &len) != 1) ok = false;
  EVP_MD_CTX_free(ctx);
  if (!ok) {
    err = "read error while hashing";
    return std::nullopt;
  }
  std::string hex;
  hex.reserve(2 * len);
  for (unsigned int i = 0; i < len; ++i) hex += fmt::format("{:02x}", md[i]);
  return hex;
}

bool is_hex64(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!std::isxdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---------------------------------------------------------------- sockets

class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  Fd(Fd&& o) noexcept : fd_(o.release()) {}
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) reset(o.release());
    return *this;
  }
  ~Fd() { reset(); }
  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }
  int release() {
    const int f = fd_;
    fd_ = -1;
    return f;
  }
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

enum class ReadStatus { Line, Timeout, Closed, Error, TooLong };

// Reads one '\n'-terminated line from a non-blocking fd before `deadline`.
// `buffer` keeps bytes received after the line for the next call.
ReadStatus read_line(int fd, std::string& buffer, std::string& line, Clock::time_point deadline, std::string& err) {
  for (;;) {
    const auto nl = buffer.find('\n');
    if (nl != std::string::npos) {
      line = buffer.substr(0, nl);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      buffer.erase(0, nl + 1);
      return ReadStatus::Line;
    }
    if (buffer.size() > kMaxLine) return ReadStatus::TooLong;
    pollfd p{fd, POLLIN, 0};
    const int timeout = ms_left(deadline);
    if (timeout == 0) return ReadStatus::Timeout;
    const int r = ::poll(&p, 1, timeout);
    if (r < 0) {
      if (errno == EINTR) continue;
      err = "poll: " + errno_text(errno);
      return ReadStatus::Error;
    }
    if (r == 0) continue;  // re-check the deadline
    char chunk[65536];
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n > 0) {
      buffer.append(chunk, static_cast<std::size_t>(n));
    } else if (n == 0) {
      return ReadStatus::Closed;
    } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      err = "read: " + errno_text(errno);
      return ReadStatus::Error;
    }
  }
}

bool send_all(int fd, const std::string& data, Clock::time_point deadline, std::string& err) {
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::send(fd, data.data() + off, data.size() - off, MSG_NOSIGNAL);
    if (n > 0) {
      off += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd, POLLOUT, 0};
      const int timeout = ms_left(deadline);
      if (timeout == 0) {
        err = "timed out while sending";
        return false;
      }
      if (::poll(&p, 1, timeout) < 0 && errno != EINTR) {
        err = "poll: " + errno_text(errno);
        return false;
      }
      continue;
    }
    err = "send: " + errno_text(errno);
    return false;
  }
  return true;
}

Fd connect_loopback(const std::string& host, int port, Clock::time_point deadline, std::string& err,
                    bool& timed_out) {
  timed_out = false;
  const bool v6 = host == "::1";
  Fd s(::socket(v6 ? AF_INET6 : AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!s) {
    err = "socket: " + errno_text(errno);
    return {};
  }
  int rc;
  if (v6) {
    sockaddr_in6 a{};
    a.sin6_family = AF_INET6;
    a.sin6_port = htons(static_cast<uint16_t>(port));
    a.sin6_addr = in6addr_loopback;
    rc = ::connect(s.get(), reinterpret_cast<sockaddr*>(&a), sizeof a);
  } else {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    rc = ::connect(s.get(), reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  const std::string where = fmt::format("connect to {}:{}", v6 ? "[::1]" : "127.0.0.1", port);
  if (rc < 0 && errno != EINPROGRESS) {
    err = where + ": " + errno_text(errno);
    return {};
  }
  if (rc < 0) {
    for (;;) {
      pollfd p{s.get(), POLLOUT, 0};
      const int timeout = ms_left(deadline);
      if (timeout == 0) {
        err = where + ": timed out";
        timed_out = true;
        return {};
      }
      const int r = ::poll(&p, 1, timeout);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) {
        err = where + ": poll: " + errno_text(errno);
        return {};
      }
      if (r > 0) break;
    }
    int so_error = 0;
    socklen_t len = sizeof so_error;
    if (::getsockopt(s.get(), SOL_SOCKET, SO_ERROR, &so_error, &len) < 0 || so_error != 0) {
      err = where + ": " + errno_text(so_error != 0 ? so_error : errno);
      return {};
    }
  }
  int one = 1;
  ::setsockopt(s.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return s;
}

// ---------------------------------------------------------------- launched device

class LaunchedDevice {
 public:
  // Starts argv with stdout piped and waits for `LISTENING <port>`. Throws
  // InputError (field device.launch_command) if it cannot be started or does
  // not announce its port before the deadline.
  LaunchedDevice(const std::vector<std::string>& argv, double timeout_s) {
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
      throw InputError("", 0, "device.launch_command", "the device program did not announce its port: " + why,
                       shown);
    }
    drain_ = std::thread([this, rest = buffer] { drain(rest); });
  }

  LaunchedDevice(const LaunchedDevice&) = delete;
  LaunchedDevice& operator=(const LaunchedDevice&) = delete;
  ~LaunchedDevice() {
    stop();
    stop_drain_ = true;
    if (drain_.joinable()) drain_.join();
  }

  int port() const { return port_; }
  pid_t pid() const { return pid_; }

  /// Nonempty if the program has exited (reaps it).
  std::string exited() {
    if (pid_ <= 0) return exit_text_;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      exit_text_ = describe(status);
    }
    return exit_text_;
  }

  // SIGTERM to the process group, up to 2 s grace, then SIGKILL.
  void stop() {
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

 private:
  static std::string join(const std::vector<std::string>& argv) {
    std::string s;
    for (const auto& a : argv) s += (s.empty() ? "" : " ") + a;
    return s;
  }
  static std::string describe(int status) {
    if (WIFEXITED(status)) return fmt::format("exited with status {}", WEXITSTATUS(status));
    if (WIFSIGNALED(status)) return fmt::format("was killed by signal {}", WTERMSIG(status));
    return "stopped";
  }
  void reap_blocking() {
    if (pid_ <= 0) return;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }
  void drain(std::string rest) {
    // Forward the device's later stdout to the log so the pipe never fills up.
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

  pid_t pid_ = -1;
  pid_t pgid_ = -1;
  int port_ = 0;
  std::string exit_text_;
  Fd out_, stdin_;
  std::atomic<bool> stop_drain_{false};
  std::thread drain_;
};

// ---------------------------------------------------------------- the client

struct TryOutcome {
  exec::MeasureStatus status = exec::MeasureStatus::Failed;
  std::string message;
  bool permanent = false;  // retrying cannot help (version mismatch, device program gone)
  exec::MeasurementReply reply;
};

class ServiceDevice final : public exec::MeasurementDevice {
 public:
  explicit ServiceDevice(const ServiceDeviceOptions& o) : opt_(o) {
    host_ = o.host == "localhost" ? "127.0.0.1" : o.host;
    port_ = o.port;
    if (!o.launch_command.empty()) {
      launched_ = std::make_unique<LaunchedDevice>(o.launch_command, o.connect_timeout_s);
      if (port_ != 0 && port_ != launched_->port())
        throw InputError("", 0, "device.port",
                         fmt::format("the launched device announced port {} but the options say {}",
                                     launched_->port(), port_),
                         std::to_string(port_));
      port_ = launched_->port();
    }
    name_ = fmt::format("service {}:{}", host_ == "::1" ? "[::1]" : host_, port_);
    // Eager handshake so name() and settle_time_s() are the device's own; a
    // failure here is not fatal: measure() reconnects and reports it.
    std::string err;
    bool permanent = false;
    if (!connect(err, permanent)) spdlog::warn("measurement device {}: {}", name_, err);
  }

  ~ServiceDevice() override {
    if (sock_) {
      std::string err;
      if (send_all(sock_.get(), "{\"type\":\"bye\"}\n", deadline_in(0.5), err)) {
        // Give the device a moment to read it and close its end.
        std::string line;
        const auto deadline = deadline_in(0.5);
        while (read_line(sock_.get(), buffer_, line, deadline, err) == ReadStatus::Line) {
        }
      }
      sock_.reset();
    }
    launched_.reset();
  }

  std::string name() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return name_;
  }

  bool check_ready(std::string* why) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (sock_) return true;  // the eager handshake (or the last measurement) left a live connection
    std::string err;
    bool permanent = false;
    if (connect(err, permanent)) return true;
    if (why)
      *why = fmt::format("measurement device '{}' at {}:{} is not reachable: {}", name_,
                         host_ == "::1" ? "[::1]" : host_, port_, err);
    return false;
  }

  double settle_time_s() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::max(opt_.settle_time_s, device_settle_s_);
  }

  exec::MeasurementReply measure(const exec::MeasurementRequest& request) override {
    try {
      std::lock_guard<std::mutex> lock(mutex_);
      return measure_locked(request);
    } catch (const std::exception& e) {
      exec::MeasurementReply r;
      r.status = exec::MeasureStatus::Failed;
      r.message = std::string("internal error in the service client: ") + e.what();
      return r;
    } catch (...) {
      exec::MeasurementReply r;
      r.status = exec::MeasureStatus::Failed;
      r.message = "internal error in the service client";
      return r;
    }
  }

 private:
  exec::MeasurementReply measure_locked(const exec::MeasurementRequest& request) {
    exec::MeasurementReply fail;
    fail.status = exec::MeasureStatus::Failed;
    // Request checks that no retry can fix.
    std::string data_dir = request.data_dir;
    if (data_dir.empty()) {
      fail.message = "request has an empty data_dir";
      return fail;
    }
    std::error_code ec;
    fs::path dir = fs::absolute(data_dir, ec);
    if (!ec) fs::create_directories(dir, ec);
    if (ec) {
      fail.message = fmt::format("data_dir '{}' cannot be created: {}", data_dir, ec.message());
      return fail;
    }
    dir = dir.lexically_normal();
    for (Eigen::Index i = 0; i < request.q.size(); ++i)
      if (!std::isfinite(request.q[i])) {
        fail.message = fmt::format("request joint {} is not finite", i + 1);
        return fail;
      }
    if (!request.T_base_tool.matrix().allFinite()) {
      fail.message = "request pose is not finite";
      return fail;
    }

    const int tries = opt_.retries + 1;
    std::string history;
    TryOutcome last;
    for (int t = 1; t <= tries; ++t) {
      if (t > 1) {
        const double backoff = opt_.retry_backoff_s * std::pow(2.0, t - 2);
        std::this_thread::sleep_for(std::chrono::duration<double>(std::min(backoff, 30.0)));
      }
      last = try_once(request, dir, t);
      if (last.status == exec::MeasureStatus::Ok) {
        if (t > 1) last.reply.message = fmt::format("ok on try {}/{} after: {}", t, tries, history);
        return last.reply;
      }
      sock_.reset();  // never reuse a connection after a failed try
      history += fmt::format("{}try {}/{}: {}", history.empty() ? "" : "; ", t, tries, last.message);
      spdlog::warn("measurement device {}: waypoint {} attempt {}: try {}/{}: {}", name_, request.waypoint_id,
                   request.attempt, t, tries, last.message);
      if (last.permanent) break;
    }
    exec::MeasurementReply r;
    r.status = last.status;
    r.metadata = last.reply.metadata;
    r.message = history;
    return r;
  }

  bool connect(std::string& err, bool& permanent) {
    permanent = false;
    sock_.reset();
    buffer_.clear();
    if (launched_) {
      const std::string gone = launched_->exited();
      if (!gone.empty()) {
        err = "the device program " + gone;
        permanent = true;
        return false;
      }
    }
    const auto deadline = deadline_in(opt_.connect_timeout_s);
    bool timed_out = false;
    Fd s = connect_loopback(host_, port_, deadline, err, timed_out);
    if (!s) return false;
    nlohmann::json hello = {{"type", "hello"}, {"protocol", kProtocol}, {"version", kVersion}, {"client", kClient}};
    if (!send_all(s.get(), hello.dump() + "\n", deadline, err)) {
      err = "handshake: " + err;
      return false;
    }
    std::string line;
    const ReadStatus st = read_line(s.get(), buffer_, line, deadline, err);
    if (st != ReadStatus::Line) {
      err = "handshake: " + describe_read(st, err, opt_.connect_timeout_s, "the hello reply");
      return false;
    }
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      err = "handshake: garbage reply (not a JSON object): '" + excerpt(line) + "'";
      return false;
    }
    const std::string type = j.value("type", std::string());
    if (type == "error") {
      err = "handshake refused by the device: " + j.value("message", std::string("(no message)"));
      permanent = true;
      return false;
    }
    if (type != "hello") {
      err = "handshake: garbage reply: expected type 'hello', got '" + excerpt(j.dump()) + "'";
      return false;
    }
    const auto proto = j.find("protocol");
    const auto ver = j.find("version");
    if (proto == j.end() || !proto->is_string() || *proto != kProtocol) {
      err = fmt::format("handshake: the device speaks protocol {}, not '{}'",
                        proto == j.end() ? "(none)" : proto->dump(), kProtocol);
      permanent = true;
      return false;
    }
    if (ver == j.end() || !ver->is_number_integer() || ver->get<int>() != kVersion) {
      err = fmt::format("handshake: protocol version mismatch: the device speaks version {}, metrobot speaks version {}",
                        ver == j.end() ? "(none)" : ver->dump(), kVersion);
      permanent = true;
      return false;
    }
    if (auto d = j.find("device"); d != j.end() && d->is_string() && !d->get<std::string>().empty())
      name_ = d->get<std::string>();
    if (auto st_s = j.find("settle_time_s"); st_s != j.end() && st_s->is_number() &&
                                             std::isfinite(st_s->get<double>()) && st_s->get<double>() >= 0.0)
      device_settle_s_ = st_s->get<double>();
    sock_ = std::move(s);
    return true;
  }

  static std::string describe_read(ReadStatus st, const std::string& err, double timeout_s, const char* what) {
    switch (st) {
      case ReadStatus::Timeout: return fmt::format("no {} within {} s", what, timeout_s);
      case ReadStatus::Closed: return fmt::format("the device closed the connection before sending {}", what);
      case ReadStatus::TooLong: return fmt::format("garbage: {} is longer than 1 MiB", what);
      case ReadStatus::Error: return err;
      case ReadStatus::Line: break;
    }
    return "?";
  }

  TryOutcome garbage(const std::string& what) {
    TryOutcome o;
    o.message = "garbage reply from the device: " + what;
    return o;
  }

  TryOutcome try_once(const exec::MeasurementRequest& request, const fs::path& dir, int t) {
    TryOutcome o;
    if (!sock_) {
      std::string err;
      if (!connect(err, o.permanent)) {
        o.message = err;
        return o;
      }
    }
    const long long id = ++next_id_;
    nlohmann::json T = nlohmann::json::array();
    const Eigen::Matrix4d M = request.T_base_tool.matrix();
    for (int r = 0; r < 4; ++r) T.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
    nlohmann::json joints = nlohmann::json::array();
    for (Eigen::Index i = 0; i < request.q.size(); ++i) joints.push_back(request.q[i]);
    nlohmann::json msg = {{"type", "measure"},
                          {"id", id},
                          {"campaign_id", request.campaign_id},
                          {"waypoint", request.waypoint_id},
                          {"attempt", request.attempt},
                          {"try", t},
                          {"pose", {{"T_base_tool", T}}},
                          {"joints", joints},
                          {"data_dir", dir.string()}};
    const auto deadline = deadline_in(opt_.reply_timeout_s);
    std::string err;
    if (!send_all(sock_.get(), msg.dump() + "\n", deadline, err)) {
      o.message = "sending the request: " + err;
      return o;
    }
    std::string line;
    const ReadStatus st = read_line(sock_.get(), buffer_, line, deadline, err);
    if (st != ReadStatus::Line) {
      o.message = describe_read(st, err, opt_.reply_timeout_s, "reply");
      if (st == ReadStatus::Timeout) o.status = exec::MeasureStatus::Timeout;
      if (st == ReadStatus::TooLong) o.message = "garbage reply from the device: line longer than 1 MiB";
      if (st == ReadStatus::Closed && launched_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        const std::string gone = launched_->exited();
        if (!gone.empty()) {
          o.message += " (the device program " + gone + ")";
          o.permanent = true;
        }
      }
      return o;
    }
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) return garbage("not JSON: '" + excerpt(line) + "'");
    if (!j.is_object()) return garbage("not a JSON object: '" + excerpt(line) + "'");
    const auto type = j.find("type");
    if (type == j.end() || !type->is_string()) return garbage("no string field 'type'");
    if (*type == "error") {
      o.message = "the device reported an error: " + j.value("message", std::string("(no message)"));
      return o;
    }
    if (*type != "result") return garbage("unexpected message type " + type->dump());
    const auto rid = j.find("id");
    if (rid == j.end() || !rid->is_number_integer()) return garbage("no integer field 'id'");
    if (rid->get<long long>() != id)
      return garbage(fmt::format("reply id {} does not match request id {}", rid->get<long long>(), id));
    const auto status = j.find("status");
    if (status == j.end() || !status->is_string()) return garbage("no string field 'status'");
    if (*status != "ok" && *status != "failed") return garbage("unknown status " + status->dump());
    const auto meta = j.find("metadata");
    if (meta != j.end() && !meta->is_object() && !meta->is_null()) return garbage("'metadata' is not an object");
    const auto message = j.find("message");
    if (message != j.end() && !message->is_string() && !message->is_null()) return garbage("'message' is not a string");
    const std::string device_message = message != j.end() && message->is_string() ? message->get<std::string>() : "";
    if (meta != j.end() && meta->is_object()) o.reply.metadata = *meta;
    if (*status == "failed") {
      o.message = "the device reported failure: " + (device_message.empty() ? "(no message)" : device_message);
      return o;
    }
    const auto files = j.find("files");
    if (files == j.end() || !files->is_array()) return garbage("no list field 'files'");
    for (const auto& f : *files) {
      if (!f.is_object()) return garbage("an entry of 'files' is not an object");
      const auto p = f.find("path");
      const auto h = f.find("sha256");
      if (p == f.end() || !p->is_string() || p->get<std::string>().empty())
        return garbage("a file entry has no string 'path'");
      if (h == f.end() || !h->is_string() || !is_hex64(h->get<std::string>()))
        return garbage("file '" + excerpt(p->get<std::string>()) + "' has no 64-hex-digit 'sha256'");
      const std::string rel = p->get<std::string>();
      const fs::path relp(rel);
      bool escapes = relp.is_absolute();
      for (const auto& part : relp)
        if (part == "..") escapes = true;
      if (escapes) {
        o.message = "file '" + rel + "' is not a path inside data_dir";
        return o;
      }
      const fs::path full = dir / relp;
      std::error_code ec;
      if (!fs::is_regular_file(full, ec)) {
        o.message = "file '" + rel + "' reported by the device does not exist in " + dir.string();
        return o;
      }
      std::string herr;
      const auto actual = sha256_file(full, herr);
      if (!actual) {
        o.message = "file '" + rel + "': " + herr;
        return o;
      }
      const std::string claimed = lower(h->get<std::string>());
      if (*actual != claimed) {
        o.message = fmt::format("file '{}': sha256 mismatch: the device reported {}, the file has {}", rel, claimed,
                                *actual);
        return o;
      }
      o.reply.files.push_back({rel, *actual});
    }
    o.status = exec::MeasureStatus::Ok;
    o.reply.status = exec::MeasureStatus::Ok;
    o.reply.message = device_message;
    return o;
  }

  ServiceDeviceOptions opt_;
  std::string host_;
  int port_ = 0;
  std::unique_ptr<LaunchedDevice> launched_;
  mutable std::mutex mutex_;
  std::string name_;
  double device_settle_s_ = 0.0;
  Fd sock_;
  std::string buffer_;
  long long next_id_ = 0;
};

}  // namespace

std::unique_ptr<exec::MeasurementDevice> make_service_device(const ServiceDeviceOptions& options) {
  options.validate();
  return std::make_unique<ServiceDevice>(options);
}

}  // namespace metrobot::dev
