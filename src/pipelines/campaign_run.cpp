#include "metrobot/pipelines/campaign_run.hpp"

#include <unistd.h>
#include <chrono>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/progress.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::pipelines {

namespace {

/// Progress with an honest ETA: the waypoints still to do in this run times
/// the time per waypoint measured in this run (not the share of the whole
/// campaign done in this run, which on a resume counts the earlier runs' work).
class CampaignProgress {
 public:
  CampaignProgress(std::string what, int total, int to_do)
      : what_(std::move(what)), total_(total), to_do_(to_do), t0_(Clock::now()), last_(t0_) {}
  void update(int done) {
    ++processed_;
    if (!progress_enabled()) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < 1.0) return;
    last_ = now;
    const double el = elapsed_s();
    const int left = std::max(0, to_do_ - processed_);
    const double per = el / processed_;
    spdlog::info("{}: {}/{} done ({:.0f}%), {:.1f} s elapsed in this run, ~{:.1f} s left ({} to do at {:.2f} s each)",
                 what_, done, total_, total_ > 0 ? 100.0 * done / total_ : 100.0, el, left * per, left, per);
  }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::string what_;
  int total_, to_do_, processed_ = 0;
  Clock::time_point t0_, last_;
};

}  // namespace

std::string CampaignRunSummary::brief_report() const {
  const auto& s = status;
  std::string out = fmt::format(
      "campaign: {} measured, {} skipped, {} failed, {} pending of {} waypoints (this run: {} measured, {} skipped, "
      "{} failed in {:.1f} s)\n",
      s.measured.size(), s.skipped.size(), s.failed.size(), s.pending.size(), s.total, run.measured, run.skipped,
      run.failed, run.elapsed_s);
  if (exit_status == kCampaignPaused)
    out += fmt::format("paused: continue with `metrobot campaign resume --journal {}`\n", journal_dir);
  else if (exit_status == kCampaignFinishedFailed)
    out += fmt::format(
        "finished with failed waypoints (see `metrobot campaign status --journal {}`; resume retries them)\n",
        journal_dir);
  else
    out += fmt::format("finished: journal and data in {}\n", journal_dir);
  return out;
}

std::string CampaignStatus::brief_report() const {
  const auto& s = state;
  const int done = int(s.measured.size() + s.skipped.size());
  std::string out = fmt::format("campaign {} (journal {}): {} waypoints\n", campaign_id, journal_dir, s.total);
  out += fmt::format("  measured {}, skipped {}, failed {}, pending {} ({:.0f}% done)\n", s.measured.size(),
                     s.skipped.size(), s.failed.size(), s.pending.size(), s.total ? 100.0 * done / s.total : 100.0);
  std::string st = "not started";
  if (s.finished)
    st = s.failed.empty() ? "finished" : "finished with failed waypoints (resume retries them)";
  else if (s.paused)
    st = "paused (run `metrobot campaign resume`)";
  else if (s.runs > 0)
    st = "running, or interrupted by a crash or kill (then run `metrobot campaign resume`)";
  out += fmt::format("  state: {}; {} run(s), {} journal events\n", st, s.runs, events);
  for (const auto& [w, r] : s.skipped) out += fmt::format("  skipped {}: {}\n", w, r);
  for (const auto& [w, r] : s.failed) out += fmt::format("  failed {}: {}\n", w, r);
  return out;
}

CampaignStatus campaign_status(const CampaignRecord& record, const std::vector<exec::JournalEvent>& events,
                               const std::string& journal_dir) {
  CampaignStatus s;
  s.campaign_id = record.campaign_id;
  s.journal_dir = journal_dir;
  s.state = exec::replay(events, record.waypoint_ids);
  s.events = events.size();
  return s;
}

std::vector<exec::CampaignWaypoint> runner_waypoints(const CampaignPlan& plan) {
  std::vector<exec::CampaignWaypoint> out;
  for (const auto& w : plan.waypoints) {
    exec::CampaignWaypoint c;
    c.id = w.id;
    c.reachable = w.reachable;
    c.reason = w.reason;
    c.q = w.q;
    c.T_base_tool = w.T_base_tool;
    c.path = w.path;
    out.push_back(std::move(c));
  }
  return out;
}

CampaignRunSummary execute_campaign(const CampaignConfig& cfg, const CampaignPlan& plan, Hardware& hw,
                                    exec::Journal& journal, const std::string& dir, const std::string& first_event,
                                    const json& run_info, const std::atomic<bool>* stop_flag) {
  if (journal.recovered_bytes() > 0)
    spdlog::warn("journal: removed a torn last event ({} bytes) left by a crash", journal.recovered_bytes());
  const int stale = exec::remove_stale_temp_files((fs::path(dir) / "data").string()) +
                    exec::remove_stale_temp_files(dir);  // e.g. a campaign.json temp from a kill during `run`
  if (stale > 0) spdlog::warn("removed {} partial data file(s) left by a crash", stale);
  const auto waypoints = runner_waypoints(plan);
  json payload = run_info;
  payload.update({{"pid", long(::getpid())},
                  {"driver", hw.driver->name()},
                  {"device", hw.device->name()},
                  {"recovered_bytes", journal.recovered_bytes()},
                  {"removed_temp_files", stale}});
  journal.append(first_event, -1, payload);
  std::vector<int> ids;
  for (const auto& w : waypoints) ids.push_back(w.id);
  const auto before = exec::replay(journal.events(), ids);
  const int to_do = int(before.pending.size() + before.failed.size());
  spdlog::info("campaign {}: {} waypoints, {} measured, {} skipped, {} to do", cfg.id, before.total,
               before.measured.size(), before.skipped.size(), to_do);

  CampaignProgress progress(fmt::format("campaign {}", cfg.id), int(waypoints.size()), to_do);
  exec::RunnerContext ctx;
  ctx.campaign_id = cfg.id;
  ctx.journal_dir = dir;
  ctx.stop_flag = stop_flag;
  ctx.on_progress = [&](int done, int) { progress.update(done); };
  CampaignRunSummary r;
  r.journal_dir = dir;
  r.run = exec::run_waypoints(waypoints, *hw.driver, *hw.device, journal, cfg.execution, ctx);
  r.status = exec::replay(journal.events(), ids);
  if (r.run.paused)
    r.exit_status = kCampaignPaused;
  else if (!r.status.failed.empty())
    r.exit_status = kCampaignFinishedFailed;
  else
    r.exit_status = kCampaignFinished;
  if (r.run.paused)
    spdlog::info("campaign {}: paused after {:.1f} s, {} pending; resume with: metrobot campaign resume --journal {}",
                 cfg.id, progress.elapsed_s(), r.status.pending.size() + r.status.failed.size(), dir);
  else
    spdlog::info("campaign {}: run done in {:.1f} s ({} measured in this run, {} failed)", cfg.id, progress.elapsed_s(),
                 r.run.measured, r.run.failed);
  return r;
}

}  // namespace metrobot::pipelines
