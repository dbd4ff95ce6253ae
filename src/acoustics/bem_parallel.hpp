#pragma once
// Private to the acoustics module: rows of a BEM computation on threads.
#include <algorithm>
#include <atomic>

#include "metrobot/core/parallel.hpp"
#include "metrobot/core/progress.hpp"

namespace metrobot::acoustics::detail {

/// fn(row, thread) for rows 0..n-1 on `threads` threads (core parallel_for:
/// chunks handed out in order); thread 0 reports to `progress` when given.
template <class RowFn>
void parallel_rows(int n, int threads, const RowFn& fn, Progress* progress) {
  std::atomic<int> done{0};
  parallel_for(n, std::max(1, threads), [&](int r, int tid) {
    fn(r, tid);
    const int d = done.fetch_add(1) + 1;
    if (tid == 0 && progress) progress->update(d);
  });
}

}  // namespace metrobot::acoustics::detail
