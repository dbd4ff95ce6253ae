// core/parallel.hpp: every index runs exactly once whatever the threads, and
// an exception in a worker reaches the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "metrobot/core/parallel.hpp"

namespace metrobot {
namespace {

TEST(ParallelFor, EveryIndexRunsOnceOnAnyNumberOfThreads) {
  for (int threads : {1, 2, 3, 0}) {
    for (int n : {0, 1, 7, 1000}) {
      std::vector<std::atomic<int>> hits(static_cast<size_t>(n));
      std::atomic<int> max_tid{0};
      parallel_for(n, threads, [&](int i, int tid) {
        hits[size_t(i)].fetch_add(1);
        int m = max_tid.load();
        while (tid > m && !max_tid.compare_exchange_weak(m, tid)) {
        }
      });
      for (int i = 0; i < n; ++i) EXPECT_EQ(hits[size_t(i)].load(), 1) << "n " << n << " threads " << threads;
      if (threads > 0) EXPECT_LT(max_tid.load(), threads);
    }
  }
}

TEST(ParallelFor, AWorkersExceptionIsRethrownToTheCaller) {
  EXPECT_THROW(parallel_for(500, 2,
                            [](int i, int) {
                              if (i == 321) throw std::runtime_error("item 321");
                            }),
               std::runtime_error);
}

}  // namespace
}  // namespace metrobot
