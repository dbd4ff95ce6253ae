// The characterize configuration (pipelines/characterize_config.hpp): the
// issue's example file reads as written, unknown keys and bad values name
// file, line and key, and the effective configuration reads back the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "config_doc.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/pipelines/characterize_config.hpp"
#include "metrobot/planning/environment.hpp"

namespace metrobot::pipelines {
namespace {

const char* kIssueExample = R"(characterize:
  id: demo
  seed: 5
robot:
  urdf: panda               # believed model; a calibration folder may be given as calibration: DIR
  tool_link: panda_link8
  # true_urdf: ...          # simulated arm that really moves (default: urdf)
cell: cell.yaml             # the cell without the object (table, stand)
object:                     # simulation only: what the camera and the acoustic field see
  mesh: cabinet.ply         # closed triangle mesh in the object frame
  pose: [0.5, 0.0, 0.35, 0, 0, 0]    # T_base_object at turntable angle 0
  sources: "monopole:0.0,0.02,0.12,1+pointdipole:0.03,-0.04,0.10,0,1,0,0.02"   # object frame, acoustic simulate's grammar
turntable:
  angles_deg: [0, 120, 240]  # about the vertical axis through the object frame's origin; omitted: chosen by the software
acoustics:
  frequencies: "500,1000,2000"
  distance_m: 0.05           # measurement surface offset from the scanned mesh
  resolution_m: 0.03
  sigma_position_m: 0.0002
  sigma_measure: 0.01        # relative, unbiased complex noise
  # probe: pressure | pu
)";

InputError error_of(const std::string& yaml) {
  try {
    CharacterizeConfig::from_yaml_string(yaml, "/tmp/demo.yaml");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << yaml;
  return InputError("", 0, "", "");
}

TEST(CharacterizeConfig, TheIssuesExampleReadsAsWritten) {
  const CharacterizeConfig c = CharacterizeConfig::from_yaml_string(kIssueExample, "/tmp/demo.yaml");
  EXPECT_EQ(c.id, "demo");
  EXPECT_EQ(c.seed, 5u);
  EXPECT_EQ(c.robot, "panda");
  EXPECT_EQ(c.tool_link, "panda_link8");
  EXPECT_EQ(c.cell, "cell.yaml");
  EXPECT_EQ(c.object_mesh, "cabinet.ply");
  EXPECT_TRUE(c.T_base_object().translation().isApprox(Vec3(0.5, 0.0, 0.35)));
  EXPECT_EQ(c.angles_deg, (std::vector<double>{0, 120, 240}));
  EXPECT_EQ(c.frequencies, "500,1000,2000");
  EXPECT_DOUBLE_EQ(c.distance_m, 0.05);
  EXPECT_DOUBLE_EQ(c.resolution_m, 0.03);
  EXPECT_DOUBLE_EQ(c.sigma_position_m, 2e-4);
  EXPECT_DOUBLE_EQ(c.sigma_measure, 0.01);
  EXPECT_EQ(c.probe, AcousticProbe::Pressure);
  EXPECT_DOUBLE_EQ(c.sound_speed_m_s, 343.0);
  EXPECT_DOUBLE_EQ(c.density_kg_m3, 1.2);
}

TEST(CharacterizeConfig, TheEffectiveConfigurationReadsBackTheSame) {
  CharacterizeConfig c = CharacterizeConfig::from_yaml_string(kIssueExample, "/tmp/demo.yaml");
  c.probe = AcousticProbe::Pu;
  c.axis_point = {0.5, 0.0, 0.3};
  const CharacterizeConfig back = CharacterizeConfig::from_yaml_string(c.to_yaml(), "/tmp/demo.yaml");
  EXPECT_EQ(back.to_json(), c.to_json());
  EXPECT_EQ(back.probe, AcousticProbe::Pu);
  EXPECT_EQ(c.to_json()["acoustics"]["probe"], "pu");
}

TEST(CharacterizeConfig, UnknownKeysAndBadValuesNameTheLineAndKey) {
  std::string y = kIssueExample;
  y.replace(y.find("  distance_m:"), 13, "  distanse_m:");
  InputError e = error_of(y);
  EXPECT_EQ(e.field(), "acoustics.distanse_m");
  EXPECT_EQ(e.line(), 17);

  y = std::string(kIssueExample) + "  probe: velocity\n";
  e = error_of(y);
  EXPECT_EQ(e.field(), "acoustics.probe");
  EXPECT_EQ(e.line(), 22);

  y = kIssueExample;
  y.replace(y.find("[0, 120, 240]"), 13, "[120, 240]");
  e = error_of(y);
  EXPECT_EQ(e.field(), "turntable.angles_deg");
  EXPECT_EQ(e.line(), 14);

  y = std::string(kIssueExample) + "  safety_distance_m: 0.06\n";
  e = error_of(y);
  EXPECT_EQ(e.field(), "acoustics.safety_distance_m");
  EXPECT_EQ(e.line(), 22);

  y = kIssueExample;
  y.replace(y.find("0.0002"), 6, ".nan");
  e = error_of(y);
  EXPECT_EQ(e.field(), "acoustics.sigma_position_m");
  EXPECT_EQ(e.line(), 19);

  y = kIssueExample;
  y.replace(y.find("monopole:0.0,0.02,0.12,1"), 24, "monopole:0.0,0.02");
  e = error_of(y);
  EXPECT_EQ(e.field(), "object.sources");
  EXPECT_EQ(e.line(), 12);

  y = kIssueExample;
  y.insert(y.find("acoustics:"), "  axis: [0, 0, 2]\n");
  e = error_of(y);
  EXPECT_EQ(e.field(), "turntable.axis");
  EXPECT_EQ(e.line(), 15);
  EXPECT_EQ(e.file(), "/tmp/demo.yaml");
}

TEST(CharacterizeConfig, TheDefaultObjectSitsOnTheShippedCellsPost) {
  const plan::Environment env =
      plan::Environment::from_yaml_file(std::string(METROBOT_DATA_DIR) + "/cells/turntable.yaml");
  const CharacterizeConfig c;
  const Vec3 seat = c.T_base_object().translation();
  bool found = false;
  for (const auto& o : env.objects)
    if (o.name == "post") {
      found = true;
      const Vec3 top = o.pose * Vec3(0, 0, o.size.y() / 2);  // cylinder (r, length along z) about its centre
      EXPECT_LT((top - seat).norm(), 1e-9) << "post top " << top.transpose() << ", object seat " << seat.transpose();
    }
  EXPECT_TRUE(found);
}

TEST(CharacterizeConfig, EveryKeyIsDocumentedWithTheCodesDefault) {
  const auto rows = testutil::documented_rows("## `characterize CONFIG`");
  const auto keys = config::list_keys<CharacterizeConfig>();
  ASSERT_EQ(keys.size(), 27u);
  for (const auto& k : keys) {
    auto it = rows.find(k.key);
    ASSERT_NE(it, rows.end()) << "`" << k.key << "` is not documented in docs/CONFIG.md";
    std::string documented = it->second;
    documented.erase(std::remove(documented.begin(), documented.end(), '`'), documented.end());
    if (!k.value.empty() && k.value != "[]") {
      EXPECT_EQ(documented, k.value) << k.key;
    }
  }
  EXPECT_EQ(rows.size(), keys.size()) << "docs/CONFIG.md documents a key the reader does not accept";
}

}  // namespace
}  // namespace metrobot::pipelines
