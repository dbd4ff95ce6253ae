#pragma once
// Private to the acoustics module: rows of a BEM computation on threads.
#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "metrobot/core/progress.hpp"

namespace metrobot::acoustics::detail {

/// fn(row, thread) for rows 0..n-1 on `threads` threads (chunks handed out in
/// order); thread 0 reports to `progress` when given.
template <class RowFn>
void parallel_rows(int n, int threads, const RowFn& fn, Progress* progress) {
  std::atomic<int> next{0}, done{0};
  const int chunk = std::max(1, std::min(64, n / (threads * 16) + 1));
  auto worker = [&](int tid) {
    for (;;) {
      const int r0 = next.fetch_add(chunk);
      if (r0 >= n) break;
      const int r1 = std::min(n, r0 + chunk);
      for (int r = r0; r < r1; ++r) fn(r, tid);
      done.fetch_add(r1 - r0);
      if (tid == 0 && progress) progress->update(done.load());
    }
  };
  threads = std::max(1, threads);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
}

}  // namespace metrobot::acoustics::detail
