#include "metrobot/execution/runner.hpp"

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::exec {

void ExecutionOptions::validate() const {
  if (!(velocity_scaling > 0 && velocity_scaling <= 1))
    throw InputError("", 0, "execution.velocity_scaling", "must be in (0, 1]", fmt::format("{}", velocity_scaling));
  if (!(acceleration_scaling > 0 && acceleration_scaling <= 1))
    throw InputError("", 0, "execution.acceleration_scaling", "must be in (0, 1]",
                     fmt::format("{}", acceleration_scaling));
  if (move_retries < 0) throw InputError("", 0, "execution.move_retries", "must be >= 0", std::to_string(move_retries));
  if (measure_retries < 0)
    throw InputError("", 0, "execution.measure_retries", "must be >= 0", std::to_string(measure_retries));
}

json ExecutionOptions::to_json() const {
  return {{"velocity_scaling", velocity_scaling},
          {"acceleration_scaling", acceleration_scaling},
          {"move_retries", move_retries},
          {"measure_retries", measure_retries},
          {"stop_on_failure", stop_on_failure}};
}

int remove_stale_temp_files(const std::string& dir) {
  int n = 0;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (is_temp_file_name(e.path().filename().string()) && fs::remove(e.path(), ec)) ++n;
  return n;
}

namespace {

/// How close the arm must be to its planned path to go on along it after a stop (rad, max norm).
constexpr double kOnPathTolerance = 1e-3;
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag must be usable from a signal handler");
extern "C" void on_stop_signal(int) { g_stop.store(true); }

bool stop_requested(const RunnerContext& c) { return c.stop_flag && c.stop_flag->load(); }

/// Calls driver.stop() repeatedly while the stop flag is set, so that a move in
/// progress ends promptly (the signal handler itself only sets the flag).
class StopWatcher {
 public:
  StopWatcher(RobotDriver& d, const std::atomic<bool>* flag) : driver_(d), flag_(flag) {
    if (flag_) thread_ = std::thread([this] { loop(); });
  }
  ~StopWatcher() {
    done_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void loop() {
    while (!done_) {
      if (flag_->load()) driver_.stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  RobotDriver& driver_;
  const std::atomic<bool>* flag_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

json vec_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

/// Checks every reported file: a plain relative path inside data_dir, present,
/// and with the SHA-256 recomputed from its content (which fills a missing one).
std::string verify_files(const std::string& data_dir, std::vector<DataFile>& files) {
  if (files.empty()) return "the device reported no data file";
  for (auto& f : files) {
    const fs::path p(f.path);
    if (f.path.empty() || p.is_absolute()) return "data file path must be relative to the data directory: " + f.path;
    for (const auto& part : p)
      if (part == "..") return "data file path leaves the data directory: " + f.path;
    const fs::path full = fs::path(data_dir) / p;
    std::error_code ec;
    if (!fs::is_regular_file(full, ec)) return "data file missing: " + f.path;
    std::string h;
    try {
      h = sha256_file(full.string());
    } catch (const std::exception& e) {
      return e.what();
    }
    if (!f.sha256.empty() && f.sha256 != h)
      return fmt::format("checksum mismatch for {}: device said {}, file has {}", f.path, f.sha256, h);
    f.sha256 = h;
  }
  return "";
}
}  // namespace

const std::atomic<bool>* install_stop_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // the flag is polled; interrupted system calls resume
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return &g_stop;
}

RunSummary run_waypoints(const std::vector<CampaignWaypoint>& waypoints, RobotDriver& driver, MeasurementDevice& device,
                         Journal& journal, const ExecutionOptions& opt, const RunnerContext& ctx) {
  opt.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string data_dir = fs::absolute(fs::path(ctx.journal_dir) / "data").lexically_normal().string();
  fs::create_directories(data_dir);
  std::vector<int> ids;
  for (const auto& w : waypoints) ids.push_back(w.id);
  CampaignState state = replay(journal.events(), ids);
  int done = int(state.measured.size() + state.skipped.size());
  const int total = int(waypoints.size());
  RunSummary sum;
  StopWatcher watcher(driver, ctx.stop_flag);
  const MotionLimits limits{opt.velocity_scaling, opt.acceleration_scaling};
  auto progress = [&] {
    if (ctx.on_progress) ctx.on_progress(done, total);
  };
  bool device_checked = false;
  auto pause = [&](const std::string& why) {
    journal.append("paused", -1, {{"reason", why}});
    sum.paused = true;
  };

  for (const auto& w : waypoints) {
    if (state.done(w.id)) continue;
    if (stop_requested(ctx)) {
      pause("stop requested (signal)");
      break;
    }
    if (!w.reachable) {
      journal.append("skipped", w.id, {{"reason", w.reason}});
      ++sum.skipped, ++done;
      progress();
      continue;
    }
    if (!device_checked) {
      // Before the first motion: a device that cannot measure at all would
      // otherwise send the robot to every waypoint only to fail each one.
      device_checked = true;
      std::string why;
      if (!device.check_ready(&why)) {
        journal.append("paused", -1, {{"reason", "device not ready: " + why}});
        throw InputError("", 0, "device", why + "; the robot was not moved");
      }
    }
    journal.append("planned", w.id, {{"q_rad", vec_json(w.q)}, {"path_points", w.path.size()}});

    // Move, recovering from protective stops / timeouts.
    const std::vector<Eigen::VectorXd> planned = w.path.empty() ? std::vector<Eigen::VectorXd>{w.q} : w.path;
    std::vector<Eigen::VectorXd> path = planned;
    MoveResult mr;
    std::string move_error, driver_lost;
    int attempt = 0;
    for (; attempt <= opt.move_retries; ++attempt) {
      mr = driver.move(path, limits);
      if (mr.status == MoveStatus::Reached || mr.status == MoveStatus::Stopped) break;
      move_error = fmt::format("{}: {}", to_string(mr.status), mr.message);
      spdlog::warn("waypoint {}: move attempt {} ended with {}", w.id, attempt + 1, move_error);
      // A driver that cannot recover (a stop only a person may clear, a controller that stopped answering)
      // would fail every waypoint after this one: the campaign pauses instead, and a resume goes on from here.
      std::string msg;
      if (!driver.recover(&msg)) {
        driver_lost = msg;
        break;
      }
      if (mr.status == MoveStatus::Error) break;
      // The arm stopped somewhere along the planned path: go on along it from there, never straight back to
      // a point it already passed.
      path = remaining_path(planned, driver.joint_state(), kOnPathTolerance);
      if (path.empty()) {
        move_error += "; the arm is no longer on the planned path: not moved again";
        break;
      }
    }
    if (mr.status == MoveStatus::Stopped) {
      pause("stop requested during the move to waypoint " + std::to_string(w.id));
      break;
    }
    if (!driver_lost.empty()) {
      pause("the robot cannot go on after the move to waypoint " + std::to_string(w.id) + ": " + move_error +
            "; recover: " + driver_lost);
      break;
    }
    if (mr.status != MoveStatus::Reached) {
      journal.append("failed", w.id,
                     {{"reason", "move: " + move_error}, {"attempts", attempt + (attempt <= opt.move_retries)}});
      ++sum.failed;
      progress();
      if (opt.stop_on_failure) {
        pause("stop_on_failure: waypoint " + std::to_string(w.id) + " failed");
        break;
      }
      continue;
    }
    journal.append("reached", w.id,
                   {{"q_rad", vec_json(mr.q_final)}, {"move_s", mr.duration_s}, {"attempts", attempt + 1}});

    // Settle, then measure (retrying); the current measurement always
    // completes even if a stop is requested meanwhile.
    std::this_thread::sleep_for(std::chrono::duration<double>(device.settle_time_s()));
    MeasurementRequest req;
    req.campaign_id = ctx.campaign_id;
    req.waypoint_id = w.id;
    req.T_base_tool = w.T_base_tool;
    req.q = mr.q_final;
    req.data_dir = data_dir;
    std::string last_error;
    bool ok = false;
    MeasurementReply reply;
    for (int a = 1; a <= 1 + opt.measure_retries; ++a) {
      req.attempt = a;
      reply = device.measure(req);
      if (reply.status == MeasureStatus::Ok) {
        last_error = verify_files(data_dir, reply.files);
        if (last_error.empty()) {
          ok = true;
          break;
        }
      } else {
        last_error = fmt::format("{}: {}", to_string(reply.status), reply.message);
      }
      spdlog::warn("waypoint {}: measurement attempt {} failed: {}", w.id, a, last_error);
      if (stop_requested(ctx)) break;
      if (reply.status == MeasureStatus::Lost && a <= opt.measure_retries)  // give a peer time to come back
        std::this_thread::sleep_for(std::chrono::milliseconds(500 * a));
    }
    if (!ok && reply.status == MeasureStatus::Lost) {  // the waypoint stays pending: resume measures it
      progress();
      pause(fmt::format("device lost at waypoint {}: {}", w.id, last_error));
      break;
    }
    if (ok) {
      json files = json::array();
      for (const auto& f : reply.files)
        files.push_back(
            {{"path", (fs::path("data") / f.path).lexically_normal().generic_string()}, {"sha256", f.sha256}});
      journal.append("measured", w.id, {{"files", files}, {"attempt", req.attempt}, {"metadata", reply.metadata}});
      ++sum.measured, ++done;
    } else {
      journal.append("failed", w.id, {{"reason", "measure: " + last_error}, {"attempts", req.attempt}});
      ++sum.failed;
      if (opt.stop_on_failure) {
        progress();
        pause("stop_on_failure: waypoint " + std::to_string(w.id) + " failed");
        break;
      }
    }
    progress();
  }
  state = replay(journal.events(), ids);
  sum.remaining = int(state.pending.size() + state.failed.size());
  if (!sum.paused)
    journal.append(
        "finished", -1,
        {{"measured", state.measured.size()}, {"skipped", state.skipped.size()}, {"failed", state.failed.size()}});
  sum.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace metrobot::exec
