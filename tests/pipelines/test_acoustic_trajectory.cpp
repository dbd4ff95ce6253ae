// The acoustic_mesh trajectory: its keys (config archive) and its poses.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "config_doc.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/acoustic_trajectory.hpp"

namespace metrobot::pipelines {
namespace {

using namespace metrobot::acoustics;

TEST(AcousticTrajectoryConfig, EveryKeyIsDocumentedWithTheCodesDefault) {
  const auto rows = testutil::documented_rows("`trajectory: {type: acoustic_mesh}`:", "trajectory.");
  const auto keys = config::list_keys<AcousticMeshTrajectoryConfig>();
  ASSERT_EQ(keys.size(), 6u);
  for (const auto& k : keys) {
    if (k.key == "trajectory.type") continue;  // the selector, documented with the campaign's trajectory row
    auto it = rows.find(k.key);
    ASSERT_NE(it, rows.end()) << "`" << k.key << "` is not documented in docs/CONFIG.md";
    std::string d = it->second;
    d.erase(std::remove(d.begin(), d.end(), '`'), d.end());
    if (!k.value.empty() && k.value != "[]") EXPECT_EQ(d, k.value) << k.key;  // empty: resolved at run time
  }
  EXPECT_EQ(rows.size() + 1, keys.size());
}

TEST(AcousticTrajectoryConfig, UnknownKeysNameTheFileAndLine) {
  YAML::Node doc;
  doc["trajectory"] = YAML::Load("type: acoustic_mesh\ndiameter: 0.4\nresolutoin: 0.05\n");
  try {
    (void)config::read_config<AcousticMeshTrajectoryConfig>(doc, "c.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "c.yaml");
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "trajectory.resolutoin");
  }
  doc["trajectory"] = YAML::Load("type: acoustic_mesh\ncenter: [0.5, 0, 0.3]\nelements: P1\n");
  const auto c = config::read_config<AcousticMeshTrajectoryConfig>(doc, "c.yaml");
  EXPECT_EQ(c.center, (std::vector<double>{0.5, 0, 0.3}));
  EXPECT_EQ(c.elements, "P1");
  EXPECT_EQ(c.diameter, 0.5);  // absent: the default
}

TEST(AcousticTrajectoryStage, OnePoseAlongTheInwardNormalPerPoint) {
  const Vec3 c(0.4, -0.1, 0.3);
  const AcousticTrajectory a = acoustic_sphere_trajectory(0.5, 0.1, c, ElementKind::P1);
  ASSERT_EQ(a.poses.size(), a.mesh.vertices_m.size());
  EXPECT_EQ(a.summary["points"].get<size_t>(), a.poses.size());
  EXPECT_EQ(a.summary["elements"], "P1");
  for (size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i].id, static_cast<int>(i));
    const Vec3 p = a.poses[i].T_base_sensor.translation();
    EXPECT_NEAR((p - c).norm(), 0.25, 1e-9);
    const Vec3 z = a.poses[i].T_base_sensor.linear().col(2);
    EXPECT_NEAR(z.dot((c - p).normalized()), 1.0, 1e-9);  // z toward the centre
  }
  const int nu = a.summary["sphere"]["frequency"].get<int>();
  EXPECT_EQ(a.mesh.vertices_m.size(), static_cast<size_t>(10 * nu * nu + 2));
  try {
    (void)acoustic_sphere_trajectory(-1, 0.1, c, ElementKind::P0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "diameter_m");
  }
  const AcousticTrajectory m = acoustic_mesh_trajectory(a.mesh, "s.msh", ElementKind::P0);
  EXPECT_EQ(m.poses.size(), a.mesh.triangles.size());
  EXPECT_EQ(m.summary["mesh"], "s.msh");
}

}  // namespace
}  // namespace metrobot::pipelines
