// The planning configurations on the config archive (issue 11.6): the cell
// YAML, the measurement trajectory and tool.yaml each declare their keys once
// (serialize), so every shipped file reads, writes and reads back to the same
// configuration, the written text is accepted by the strict reader, and an
// unknown key is refused with its file, line and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include <yaml-cpp/yaml.h>

#include "input_error_of.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/planning/environment.hpp"
#include "metrobot/planning/tool.hpp"
#include "metrobot/planning/trajectories.hpp"

using namespace metrobot;
using namespace metrobot::plan;
namespace fs = std::filesystem;

namespace {

const std::string kSrc = METROBOT_SOURCE_DIR;

std::vector<std::string> yaml_files(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

InputError error_of(const std::function<void()>& f) { return testutil::input_error_of(f); }

void expect_same(const TrajectorySpec& a, const TrajectorySpec& b) {
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.center_given, b.center_given);
  EXPECT_EQ(a.center, b.center);
  EXPECT_EQ(a.diameter, b.diameter);
  EXPECT_EQ(a.resolution, b.resolution);
  EXPECT_EQ(a.min_elevation, b.min_elevation);
  EXPECT_EQ(a.latitude, b.latitude);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.latitudes, b.latitudes);
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.end, b.end);
  EXPECT_EQ(a.file, b.file);
  EXPECT_LT((a.mesh_pose.matrix() - b.mesh_pose.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(a.offset, b.offset);
}

/// Spec -> text -> spec: the same spec; the text is stable (unless the mesh
/// pose's RPY, recomputed from the matrix, may move in its last bit).
void expect_round_trip(const TrajectorySpec& s, const std::string& what, bool stable_text = true) {
  SCOPED_TRACE(what);
  const std::string text = s.to_yaml();
  const TrajectorySpec back = TrajectorySpec::from_yaml_string(text, "effective.yaml", "/");
  expect_same(back, s);
  if (stable_text) EXPECT_EQ(back.to_yaml(), text);
}

}  // namespace

TEST(CellConfig, EveryShippedCellReadsWritesAndReadsBackTheSame) {
  const auto files = yaml_files(kSrc + "/data/cells");
  ASSERT_GE(files.size(), 2u);
  for (const auto& path : files) {
    SCOPED_TRACE(path);
    const Environment env = Environment::from_yaml_file(path);
    ASSERT_FALSE(env.objects.empty());
    const std::string text = env.to_yaml();
    const Environment back =
        Environment::from_yaml_string(text, "effective.yaml", fs::path(path).parent_path().string());
    EXPECT_EQ(back.config, env.config) << text;
    EXPECT_EQ(back.to_yaml(), text);
    ASSERT_EQ(back.objects.size(), env.objects.size());
    for (size_t i = 0; i < env.objects.size(); ++i) {
      EXPECT_EQ(back.objects[i].name, env.objects[i].name);
      EXPECT_EQ(back.objects[i].type, env.objects[i].type);
      EXPECT_EQ(back.objects[i].pose.matrix(), env.objects[i].pose.matrix());
      EXPECT_EQ(back.objects[i].size, env.objects[i].size);
      EXPECT_EQ(back.objects[i].allowed_base_contact, env.objects[i].allowed_base_contact);
    }
    EXPECT_EQ(back.studied.defined, env.studied.defined);  // the characterize cell has none: the object is scanned
    EXPECT_EQ(back.studied.pose.matrix(), env.studied.pose.matrix());
    EXPECT_EQ(back.studied.size, env.studied.size);
  }
  // table-wall.yaml by value: the writer keeps what the file says.
  const Environment env = Environment::from_yaml_file(kSrc + "/data/cells/table-wall.yaml");
  EXPECT_EQ(env.config.objects[1].name, "wall");
  EXPECT_EQ(env.config.objects[1].size, (std::vector<double>{1.6, 0.05, 1.3}));
  EXPECT_NE(env.to_yaml().find("size: [1.6, 0.05, 1.3]"), std::string::npos) << env.to_yaml();
}

