// `scan run`'s configuration through the config archive: strict reading with
// file:line, named choices with suggestions, the example round-trips, and
// docs/CONFIG.md lists every key with the code's default.
#include <algorithm>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "config_doc.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/pipelines/scan_config.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;

namespace {

const std::string kSrc = METROBOT_SOURCE_DIR;

std::string slurp(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

ScanRunConfig read(const std::string& text) {
  const std::string path = ::testing::TempDir() + "/scan-config-test.yaml";
  std::ofstream(path) << text;
  return ScanRunConfig::from_yaml_node(load_yaml_file(path), path);
}

}  // namespace

TEST(ScanRunConfigArchive, EveryKeyIsDocumentedWithTheCodesDefault) {
  const auto rows = testutil::documented_rows("## `scan run CONFIG`");
  const auto keys = config::list_keys<ScanRunConfig>();
  ASSERT_EQ(keys.size(), 41u);
  for (const auto& k : keys) {
    auto it = rows.find(k.key);
    ASSERT_NE(it, rows.end()) << "`" << k.key << "` is not documented in docs/CONFIG.md";
    std::string documented = it->second;
    documented.erase(std::remove(documented.begin(), documented.end(), '`'), documented.end());
    if (k.key.find("prior_sigma") != std::string::npos) {
      EXPECT_EQ(documented, "automatic") << k.key;  // absent: derived from the noise (priors_given)
    } else if (!k.value.empty()) {
      EXPECT_EQ(documented, k.value) << k.key;
    }
  }
  EXPECT_EQ(rows.size(), keys.size()) << "docs/CONFIG.md documents a key the reader does not accept";
}

TEST(ScanRunConfigArchive, TheExampleRoundTripsThroughTheEffectiveConfiguration) {
  const std::string path = kSrc + "/examples/scan-bunny.yaml";
  const ScanRunConfig c = ScanRunConfig::from_yaml_node(load_yaml_file(path), path);
  EXPECT_EQ(c.id, "scan-bunny");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.reconstruction.seed, 7u);
  EXPECT_EQ(c.trajectory, ScanTrajectory::Ring);
  EXPECT_EQ(c.placement, ScanPlacement::Runner);
  EXPECT_DOUBLE_EQ(c.latitude_rad, 0.7853981634);
  EXPECT_FALSE(c.priors_given);
  const ScanRunConfig r = read(c.to_yaml());
  EXPECT_EQ(r.to_yaml(), c.to_yaml());
  ScanRunConfig expected = c;
  expected.source = r.source;
  expected.id = c.id;
  EXPECT_EQ(r.to_json(), expected.to_json());
  EXPECT_FALSE(r.priors_given);  // absent priors stay absent (derived from the noise)
  ScanRunConfig g = c;
  g.priors_given = true;
  g.reconstruction.registration.prior_sigma_translation_m = 3e-3;
  const ScanRunConfig rg = read(g.to_yaml());
  EXPECT_TRUE(rg.priors_given);
  EXPECT_EQ(rg.reconstruction.registration.prior_sigma_translation_m, 3e-3);
}

TEST(ScanRunConfigArchive, UnknownKeysWrongValuesAndBadNamesNameTheFileLineAndKey) {
  try {
    (void)read("scan:\n  seed: 3\ncamera:\n  modle: d435\n");
    FAIL() << "accepted an unknown key";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "camera.modle");
    EXPECT_NE(std::string(e.what()).find("model"), std::string::npos) << e.what();
  }
  try {
    (void)read("scan:\n  seed: 3\ntrajectory:\n  count: 4\n  type: half_sphere\n");
    FAIL() << "accepted an unknown trajectory";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 5);
    EXPECT_EQ(e.field(), "trajectory.type");
    EXPECT_NE(std::string(e.what()).find("did you mean 'half-sphere'"), std::string::npos) << e.what();
  }
  try {
    (void)read("object:\n  pose: [0.4, 0, 0.1]\n");
    FAIL() << "accepted a 3-number pose";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.field(), "object.pose");
  }
  try {
    (void)read("robot:\n  placement: direct\n  true_urdf: true.urdf\n");
    FAIL() << "accepted a true robot without the runner";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "robot.true_urdf");
  }
  const ScanRunConfig p = read("reconstruction:\n  prior_sigma_rotation_rad: 0.01\n");
  EXPECT_TRUE(p.priors_given);
  EXPECT_EQ(p.reconstruction.registration.prior_sigma_rotation_rad, 0.01);
}

TEST(ScanChoices, NamesRoundTripAndAnUnknownNameIsRefusedWithTheList) {
  for (auto t : {ScanTrajectory::Ring, ScanTrajectory::HalfSphere})
    EXPECT_EQ(scan_trajectory_from_string(to_string(t)), t);
  for (auto p : {ScanPlacement::Runner, ScanPlacement::Direct}) EXPECT_EQ(scan_placement_from_string(to_string(p)), p);
  try {
    (void)scan_placement_from_string("runer");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robot.placement");
    EXPECT_NE(std::string(e.what()).find("runner or direct"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did you mean 'runner'"), std::string::npos) << e.what();
  }
}
