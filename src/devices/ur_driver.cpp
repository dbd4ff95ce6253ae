// The Universal Robots driver (ur_driver.hpp): RTDE client and reader thread,
// URScript moves on the secondary interface, the dashboard server.
#include "metrobot/devices/ur_driver.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "device_options.hpp"
#include "metrobot/core/config_json.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/devices/simulated_driver.hpp"
#include "service_socket.hpp"

namespace metrobot::dev {

using exec::MotionLimits;
using exec::MoveResult;
using exec::MoveStatus;
using namespace detail;

namespace {

// RTDE package types (the RTDE guide's ASCII codes).
constexpr uint8_t kVersion = 'V', kControllerVersion = 'v', kText = 'M', kData = 'U', kSetupOutputs = 'O', kStart = 'S',
                  kPause = 'P';
constexpr size_t kMaxPackage = 4096;
/// The output recipe, its RTDE types, and the data package's payload size (recipe id included).
const char* const kVariables = "timestamp,actual_q,actual_qd,actual_TCP_pose,robot_mode,safety_mode,runtime_state";
const char* const kTypes[] = {"DOUBLE", "VECTOR6D", "VECTOR6D", "VECTOR6D", "INT32", "INT32", "UINT32"};
constexpr size_t kDataSize = 1 + 8 + 3 * 48 + 3 * 4;

// Modes (the RTDE guide's robot_mode, safety_mode and runtime_state values).
constexpr int kRobotRunning = 7;
constexpr int kSafetyNormal = 1, kSafetyReduced = 2, kSafetyProtective = 3, kSafetySafeguard = 5;
constexpr unsigned kRuntimeStopped = 1;
/// This many move programs in a row not run: the controller runs none (a URScript error, Local mode).
constexpr int kUnstartedLimit = 2;

bool safety_ok(int m) { return m == kSafetyNormal || m == kSafetyReduced; }
/// A stop the runner recovers from and retries: protective, safeguard, emergency.
bool stopped_by_safety(int m) { return m == kSafetyProtective || (m >= kSafetySafeguard && m <= 7) || m >= 12; }

void put_u16(std::string& s, uint16_t v) {
  s += char(v >> 8);
  s += char(v & 0xff);
}
void put_f64(std::string& s, double d) {
  uint64_t u;
  std::memcpy(&u, &d, 8);
  for (int b = 7; b >= 0; --b) s += char((u >> (8 * b)) & 0xff);
}
uint64_t get_uint(const std::string& s, size_t at, int bytes) {
  uint64_t u = 0;
  for (int b = 0; b < bytes; ++b) u = (u << 8) | uint8_t(s[at + size_t(b)]);
  return u;
}
double get_f64(const std::string& s, size_t at) {
  const uint64_t u = get_uint(s, at, 8);
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}
std::string package(uint8_t type, const std::string& payload) {
  std::string p;
  put_u16(p, uint16_t(payload.size() + 3));
  p += char(type);
  return p + payload;
}
/// RTDE_TEXT_MESSAGE (protocol 2): uint8 length, message, uint8 length, source, uint8 level.
std::string text_message(const std::string& p) {
  if (p.empty()) return "";
  const size_t n = uint8_t(p[0]);
  if (1 + n > p.size()) return p;
  std::string msg = p.substr(1, n);
  if (1 + n < p.size()) {
    const size_t m = uint8_t(p[1 + n]);
    if (2 + n + m <= p.size()) msg = p.substr(2 + n, m) + ": " + msg;
  }
  return msg;
}
std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  size_t at = 0;
  for (size_t c; (c = s.find(',', at)) != std::string::npos; at = c + 1) out.push_back(s.substr(at, c - at));
  out.push_back(s.substr(at));
  return out;
}
std::string printable(const std::string& bytes) {
  std::string out;
  for (unsigned char c : bytes.substr(0, 32))
    out += std::isprint(c) ? std::string(1, char(c)) : fmt::format("\\x{:02x}", c);
  return out;
}

}  // namespace