TEST(CellConfig, AMeshObjectAndACellWithoutStudiedObjectRoundTrip) {
  const fs::path dir = fs::temp_directory_path() / "metrobot_cell_config";
  fs::create_directories(dir);
  write_file_atomic((dir / "tri.stl").string(),
                    "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                    "endloop\nendfacet\nendsolid t\n");
  const std::string text =
      "objects:\n  - type: mesh\n    file: tri.stl\n    pose: [0.5, 0, 0, 0, 0, 0.25]\n    size: [0.001]\n"
      "  - name: floor\n    type: border\n    pose: [0, 0, -0.1, 0, 0, 0]\n    collision: false\n";
  const Environment env = Environment::from_yaml_string(text, "cell.yaml", dir.string());
  ASSERT_EQ(env.objects.size(), 2u);
  EXPECT_EQ(env.objects[0].name, "object0");
  EXPECT_NEAR(mesh_max(env.objects[0].mesh).x(), 0.001, 1e-15);  // scaled
  EXPECT_FALSE(env.studied.defined);
  const std::string out = env.to_yaml();
  EXPECT_EQ(out.find("studied_object"), std::string::npos) << out;  // absent stays absent
  const Environment back = Environment::from_yaml_string(out, "effective.yaml", dir.string());
  EXPECT_EQ(back.config, env.config) << out;
  EXPECT_FALSE(back.studied.defined);
  EXPECT_FALSE(back.objects[1].collision);
  EXPECT_EQ(back.objects[0].file, (dir / "tri.stl").string());
  fs::remove_all(dir);
}

TEST(CellConfig, UnknownKeysAreRefusedWithTheirLineAndTheKeysAreListed) {
  InputError e = error_of([] {
    Environment::from_yaml_string("objects: []\nstudied_objects:\n  pose: [0, 0, 0, 0, 0, 0]\n", "cell.yaml");
  });
  EXPECT_EQ(e.file(), "cell.yaml");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "studied_objects");
  EXPECT_NE(e.message().find("did you mean 'studied_object'"), std::string::npos) << e.message();
  e = error_of(
      [] { Environment::from_yaml_string("studied_object:\n  pose: [0, 0, 0, 0, 0, 0]\n  sise: [1]\n", "cell.yaml"); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "studied_object.sise");
  e = error_of([] {
    Environment::from_yaml_string(
        "objects:\n  - type: sphere\n    pose: [0, 0, 0, 0, 0, 0]\n    size: [0.1]\n"
        "  - type: box\n    pose: [0, 0, 0, 0, 0, 0]\n    size: [1, 1, 1]\n"
        "    allowed_base_contakt: true\n",
        "cell.yaml");
  });
  EXPECT_EQ(e.line(), 8);
  EXPECT_EQ(e.field(), "objects[1].allowed_base_contakt");
  // Checks after the reader keep their messages and lines.
  e = error_of([] { Environment::from_yaml_string("objects:\n  - pose: [0, 0, 0, 0, 0, 0]\n", "cell.yaml"); });
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "objects[0].type");
  EXPECT_EQ(e.message(), "missing (box, sphere, cylinder, mesh, border)");
  e = error_of([] { Environment::from_yaml_string("studied_object:\n  size: [1]\n", "cell.yaml"); });
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "studied_object.pose");
  e = error_of(
      [] { Environment::from_yaml_string("objects:\n  - type: box\n    pose: [0, 0, 0, 0, 0, 0]\n", "cell.yaml"); });
  EXPECT_EQ(e.message(), "a box needs 3 size value(s)");
  EXPECT_EQ(e.line(), 2);
  std::vector<std::string> keys;
  for (const auto& k : config::list_keys<CellConfig>()) keys.push_back(k.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"objects[].name", "objects[].type", "objects[].pose", "objects[].size",
                                            "objects[].file", "objects[].collision", "objects[].allowed_base_contact",
                                            "studied_object.pose", "studied_object.size"}));
}

TEST(TrajectoryConfig, EveryShippedTrajectoryAndExampleTrajectoryRoundTrips) {
  const auto files = yaml_files(kSrc + "/data/trajectories");
  ASSERT_GE(files.size(), 2u);
  for (const auto& path : files) expect_round_trip(TrajectorySpec::from_yaml_file(path), path);
  // The examples' `trajectory:` sections of the standard types (the others:
  // joints, acoustic_mesh, the scan's ring are their own readers').
  int examples = 0;
  for (const auto& path : yaml_files(kSrc + "/examples")) {
    const YAML::Node t = YAML::LoadFile(path)["trajectory"];
    if (!t || !t["type"]) continue;
    const std::string type = t["type"].as<std::string>();
    if (type != "sphere" && type != "circle" && type != "line" && type != "rings" && type != "mesh") continue;
    expect_round_trip(TrajectorySpec::from_yaml_file(path), path);
    ++examples;
  }
  EXPECT_GE(examples, 2);  // campaign-sphere.yaml, campaign-depth-camera.yaml
  // Every key set away from its default.
  TrajectorySpec s;
  s.type = "mesh";
  s.center_given = true;
  s.center = Vec3(0.1, 0.2, 0.3);
  s.diameter = 0.7;
  s.resolution = 0.1 + 0.2;
  s.min_elevation = -0.5;
  s.latitude = 0.25;
  s.radius = 0.3;
  s.count = 7;
  s.latitudes = {1.0471975511965976, -0.5};
  s.start = Vec3(1, 2, 3);
  s.end = Vec3(-1, 0.5, 2);
  s.file = "/meshes/part.stl";
  s.mesh_pose = make_transform(Vec3(0.5, 0, 0.25), Vec3(0.5, -0.25, 1.0));
  s.offset = 0.02;
  expect_round_trip(s, "every key", false);
  // The bare mapping (no `trajectory:` section) reads the same.
  const TrajectorySpec bare = TrajectorySpec::from_yaml_string("type: circle\nradius: 0.3\n", "t.yaml");
  EXPECT_EQ(bare.radius, 0.3);
  EXPECT_FALSE(bare.center_given);
}

