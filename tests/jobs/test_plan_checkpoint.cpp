// Durable planning (issue 10.8): a `campaign run` killed while planning keeps
// what it planned. plan_campaign() saves every chunk of planned waypoints; a
// later call given them keeps them as they are (never planned again) and
// plans only the rest, from the last reachable target.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "metrobot/jobs/campaign_plan.hpp"
#include "test_util.hpp"

using namespace metrobot;
namespace fs = std::filesystem;

namespace {
struct Killed {};

std::string rings_campaign(const std::string& dir) {
  const std::string cfg = dir + "/c.yaml";
  testutil::spit(cfg,
                 "campaign: {id: rings, seed: 1}\n"
                 "robot: {urdf: panda, tool_link: panda_link8, home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]}\n"
                 "cell: " +
                     std::string(METROBOT_DATA_DIR) +
                     "/cells/table-wall.yaml\n"
                     "trajectory: {type: rings, radius: 0.2, count: 8, latitudes: [1.047, 0.785, 0.524]}\n");
  return cfg;
}
}  // namespace

TEST(CampaignPlanCheckpoint, AnInterruptedPlanGoesOnFromTheSavedWaypoints) {
  const std::string dir = testutil::temp_dir("plancp");
  const std::string cfg = rings_campaign(dir);
  // first run: "killed" right after its first chunk was saved
  pipelines::PlanCheckpoint first;
  first.chunk = 8;
  std::vector<pipelines::PlannedWaypoint> saved;
  first.save = [&](const std::vector<pipelines::PlannedWaypoint>& done) {
    saved = done;
    throw Killed{};
  };
  EXPECT_THROW(jobs::plan_campaign(cfg, &first), Killed);
  ASSERT_EQ(saved.size(), 8u);
  // mark the saved waypoints: planning them again would lose the mark
  for (auto& w : saved) w.reason = "kept from the checkpoint";
  pipelines::PlanCheckpoint second;
  second.chunk = 8;
  second.done = saved;
  int saves = 0;
  second.save = [&](const std::vector<pipelines::PlannedWaypoint>& done) {
    ++saves;
    EXPECT_EQ(done.size(), size_t(8 + 8 * saves));
  };
  const auto plan = jobs::plan_campaign(cfg, &second);
  ASSERT_EQ(plan.waypoints.size(), 24u);
  EXPECT_EQ(saves, 1);  // after waypoints 8-15; the last chunk ends the plan
  Eigen::VectorXd prev = plan.home;
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(plan.waypoints[i].reason, "kept from the checkpoint");
    EXPECT_EQ(plan.waypoints[i].id, saved[i].id);
    if (saved[i].reachable) {
      EXPECT_EQ((plan.waypoints[i].q - saved[i].q).norm(), 0.0);
      prev = saved[i].q;
    }
  }
  int reachable = 0;
  for (int i = 0; i < 24; ++i) {
    EXPECT_EQ(plan.waypoints[i].id, i);
    reachable += plan.waypoints[i].reachable;
  }
  EXPECT_GT(reachable, 12);
  // the first path planned after the kept prefix starts at its last reachable target
  for (int i = 8; i < 24; ++i) {
    if (!plan.waypoints[i].reachable) continue;
    ASSERT_FALSE(plan.waypoints[i].path.empty());
    EXPECT_LT((plan.waypoints[i].path.front() - prev).cwiseAbs().maxCoeff(), 1e-9) << "waypoint " << i;
    break;
  }
  fs::remove_all(dir);
}