// The RTDE guide's names of robot_mode, safety_mode and runtime_state.
const char* ur_robot_mode_name(int m) {
  static const char* const names[] = {"DISCONNECTED", "CONFIRM_SAFETY", "BOOTING", "POWER_OFF",        "POWER_ON",
                                      "IDLE",         "BACKDRIVE",      "RUNNING", "UPDATING_FIRMWARE"};
  return m >= 0 && m <= 8 ? names[m] : m == -1 ? "NO_CONTROLLER" : "UNKNOWN";
}
const char* ur_safety_mode_name(int m) {
  static const char* const names[] = {"",
                                      "NORMAL",
                                      "REDUCED",
                                      "PROTECTIVE_STOP",
                                      "RECOVERY",
                                      "SAFEGUARD_STOP",
                                      "SYSTEM_EMERGENCY_STOP",
                                      "ROBOT_EMERGENCY_STOP",
                                      "VIOLATION",
                                      "FAULT",
                                      "VALIDATE_JOINT_ID",
                                      "UNDEFINED_SAFETY_MODE",
                                      "AUTOMATIC_MODE_SAFEGUARD_STOP",
                                      "SYSTEM_THREE_POSITION_ENABLING_STOP"};
  return m >= 1 && m <= 13 ? names[m] : "UNKNOWN";
}
const char* ur_runtime_state_name(unsigned s) {
  static const char* const names[] = {"STOPPING", "STOPPED", "PLAYING", "PAUSING", "PAUSED", "RESUMING"};
  return s <= 5 ? names[s] : "UNKNOWN";
}

template <class A>
void UrDriverOptions::serialize(A& a) {
  std::string type = "ur";
  a("type", type, "device or driver type (registry.hpp)");
  a("host", host, "the controller's address");
  a("rtde_port", rtde_port, "RTDE (30004)");
  a("script_port", script_port, "secondary client interface for URScript (30002)");
  a("dashboard_port", dashboard_port, "dashboard server (29999)");
  a("recover_protective_stops", recover_protective_stops, "let the driver unlock a protective stop itself");
  a("rtde_frequency_hz", rtde_frequency_hz, "RTDE output rate (CB3 125, e-Series up to 500)");
  a("connect_timeout_s", connect_timeout_s, "connection and reply timeout (s)");
  a("data_timeout_s", data_timeout_s, "no RTDE data for this long: the controller stopped answering (s)");
  a("joint_tolerance_rad", joint_tolerance_rad, "reached: every joint this close to the target (rad)");
  a("velocity_tolerance_rad_s", velocity_tolerance_rad_s, "and every joint slower than this (rad/s)");
  a("start_tolerance_rad", start_tolerance_rad, "a path must start this close to the robot's state (rad)");
  a("acceleration_limit_rad_s2", acceleration_limit_rad_s2, "nominal joint acceleration (rad/s^2)");
  a("default_velocity_limit_rad_s", default_velocity_limit_rad_s, "for joints whose URDF velocity limit is 0");
  a("move_timeout_factor", move_timeout_factor, "move timeout: this times the nominal duration, plus 2 s");
  a("unlock_timeout_s", unlock_timeout_s, "recover(): keep asking the dashboard to unlock this long (s)");
  a("program_start_timeout_s", program_start_timeout_s,
    "a move program not seen running this long after it was sent is stopped and retried (s)");
}

void UrDriverOptions::validate() const {
  if (host.empty()) throw InputError("", 0, "driver.host", "the controller's address is required");
  for (const auto& [v, f] : {std::pair{rtde_port, "driver.rtde_port"}, std::pair{script_port, "driver.script_port"},
                             std::pair{dashboard_port, "driver.dashboard_port"}})
    if (v < 1 || v > 65535) throw InputError("", 0, f, "must be a TCP port (1-65535)", fmt::format("{}", v));
  if (!(rtde_frequency_hz >= 1 && rtde_frequency_hz <= 500))
    throw InputError("", 0, "driver.rtde_frequency_hz", "must be in [1, 500] Hz", fmt::format("{}", rtde_frequency_hz));
  check_positive(connect_timeout_s, "driver.connect_timeout_s");
  check_positive(data_timeout_s, "driver.data_timeout_s");
  check_positive(joint_tolerance_rad, "driver.joint_tolerance_rad");
  check_positive(velocity_tolerance_rad_s, "driver.velocity_tolerance_rad_s");
  check_positive(start_tolerance_rad, "driver.start_tolerance_rad");
  check_positive(acceleration_limit_rad_s2, "driver.acceleration_limit_rad_s2");
  check_positive(default_velocity_limit_rad_s, "driver.default_velocity_limit_rad_s");
  check_positive(move_timeout_factor, "driver.move_timeout_factor");
  check_positive(unlock_timeout_s, "driver.unlock_timeout_s");
  check_positive(program_start_timeout_s, "driver.program_start_timeout_s");
}