TEST(TrajectoryConfig, UnknownKeysAndBadShapesNameTheKeyAndLine) {
  InputError e =
      error_of([] { TrajectorySpec::from_yaml_string("trajectory:\n  type: sphere\n  diameterr: 0.5\n", "t.yaml"); });
  EXPECT_EQ(e.file(), "t.yaml");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "trajectory.diameterr");
  EXPECT_NE(e.message().find("did you mean 'diameter'"), std::string::npos) << e.message();
  e = error_of([] { TrajectorySpec::from_yaml_string("type: sphere\n\ncolour: red\n", "t.yaml"); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "colour");
  // Other sections of a campaign file are other readers'.
  EXPECT_NO_THROW(TrajectorySpec::from_yaml_string("campaign: {id: x}\ntrajectory:\n  type: sphere\n", "c.yaml"));
  e = error_of([] { TrajectorySpec::from_yaml_string("trajectory:\n  type: line\n  start: [0, 1]\n", "t.yaml"); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "trajectory.start");
  EXPECT_EQ(e.message(), "expected [x, y, z] (m)");
  e = error_of([] { TrajectorySpec::from_yaml_string("trajectory:\n  type: rings\n  count: 0\n", "t.yaml"); });
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "trajectory.count");
  EXPECT_EQ(e.message(), "must be a positive integer");
  e = error_of([] { TrajectorySpec::from_yaml_string("trajectory:\n  radius: 1\n", "t.yaml"); });
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "trajectory.type");
  EXPECT_EQ(e.message(), "missing (sphere, circle, line, rings, mesh)");
  e = error_of([] {
    TrajectorySpec::from_yaml_string("trajectory:\n  type: mesh\n  file: m.stl\n  pose: [0, 0, 0]\n", "t.yaml");
  });
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "trajectory.pose");
}

TEST(ToolConfig, TheWrittenToolYamlReadsBackAndUnknownKeysAreRefused) {
  ToolDescription t;
  t.name = "probe";
  t.T_flange_tcp = make_transform(Vec3(0.01, 0, 0.06), Vec3(0.5, -0.25, 1.0));
  t.safety_distance_m = 0.005;
  t.mass_kg = 0.3;
  const std::string text = t.yaml();
  const ToolConfig c = ToolDescription::read_config(text, "tool.yaml");
  EXPECT_EQ(c, t.config()) << text;
  EXPECT_EQ(c.visual, "visual.stl");
  EXPECT_EQ(c.collision, "collision.stl");
  EXPECT_EQ(c.tcp[2], 0.06);
  EXPECT_EQ(c.mass, 0.3);
  const InputError e = error_of([&] { ToolDescription::read_config(text + "colour: red\n", "tool.yaml"); });
  EXPECT_EQ(e.file(), "tool.yaml");
  EXPECT_EQ(e.line(), 8);  // the comment line, six keys, then the unknown one
  EXPECT_EQ(e.field(), "colour");
  const auto field_of = [](const std::string& yaml) {
    try {
      ToolDescription::read_config(yaml, "tool.yaml");
    } catch (const InputError& e) {
      return e.field() + ":" + std::to_string(e.line()) + " " + e.message();
    }
    return std::string("(no error)");
  };
  const std::string keys = "name: p\nvisual: v.stl\ncollision: c.stl\n";
  EXPECT_EQ(field_of(keys + "tcp: [0, 0, 0, 0, 0, 0]\nsafety_distance: 0.6\nmass: 1\n"),
            "safety_distance:5 must be in [0, 0.5)");
  EXPECT_EQ(field_of(keys + "tcp: [0, 0, 0]\nsafety_distance: 0.1\nmass: 1\n"), "tcp:4 expected 6 numbers");
  EXPECT_EQ(field_of(keys + "tcp: [0, 0, 0, 0, 0, 0]\nsafety_distance: 0.1\n"), "mass:1 missing");
  EXPECT_EQ(field_of("[1, 2]\n").substr(0, 3), ":1 ");
}
