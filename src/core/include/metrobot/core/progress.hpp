#pragma once
// Progress for long work: a line on stderr at most every `min_interval_s`
// seconds (and at the end), silent when disabled.
#include <chrono>
#include <string>

namespace metrobot {

class Progress {
 public:
  Progress(std::string what, long total, bool enabled = true, double min_interval_s = 1.0);
  void update(long done);
  void finish();

 private:
  std::string what_;
  long total_;
  bool enabled_;
  double interval_;
  std::chrono::steady_clock::time_point start_, last_;
  bool finished_ = false;
};

/// Global verbosity switch for progress lines (the CLI sets it from --quiet).
void set_progress_enabled(bool on);
bool progress_enabled();

}  // namespace metrobot
