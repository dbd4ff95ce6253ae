#pragma once
// Wall-clock timing of stages (steady clock, seconds).
#include <chrono>

namespace metrobot {

/// Seconds elapsed since `t0` on the steady clock.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace metrobot
