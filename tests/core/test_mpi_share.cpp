// mpi::share: the frequencies of a sweep shared out to ranks by cost (LPT),
// every item to exactly one rank, the same sharing computed on every rank.
#include <algorithm>
#include <numeric>

#include <gtest/gtest.h>

#include "metrobot/core/mpi.hpp"

using namespace metrobot;

TEST(MpiShare, EveryItemToOneRankAndTheLoadsBalanced) {
  std::vector<double> cost;
  for (int i = 0; i < 32; ++i) cost.push_back(1.0 + 100.0 * (i + 1));
  for (int ranks : {1, 2, 3, 5}) {
    std::vector<int> owner(cost.size(), -1);
    std::vector<double> load(size_t(ranks), 0.0);
    for (int r = 0; r < ranks; ++r) {
      const std::vector<int> mine = mpi::share(cost, ranks, r);
      EXPECT_TRUE(std::is_sorted(mine.begin(), mine.end()));
      for (int i : mine) {
        EXPECT_EQ(owner[size_t(i)], -1) << "item " << i << " given twice";
        owner[size_t(i)] = r;
        load[size_t(r)] += cost[size_t(i)];
      }
    }
    EXPECT_EQ(std::count(owner.begin(), owner.end(), -1), 0);
    const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
    const double worst = *std::max_element(load.begin(), load.end());
    // LPT is within 4/3 of the optimum; here, with many small items, within 4 % of the mean.
    EXPECT_LT(worst, 1.04 * total / ranks) << ranks << " ranks";
  }
  // Without MPI (this test is not under mpirun): one process.
  EXPECT_FALSE(mpi::active());
  EXPECT_EQ(mpi::size(), 1);
  EXPECT_EQ(mpi::gather({1.0, 2.0}), std::vector<std::vector<double>>({{1.0, 2.0}}));
}
