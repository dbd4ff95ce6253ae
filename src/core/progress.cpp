#include "metrobot/core/progress.hpp"

#include <atomic>

#include <spdlog/spdlog.h>

namespace metrobot {
namespace {
std::atomic<bool> g_progress{true};
}

void set_progress_enabled(bool on) { g_progress = on; }
bool progress_enabled() { return g_progress; }

Progress::Progress(std::string what, long total, bool enabled, double min_interval_s)
    : what_(std::move(what)),
      total_(total),
      enabled_(enabled && g_progress),
      interval_(min_interval_s),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::update(long done) {
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  double el = std::chrono::duration<double>(now - start_).count();
  double eta = done > 0 ? el * double(total_ - done) / double(done) : 0.0;
  spdlog::info("{}: {}/{} ({:.0f}%), {:.1f} s elapsed, ~{:.1f} s left", what_, done, total_,
               total_ > 0 ? 100.0 * double(done) / double(total_) : 100.0, el, eta);
}

void Progress::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (el > interval_) spdlog::info("{}: done in {:.1f} s", what_, el);
}

}  // namespace metrobot