UrDriverOptions UrDriverOptions::from_json(const nlohmann::json& section, const std::string& source) {
  UrDriverOptions o = detail::read_options<UrDriverOptions>(section, "driver", source, "the UR driver");
  try {
    o.validate();
  } catch (const InputError& e) {
    throw InputError(source, 0, e.field(), e.message(), e.value());
  }
  return o;
}

nlohmann::json UrDriverOptions::to_json() const { return config::write_json_config(*this); }

/// The three connections and the RTDE reader's buffer.
struct UrDriver::Link {
  Fd rtde, script, dashboard;
  std::string rtde_buffer, dashboard_buffer;
  std::mutex dashboard_mutex, script_mutex;
};

namespace {

std::string where(const UrDriverOptions& o, int port) { return fmt::format("UR controller {}:{}", o.host, port); }

/// One RTDE package (type, payload) before `deadline`; false with `why`.
bool read_package(int fd, std::string& buffer, uint8_t& type, std::string& payload, Clock::time_point deadline,
                  std::string& why) {
  std::string header, err;
  ReadStatus st = read_exact(fd, buffer, 3, header, deadline, err);
  if (st == ReadStatus::Line) {
    const size_t size = size_t(get_uint(header, 0, 2));
    type = uint8_t(header[2]);
    if (size < 3 || size > kMaxPackage) {
      why = fmt::format("garbage: a package of {} bytes (header {})", size, printable(header));
      return false;
    }
    st = read_exact(fd, buffer, size - 3, payload, deadline, err);
    if (st == ReadStatus::Line) return true;
  }
  why = st == ReadStatus::Timeout  ? "no answer (timed out)"
        : st == ReadStatus::Closed ? "the controller closed the connection"
                                   : err;
  return false;
}

/// The reply of type `want` to a request (text messages before it are logged and skipped).
std::string rtde_request(UrDriver::Link& L, const UrDriverOptions& o, uint8_t type, const std::string& payload,
                         const char* what) {
  std::string err;
  const auto deadline = deadline_in(o.connect_timeout_s);
  if (!send_all(L.rtde.get(), package(type, payload), deadline, err))
    throw InputError("", 0, "driver", fmt::format("{}: sending {}: {}", where(o, o.rtde_port), what, err));
  for (;;) {
    uint8_t got = 0;
    std::string reply, why;
    if (!read_package(L.rtde.get(), L.rtde_buffer, got, reply, deadline, why))
      throw InputError("", 0, "driver", fmt::format("{}: {}: {}", where(o, o.rtde_port), what, why));
    if (got == kText) {
      spdlog::info("UR controller says: {}", text_message(reply));
      continue;
    }
    if (got != type)
      throw InputError("", 0, "driver",
                       fmt::format("{}: {}: expected a '{}' reply, got package type {} ({} bytes)",
                                   where(o, o.rtde_port), what, char(type), int(got), reply.size()));
    return reply;
  }
}

}  // namespace

