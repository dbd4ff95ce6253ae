// Covering a closed surface from turntable set-ups: the turntable's rotation,
// and the set-up choice and assignment on an analytic reachability (a point
// is reachable when the table has turned it within 50 degrees of the arm's
// side), where the optimum is known.
#include <cmath>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/planning/coverage.hpp"

using namespace metrobot;
using namespace metrobot::plan;

namespace {

double deg(double d) { return d * M_PI / 180.0; }

/// 360 points one degree apart on a ring about the axis; at angle theta a
/// point at azimuth phi sits at phi + theta and is reachable within 50 deg of 0.
ReachAtAngle ring_reach(int* calls = nullptr) {
  return [calls](double theta) {
    if (calls) ++*calls;
    std::vector<WaypointResult> r(360);
    for (int i = 0; i < 360; ++i) {
      const double az = std::remainder(deg(i) + theta, 2 * M_PI);
      r[size_t(i)].id = i;
      if (std::abs(az) <= deg(50) + 1e-9) {
        r[size_t(i)].verdict = Verdict::Reachable;
        r[size_t(i)].clearance_m = std::cos(az);
      } else {
        r[size_t(i)].verdict = Verdict::OutOfReach;
        r[size_t(i)].reason = "out of reach: behind the object";
      }
    }
    return r;
  };
}

std::vector<double> every_30_degrees() {
  std::vector<double> a;
  for (int d = 0; d < 360; d += 30) a.push_back(deg(d));
  return a;
}

}  // namespace

TEST(Turntable, TurnsPointsAboutAnOffsetAxis) {
  Turntable t;
  t.axis_point_m = Vec3(0.5, 0.0, 0.3);
  const Vec3 p = t.rotation(deg(90)) * Vec3(0.6, 0.0, 0.4);
  EXPECT_NEAR((p - Vec3(0.5, 0.1, 0.4)).norm(), 0, 1e-12);
  EXPECT_NEAR((t.rotation(deg(120)) * t.rotation(deg(240)) * Vec3(0.7, 0.2, 0.1) - Vec3(0.7, 0.2, 0.1)).norm(), 0,
              1e-12);
  t.axis = Vec3(0, 0, 2);
  EXPECT_THROW(t.validate(), InputError);
}

// Each set-up reaches a 101-degree arc: four set-ups 90 degrees apart cover
// the ring (a greedy choice would take 0, 120, 240 and then cover only 322),
// three cannot (303 of 360 at best), and every point goes to the set-up that
// faces it best.
TEST(Coverage, TheChoiceCoversTheRingWithFourSetups) {
  int calls = 0;
  CoverageOptions o;
  const CoveragePlan p = plan_coverage(360, every_30_degrees(), ring_reach(&calls), o);
  EXPECT_EQ(calls, 12);
  EXPECT_EQ(p.setups.size(), 4u);
  EXPECT_EQ(p.covered, 360);
  EXPECT_DOUBLE_EQ(p.coverage, 1.0);
  EXPECT_EQ(p.coverable, 360);
  int sum = 0;
  for (int n : p.points_per_setup) sum += n;
  EXPECT_EQ(sum, 360);
  for (int i = 0; i < 360; ++i) {
    const double theta = p.candidate_angles_rad[size_t(p.setups[size_t(p.setup_of_point[size_t(i)])])];
    double best = 1e9;
    for (int s : p.setups)
      best = std::min(best, std::abs(std::remainder(deg(i) + p.candidate_angles_rad[size_t(s)], 2 * M_PI)));
    EXPECT_NEAR(std::abs(std::remainder(deg(i) + theta, 2 * M_PI)), best, 1e-12) << i;
  }
  o.max_setups = 3;
  const CoveragePlan q = plan_coverage(360, every_30_degrees(), ring_reach(), o);
  EXPECT_EQ(q.setups.size(), 3u);
  EXPECT_EQ(q.covered, 303);
  EXPECT_EQ(q.coverable, 360);
  int unreached = 0;
  for (int i = 0; i < 360; ++i)
    if (q.setup_of_point[size_t(i)] < 0) {
      ++unreached;
      EXPECT_NE(q.reason_unreachable[size_t(i)].find("reachable (set-up not chosen)"), std::string::npos);
    }
  EXPECT_EQ(unreached, 57);
}

// Configured angles are all used, in order; a point reachable from none is
// reported with the reason at every angle.
TEST(Coverage, ConfiguredAnglesAndUnreachablePoints) {
  auto reach = [](double theta) {
    auto r = ring_reach()(theta);
    r[7].verdict = Verdict::Collision;
    r[7].reason = "collision: link panda_link7 / object";
    return r;
  };
  const std::vector<double> angles = {0, deg(120), deg(240)};
  const CoveragePlan p = plan_coverage(360, angles, reach, CoverageOptions{}, true);
  ASSERT_EQ(p.setups, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(p.setup_of_point[7], -1);
  EXPECT_EQ(p.reason_unreachable[7],
            "angle 0 deg: collision: link panda_link7 / object; angle 120 deg: collision: link panda_link7 / object; "
            "angle 240 deg: collision: link panda_link7 / object");
  // Three 101-degree arcs 120 degrees apart: 303 points minus the blocked one.
  EXPECT_EQ(p.covered, 302);
  EXPECT_NEAR(p.coverage, 302.0 / 360.0, 1e-12);
}
