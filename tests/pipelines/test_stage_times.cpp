#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>

#include "metrobot/pipelines/stage_times.hpp"

using metrobot::pipelines::StageTimes;

TEST(StageTimes, RecordsStagesInOrderAndAccumulatesARepeatedName) {
  StageTimes t;
  const int r = t.time("scan", [] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return 7;
  });
  EXPECT_EQ(r, 7);
  t.add("campaign", 1.5);
  t.add("scan", 0.25);
  ASSERT_EQ(t.entries().size(), 2u);
  EXPECT_EQ(t.entries()[0].first, "scan");
  EXPECT_EQ(t.entries()[1].first, "campaign");
  EXPECT_GE(t.seconds("scan"), 0.25 + 0.019);
  EXPECT_DOUBLE_EQ(t.seconds("campaign"), 1.5);
  EXPECT_DOUBLE_EQ(t.seconds("never"), 0.0);
  EXPECT_DOUBLE_EQ(t.total_s(), t.seconds("scan") + 1.5);
  const auto j = t.to_json();
  EXPECT_EQ(j.begin().key(), "scan_s");
  EXPECT_DOUBLE_EQ(j["campaign_s"].get<double>(), 1.5);
}

TEST(StageTimes, AStageThatThrowsRecordsNothing) {
  StageTimes t;
  EXPECT_THROW(t.time("bad", []() -> int { throw std::runtime_error("x"); }), std::runtime_error);
  EXPECT_TRUE(t.entries().empty());
  t.time("void", [] {});
  EXPECT_EQ(t.entries().size(), 1u);
}
