#pragma once
// fn(i, thread) for i in [0, n) on `threads` threads, chunks handed out in
// order (dynamic: uneven items balance). Deterministic results need fn(i) to
// depend on i only (its own seeded stream, no shared accumulation).
#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace metrobot {

/// `threads` <= 0: the machine's hardware concurrency. An exception thrown by
/// fn is rethrown on the caller's thread after every worker stopped.
template <class Fn>
void parallel_for(int n, int threads, const Fn& fn) {
  if (threads <= 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, n));
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  const int chunk = std::max(1, std::min(64, n / (threads * 16) + 1));
  auto worker = [&](int tid) {
    try {
      for (;;) {
        if (failed.load()) break;
        const int i0 = next.fetch_add(chunk);
        if (i0 >= n) break;
        for (int i = i0; i < std::min(n, i0 + chunk); ++i) fn(i, tid);
      }
    } catch (...) {
      if (!failed.exchange(true)) error = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace metrobot