UrDriver::UrDriver(const KinematicChain& chain, UrDriverOptions options) : opt_(std::move(options)) {
  opt_.validate();
  if (chain.dof() != 6)
    throw InputError("", 0, "driver.type",
                     fmt::format("a UR arm has 6 joints; the robot model's chain has {}", chain.dof()), "ur");
  vmax_ = joint_velocity_limits(chain, opt_.default_velocity_limit_rad_s);
  link_ = std::make_unique<Link>();
  Link& L = *link_;
  auto connect = [&](int port, const char* role) {
    std::string err;
    bool timed_out = false;
    Fd fd = connect_tcp(opt_.host, port, deadline_in(opt_.connect_timeout_s), err, timed_out);
    if (!fd)
      throw InputError(
          "", 0, "driver",
          fmt::format("{} ({}): {} (is the controller on and remote control enabled?)", where(opt_, port), role, err));
    return fd;
  };
  L.rtde = connect(opt_.rtde_port, "RTDE");
  std::string v;
  put_u16(v, 2);
  const std::string accepted = rtde_request(L, opt_, kVersion, v, "protocol version 2");
  if (accepted.size() != 1 || accepted[0] != 1)
    throw InputError("", 0, "driver",
                     fmt::format("{}: the controller refused RTDE protocol version 2 (CB3 needs software 3.5 or newer)",
                                 where(opt_, opt_.rtde_port)));
  const std::string ver = rtde_request(L, opt_, kControllerVersion, "", "controller version");
  if (ver.size() != 16)
    throw InputError("", 0, "driver",
                     fmt::format("{}: garbage: a controller version of {} bytes (16 expected)",
                                 where(opt_, opt_.rtde_port), ver.size()));
  controller_version_ =
      fmt::format("{}.{}.{}.{}", get_uint(ver, 0, 4), get_uint(ver, 4, 4), get_uint(ver, 8, 4), get_uint(ver, 12, 4));
  std::string setup;
  put_f64(setup, opt_.rtde_frequency_hz);
  setup += kVariables;
  const std::string recipe = rtde_request(L, opt_, kSetupOutputs, setup, "output recipe");
  recipe_id_ = recipe.empty() ? 0 : uint8_t(recipe[0]);
  const std::vector<std::string> names = split_commas(kVariables),
                                 types = recipe.empty() ? std::vector<std::string>{} : split_commas(recipe.substr(1));
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string t = i < types.size() ? trim(types[i]) : "(missing)";
    if (t == "NOT_FOUND")
      throw InputError("", 0, "driver",
                       fmt::format("{}: the controller does not know the RTDE variable '{}' (NOT_FOUND): "
                                   "its software is too old for metrobot's recipe",
                                   where(opt_, opt_.rtde_port), names[i]));
    if (t != kTypes[i])
      throw InputError("", 0, "driver",
                       fmt::format("{}: RTDE variable '{}' has type '{}', expected {}", where(opt_, opt_.rtde_port),
                                   names[i], printable(t), kTypes[i]));
  }
  const std::string started = rtde_request(L, opt_, kStart, "", "start");
  if (started.size() != 1 || started[0] != 1)
    throw InputError("", 0, "driver",
                     fmt::format("{}: the controller refused to start the RTDE stream", where(opt_, opt_.rtde_port)));
  L.dashboard = connect(opt_.dashboard_port, "dashboard server");
  std::string greeting, err;
  const ReadStatus st =
      read_line(L.dashboard.get(), L.dashboard_buffer, greeting, deadline_in(opt_.connect_timeout_s), err);
  if (st != ReadStatus::Line || greeting.find("Universal Robots Dashboard Server") == std::string::npos)
    throw InputError("", 0, "driver",
                     fmt::format("{}: not a dashboard server (it said '{}')", where(opt_, opt_.dashboard_port),
                                 printable(greeting)));
  // e-Series: programs sent from outside run only in Remote Control mode (a CB3 does not know the query).
  std::string remote;
  if (dashboard("is in remote control", remote, err) && remote == "false")
    throw InputError("", 0, "driver",
                     fmt::format("{}: the robot is in Local mode: switch the teach pendant to Remote Control, or "
                                 "the controller will not run metrobot's moves",
                                 where(opt_, opt_.dashboard_port)));
  L.script = connect(opt_.script_port, "secondary client interface");
  reader_ = std::thread([this] { read_loop(); });
  UrState s;
  std::string why;
  bool ok = false;
  try {
    ok = wait_state(s, 0, opt_.data_timeout_s + opt_.connect_timeout_s, why);
  } catch (...) {
    ok = false;
    why = "interrupted";
  }
  if (!ok) {
    closing_ = true;  // the destructor does not run for a constructor that throws
    reader_.join();
    throw InputError("", 0, "driver", why);
  }
  spdlog::info("UR controller {} at {}: software {}, robot mode {}, safety mode {}", opt_.host, opt_.rtde_port,
               controller_version_, ur_robot_mode_name(s.robot_mode), ur_safety_mode_name(s.safety_mode));
}

UrDriver::~UrDriver() {
  closing_ = true;
  if (reader_.joinable()) reader_.join();
  if (link_ && link_->rtde) {
    std::string err;
    send_all(link_->rtde.get(), package(kPause, ""), deadline_in(0.2), err);
  }
}

