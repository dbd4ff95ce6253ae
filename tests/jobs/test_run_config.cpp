// metrobot run's configuration through the config archive: the example
// round-trips, and docs/CONFIG.md lists every key with the default the code
// has (issue 11.6).
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "config_doc.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/jobs/run_job.hpp"

namespace metrobot::jobs {
namespace {

const std::string kSrc = METROBOT_SOURCE_DIR;

using testutil::documented_rows;

std::string strip_quotes(std::string s) {
  s.erase(std::remove(s.begin(), s.end(), '`'), s.end());
  return s;
}

TEST(RunConfigArchive, EveryKeyIsDocumentedWithTheCodesDefault) {
  const auto rows = documented_rows("## `metrobot run CONFIG`");
  const auto keys = config::list_keys<RunConfig>();
  ASSERT_GE(keys.size(), 25u);
  for (const auto& k : keys) {
    auto it = rows.find(k.key);
    ASSERT_NE(it, rows.end()) << "`" << k.key << "` is not documented in docs/CONFIG.md";
    // Empty defaults are resolved at run time and described in words.
    if (!k.value.empty()) EXPECT_EQ(strip_quotes(it->second), k.value) << k.key;
  }
  EXPECT_EQ(rows.size(), keys.size()) << "docs/CONFIG.md documents a key the reader does not accept";
}

TEST(RunConfigArchive, TheExampleRoundTrips) {
  const std::string path = kSrc + "/examples/run-ur10e.yaml";
  const RunConfig c = RunConfig::from_yaml(path);
  EXPECT_EQ(c.robot, "ur10e");
  const std::string text = c.to_yaml();
  const std::string tmp = ::testing::TempDir() + "/run-roundtrip.yaml";
  std::ofstream(tmp) << text;
  const RunConfig r = RunConfig::from_yaml(tmp);
  EXPECT_EQ(r.to_yaml(), text);
  EXPECT_EQ(r.candidates, c.candidates);
  EXPECT_EQ(r.budgets, c.budgets);
  EXPECT_EQ(r.simulation.tracker_noise_m, c.simulation.tracker_noise_m);
  EXPECT_EQ(r.scan_enabled, c.scan_enabled);
}

TEST(RunConfigArchive, UnknownKeysAndValidationErrorsNameTheFile) {
  const std::string tmp = ::testing::TempDir() + "/run-bad.yaml";
  std::ofstream(tmp) << "seed: 3\ncalibration:\n  candidates: 50\n  selct: 10\n";
  try {
    (void)RunConfig::from_yaml(tmp);
    FAIL() << "accepted an unknown key";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "calibration.selct");
    EXPECT_NE(std::string(e.what()).find("select"), std::string::npos) << e.what();
  }
  std::ofstream(tmp) << "calibration:\n  candidates: 50\n  select: 80\n";
  try {
    (void)RunConfig::from_yaml(tmp);
    FAIL() << "accepted select > candidates";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), tmp);
    EXPECT_EQ(e.field(), "calibration.select");
  }
}

}  // namespace
}  // namespace metrobot::jobs