void UrDriver::read_loop() {
  Link& L = *link_;
  auto fail = [&](const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    link_error_ = why;
    changed_.notify_all();
  };
  char drain[4096];
  auto last_data = Clock::now();
  while (!closing_) {
    if (std::chrono::duration<double>(Clock::now() - last_data).count() > opt_.data_timeout_s)
      return fail(fmt::format("{}: no RTDE data for {:g} s: the controller stopped answering",
                              where(opt_, opt_.rtde_port), opt_.data_timeout_s));
    pollfd p[2] = {{L.rtde.get(), POLLIN, 0}, {L.script.get(), POLLIN, 0}};
    // Whole packages may already wait in the buffer (the handshake read ahead): no poll for them.
    const int r = L.rtde_buffer.size() >= 3 ? 1 : ::poll(p, 2, 20);
    if (r < 0 && errno != EINTR) return fail("poll: " + errno_text(errno));
    if (r <= 0) continue;
    if (p[1].revents & (POLLIN | POLLHUP | POLLERR)) {  // the secondary interface's state stream: not used
      const ssize_t got = ::recv(L.script.get(), drain, sizeof drain, MSG_DONTWAIT);
      if (got == 0 || (got < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
        return fail(where(opt_, opt_.script_port) + ": the controller closed the script connection");
    }
    if (L.rtde_buffer.size() < 3 && !(p[0].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    uint8_t type = 0;
    std::string payload, why;
    if (!read_package(L.rtde.get(), L.rtde_buffer, type, payload, deadline_in(opt_.data_timeout_s), why))
      return fail(where(opt_, opt_.rtde_port) + ": " + why);
    if (type == kText) {
      spdlog::warn("UR controller says: {}", text_message(payload));
      continue;
    }
    if (type != kData) continue;  // replies to nothing we asked: ignored
    if (payload.size() != kDataSize || uint8_t(payload[0]) != recipe_id_)
      return fail(fmt::format("{}: garbage: a data package of {} bytes for recipe {} (ours: {} bytes, recipe {})",
                              where(opt_, opt_.rtde_port), payload.size(),
                              payload.empty() ? -1 : int(uint8_t(payload[0])), kDataSize, int(recipe_id_)));
    last_data = Clock::now();
    UrState s;
    size_t at = 1;
    s.timestamp_s = get_f64(payload, at), at += 8;
    for (auto* v : {&s.q, &s.qd, &s.tcp})
      for (int j = 0; j < 6; ++j) (*v)[j] = get_f64(payload, at), at += 8;
    s.robot_mode = int(int32_t(uint32_t(get_uint(payload, at, 4)))), at += 4;
    s.safety_mode = int(int32_t(uint32_t(get_uint(payload, at, 4)))), at += 4;
    s.runtime_state = unsigned(get_uint(payload, at, 4));
    if (!s.q.allFinite() || !s.qd.allFinite())
      return fail(where(opt_, opt_.rtde_port) + ": garbage: joint values that are not finite numbers");
    std::lock_guard<std::mutex> lock(mutex_);
    s.packages = state_.packages + 1;
    state_ = s;
    changed_.notify_all();
  }
}

bool UrDriver::wait_state(UrState& s, long after, double timeout_s, std::string& why) {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool ok = changed_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                    [&] { return !link_error_.empty() || state_.packages > after; });
  if (!link_error_.empty()) {
    why = link_error_;
    return false;
  }
  if (!ok) {
    why = fmt::format("{}: no RTDE data for {:g} s: the controller stopped answering", where(opt_, opt_.rtde_port),
                      timeout_s);
    return false;
  }
  s = state_;
  return true;
}

UrState UrDriver::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

Eigen::VectorXd UrDriver::joint_state() { return state().q; }

bool UrDriver::send_script(const std::string& program, std::string& why) {
  std::lock_guard<std::mutex> lock(link_->script_mutex);
  if (!send_all(link_->script.get(), program, deadline_in(opt_.connect_timeout_s), why)) {
    why = where(opt_, opt_.script_port) + ": " + why;
    return false;
  }
  return true;
}

bool UrDriver::dashboard(const std::string& command, std::string& reply, std::string& why) {
  Link& L = *link_;
  std::lock_guard<std::mutex> lock(L.dashboard_mutex);
  const auto deadline = deadline_in(opt_.connect_timeout_s);
  std::string err;
  // A late reply to an earlier command that timed out must not answer this one.
  L.dashboard_buffer.clear();
  for (char junk[512]; ::recv(L.dashboard.get(), junk, sizeof junk, MSG_DONTWAIT) > 0;) {
  }
  if (!send_all(L.dashboard.get(), command + "\n", deadline, err)) {
    why = fmt::format("{}: '{}': {}", where(opt_, opt_.dashboard_port), command, err);
    return false;
  }
  const ReadStatus st = read_line(L.dashboard.get(), L.dashboard_buffer, reply, deadline, err);
  if (st != ReadStatus::Line) {
    why = fmt::format("{}: '{}': {}", where(opt_, opt_.dashboard_port), command,
                      st == ReadStatus::Timeout  ? "no answer"
                      : st == ReadStatus::Closed ? "connection closed"
                                                 : err);
    return false;
  }
  reply = trim(reply);
  return true;
}

UrDriver::Movej UrDriver::movej_speed(const MotionLimits& limits) const {
  // movej's a and v are the leading joint's: the slowest joint's limit keeps every joint within its own.
  return {opt_.acceleration_limit_rad_s2 * limits.acceleration_scaling, vmax_.minCoeff() * limits.velocity_scaling};
}

double UrDriver::nominal_duration(const std::vector<Eigen::VectorXd>& path, const MotionLimits& limits) const {
  const auto [a, v] = movej_speed(limits);
  double T = 0;
  for (size_t k = 1; k < path.size(); ++k) T += trapezoid_duration((path[k] - path[k - 1]).cwiseAbs().maxCoeff(), v, a);
  return T;
}

std::string UrDriver::move_program(const std::vector<Eigen::VectorXd>& path, const MotionLimits& limits) const {
  const auto [a, v] = movej_speed(limits);
  std::string p = "def metrobot_move():\n";
  for (size_t k = path.size() > 1 ? 1 : 0; k < path.size(); ++k) {
    p += "  movej([";
    for (int j = 0; j < 6; ++j) p += fmt::format("{}{:.17g}", j ? ", " : "", path[k][j]);
    p += fmt::format("], a={:.17g}, v={:.17g})\n", a, v);
  }
  return p + "end\n";
}

MoveResult UrDriver::move(const std::vector<Eigen::VectorXd>& path, const MotionLimits& limits) {
  MoveResult r;
  stop_ = false;
  const auto t0 = Clock::now();
  auto fail = [&](MoveStatus st, std::string msg) {
    r.status = st;
    r.message = std::move(msg);
    r.duration_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return r;
  };
  std::string why;
  UrState s = state();
  // A fresh state, not the one the last move left: the arm may have been moved since.
  if (!wait_state(s, s.packages, opt_.data_timeout_s, why)) return fail(MoveStatus::Error, why);
  r.q_final = s.q;
  if (path.empty()) return fail(MoveStatus::Error, "empty path");
  for (const auto& q : path)
    if (q.size() != 6 || !q.allFinite()) return fail(MoveStatus::Error, "a path point is not 6 finite joint values");
  if (stopped_by_safety(s.safety_mode))
    return fail(MoveStatus::ProtectiveStop,
                fmt::format("the robot is in {} (recover first)", ur_safety_mode_name(s.safety_mode)));
  if (!safety_ok(s.safety_mode) || s.robot_mode != kRobotRunning)
    return fail(MoveStatus::Error, fmt::format("the robot is not ready to move: robot mode {}, safety mode {}",
                                               ur_robot_mode_name(s.robot_mode), ur_safety_mode_name(s.safety_mode)));
  const std::vector<Eigen::VectorXd> rest = exec::remaining_path(path, s.q, opt_.start_tolerance_rad);
  if (rest.empty())
    return fail(MoveStatus::Error,
                fmt::format("the path starts {:.4g} rad from where the robot is and does not pass through it "
                            "(tolerance {:g}): nothing sent, the robot was not moved",
                            (path.front() - s.q).cwiseAbs().maxCoeff(), opt_.start_tolerance_rad));
  if (stop_) return fail(MoveStatus::Stopped, "stop requested before the move: nothing sent");
  if (!send_script(move_program(rest, limits), why)) return fail(MoveStatus::Error, why);
  // From here on every way out but reaching the target stops the program first.
  const std::string stopj = fmt::format("stopj({:.17g})\n", opt_.acceleration_limit_rad_s2);
  auto halt = [&](MoveStatus st, std::string msg) {
    std::string ignored;
    send_script(stopj, ignored);
    return fail(st, std::move(msg) + (st == MoveStatus::ProtectiveStop ? "" : "; stopj sent"));
  };
  const Eigen::VectorXd &target = path.back(), from = s.q;
  const double timeout = opt_.move_timeout_factor * nominal_duration(rest, limits) + 2.0;
  const long start_packages = s.packages;
  bool started = false;  // the program seen running, or the arm seen moving
  for (;;) {
    if (!wait_state(s, s.packages, opt_.data_timeout_s, why)) return halt(MoveStatus::Error, why);
    r.q_final = s.q;
    if (stopped_by_safety(s.safety_mode))
      return fail(MoveStatus::ProtectiveStop, fmt::format("{} during the move (safety mode {})",
                                                          ur_safety_mode_name(s.safety_mode), s.safety_mode));
    if (!safety_ok(s.safety_mode) || s.robot_mode != kRobotRunning)
      return halt(MoveStatus::Error, fmt::format("robot mode {}, safety mode {} during the move",
                                                 ur_robot_mode_name(s.robot_mode), ur_safety_mode_name(s.safety_mode)));
    const bool there = (s.q - target).cwiseAbs().maxCoeff() < opt_.joint_tolerance_rad &&
                       s.qd.cwiseAbs().maxCoeff() < opt_.velocity_tolerance_rad_s;
    started = started || s.runtime_state != kRuntimeStopped || (s.q - from).cwiseAbs().maxCoeff() > 1e-6;
    if (there && s.runtime_state == kRuntimeStopped && s.packages > start_packages + 1) {
      r.status = MoveStatus::Reached;
      r.duration_s = std::chrono::duration<double>(Clock::now() - t0).count();
      return r;
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    if (started) unstarted_ = 0;
    if (!started && elapsed > opt_.program_start_timeout_s) {  // late, or never: stopj replaces it, then a retry
      ++unstarted_;
      return halt(MoveStatus::Timeout,
                  fmt::format("the controller did not run the move program within {:g} s (is it in Remote Control "
                              "mode? a URScript error is shown on the teach pendant)",
                              opt_.program_start_timeout_s));
    }
    if (stop_) return halt(MoveStatus::Stopped, "stop requested");
    if (elapsed > timeout)
      return halt(MoveStatus::Timeout,
                  fmt::format("not at the target after {:.1f} s (timeout {:.1f} s)", elapsed, timeout));
  }
}

void UrDriver::stop() { stop_ = true; }

bool UrDriver::recover(std::string* message) {
  auto say = [&](std::string m) {
    if (message) *message = std::move(m);
  };
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!link_error_.empty()) {
      say("the link to the controller is lost (" + link_error_ + "): resume the campaign to reconnect");
      return false;
    }
  }
  if (unstarted_ >= kUnstartedLimit) {
    say(
        fmt::format("the controller ran none of the last {} move programs: check the teach pendant (Remote Control "
                    "mode, a URScript error, a program running there) and resume the campaign",
                    unstarted_));
    return false;
  }
  UrState s = state();
  if (safety_ok(s.safety_mode) && s.robot_mode == kRobotRunning) {
    say("no fault");
    return true;
  }
  if (!opt_.recover_protective_stops) {
    say(
        fmt::format("robot mode {}, safety mode {}: clear it on the teach pendant and resume the campaign "
                    "(driver.recover_protective_stops lets metrobot unlock protective stops itself)",
                    ur_robot_mode_name(s.robot_mode), ur_safety_mode_name(s.safety_mode)));
    return false;
  }
  if (s.safety_mode != kSafetyProtective && !safety_ok(s.safety_mode)) {
    say(fmt::format("safety mode {}: only a person at the robot can clear it", ur_safety_mode_name(s.safety_mode)));
    return false;
  }
  const auto deadline = deadline_in(opt_.unlock_timeout_s);
  std::string reply, why, last;
  while (ms_left(deadline) > 0) {
    s = state();
    if (s.safety_mode == kSafetyProtective) {
      if (!dashboard("close safety popup", reply, why) || !dashboard("unlock protective stop", reply, why)) {
        say(why);
        return false;
      }
      last = reply;
    } else if (safety_ok(s.safety_mode) && s.robot_mode != kRobotRunning) {
      // Powering on and releasing the brakes move the arm a little: a person at the robot does that.
      say(fmt::format("robot mode {}: power the arm on and release its brakes on the teach pendant, then resume",
                      ur_robot_mode_name(s.robot_mode)));
      return false;
    } else if (safety_ok(s.safety_mode) && s.robot_mode == kRobotRunning) {
      say("unlocked: " + last);
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  say(fmt::format("still robot mode {}, safety mode {} after {:g} s; the dashboard last said '{}'",
                  ur_robot_mode_name(s.robot_mode), ur_safety_mode_name(s.safety_mode), opt_.unlock_timeout_s, last));
  return false;
}

}  // namespace metrobot::dev
