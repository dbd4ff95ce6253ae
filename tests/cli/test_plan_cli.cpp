// `metrobot plan` and `metrobot tool create` through the real binary: outputs
// and bad input (file, line, field, exit status 2, nothing written).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/core/files.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kBin = METROBOT_BINARY;
const std::string kSrc = METROBOT_SOURCE_DIR;

std::pair<int, std::string> run(const std::string& args) {
  const auto r = testsupport::run_cli_merged("-q " + args);
  return {r.status, r.out};
}

fs::path scratch(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("metrobot_plancli_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(PlanCli, RingsInTheExampleCellWritePlanAndPicture) {
  fs::path out = scratch("ok") / "plan";
  auto [st, text] = run("plan --robot panda --cell " + kSrc + "/data/cells/table-wall.yaml --trajectory " + kSrc +
                        "/data/trajectories/rings.yaml --output " + out.string());
  ASSERT_EQ(st, 0) << text;
  auto j = nlohmann::json::parse(metrobot::read_text_file((out / "plan.json").string()));
  EXPECT_EQ(j["total"], 24);
  int reachable = 0;
  for (const auto& w : j["waypoints"]) {
    if (w["reachable"].get<bool>()) {
      ++reachable;
      EXPECT_EQ(w["q"].size(), 7u);
    } else {
      EXPECT_FALSE(w["reason"].get<std::string>().empty());
    }
  }
  EXPECT_EQ(reachable, j["reachable"].get<int>());
  EXPECT_GT(reachable, 12);
  const std::string svg = metrobot::read_text_file((out / "reachability.svg").string());
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("reachable"), std::string::npos);
}

TEST(PlanCli, BadCellsAndTrajectoriesAreExit2WithFileLineField) {
  fs::path d = scratch("bad");
  struct Case {
    std::string cell, traj, must1, must2;
  };
  const std::string good_traj = kSrc + "/data/trajectories/rings.yaml";
  std::ofstream(d / "type.yaml") << "objects:\n  - name: cone\n    type: cone\n    pose: [0, 0, 0, 0, 0, 0]\n";
  std::ofstream(d / "neg.yaml")
      << "objects:\n  - type: box\n    pose: [1, 0, 0, 0, 0, 0]\n    size: [0.1, -0.1, 0.1]\n";
  std::ofstream(d / "mesh.yaml") << "objects:\n  - type: mesh\n    pose: [1, 0, 0, 0, 0, 0]\n    file: missing.stl\n";
  std::ofstream(d / "broken.yaml") << "objects:\n  - type: box\n    pose: [1, 0, 0\n";
  std::ofstream(d / "deg.yaml") << "trajectory:\n  type: rings\n  radius: 0.2\n  count: 8\n  latitudes: [60, 45, 30]\n";
  const Case cases[] = {
      {(d / "type.yaml").string(), good_traj, "type.yaml:3", "objects[0].type"},
      {(d / "neg.yaml").string(), good_traj, "neg.yaml:4", "objects[0].size"},
      {(d / "mesh.yaml").string(), good_traj, "mesh.yaml:4", "objects[0].file"},
      {(d / "broken.yaml").string(), good_traj, "broken.yaml:", "YAML"},
      {kSrc + "/data/cells/table-wall.yaml", (d / "deg.yaml").string(), "deg.yaml:5", "trajectory.latitudes"},
  };
  for (const auto& c : cases) {
    const fs::path out = d / "out";
    auto [st, text] =
        run("plan --robot panda --cell " + c.cell + " --trajectory " + c.traj + " --output " + out.string());
    EXPECT_EQ(st, 2) << text;
    EXPECT_NE(text.find(c.must1), std::string::npos) << text;
    EXPECT_NE(text.find(c.must2), std::string::npos) << text;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(ToolCli, CreateWritesToolAndRobotUrdfAndRejectsBadTcp) {
  fs::path d = scratch("tool");
  {
    std::ofstream f(d / "probe.stl");
    f << "solid p\n";
    const double v[4][3] = {{0, 0, 0}, {0.03, 0, 0}, {0, 0.03, 0}, {0, 0, 0.08}};
    const int t[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
    for (auto& tri : t) {
      f << "facet normal 0 0 0\nouter loop\n";
      for (int k : tri) f << "vertex " << v[k][0] << " " << v[k][1] << " " << v[k][2] << "\n";
      f << "endloop\nendfacet\n";
    }
    f << "endsolid p\n";
  }
  auto [st, text] =
      run("tool create --mesh " + (d / "probe.stl").string() +
          " --tcp 0,0,0.08,0,0,0 --safety-distance 0.005 --mass 0.2 --robot panda --output " + (d / "tool").string());
  ASSERT_EQ(st, 0) << text;
  for (const char* f : {"tool.yaml", "visual.stl", "collision.stl", "panda_with_tool.urdf"})
    EXPECT_TRUE(fs::exists(d / "tool" / f)) << f;
  auto [st2, text2] =
      run("tool create --mesh " + (d / "probe.stl").string() + " --tcp 0,0,0.08 --output " + (d / "tool2").string());
  EXPECT_EQ(st2, 2);
  EXPECT_NE(text2.find("--tcp"), std::string::npos) << text2;
  EXPECT_FALSE(fs::exists(d / "tool2"));
  // Issue 10.9: NaN / inf in the TCP were accepted and written into tool.yaml.
  for (const char* tcp : {"0,0,nan,0,0,0", "0,0,0.08,inf,0,0", "0,0,0.08,0,0,-inf"}) {
    auto [st3, text3] = run("tool create --mesh " + (d / "probe.stl").string() + " --tcp " + tcp + " --output " +
                            (d / "tool3").string());
    EXPECT_EQ(st3, 2) << tcp << ": " << text3;
    EXPECT_NE(text3.find("--tcp"), std::string::npos) << text3;
    EXPECT_NE(text3.find("finite"), std::string::npos) << text3;
    EXPECT_FALSE(fs::exists(d / "tool3"));
  }
  // ... and a tool.yaml edited by hand to hold .nan is refused when loaded.
  const fs::path yaml = d / "tool" / "tool.yaml";
  std::string text4;
  {
    std::ifstream in(yaml);
    text4.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const size_t at = text4.find("tcp: [");
  ASSERT_NE(at, std::string::npos);
  const size_t first = at + 6, comma = text4.find(',', first);
  text4.replace(first, comma - first, ".nan");  // the TCP's x
  {
    std::ofstream out(yaml);
    out << text4;
  }
  auto [st5, text5] = run("plan --robot panda --cell " + kSrc + "/data/cells/table-wall.yaml --trajectory " + kSrc +
                          "/data/trajectories/rings.yaml --tool " + (d / "tool").string());
  EXPECT_EQ(st5, 2) << text4 << text5;
  EXPECT_NE(text5.find("tool.yaml"), std::string::npos) << text5;
}

// Issue 17.16: `--home 0,-45,...` got no degrees hint.
TEST(PlanCli, HomeInDegreesGetsTheHint) {
  auto [st, text] = run("plan --robot panda --cell " + kSrc + "/data/cells/table-wall.yaml --trajectory " + kSrc +
                        "/data/trajectories/rings.yaml --home 0,-45,0,-135,0,90,45");
  EXPECT_EQ(st, 2) << text;
  EXPECT_NE(text.find("--home"), std::string::npos) << text;
  EXPECT_NE(text.find("degrees given?"), std::string::npos) << text;
  auto [st2, text2] = run("plan --robot panda --cell " + kSrc + "/data/cells/table-wall.yaml --trajectory " + kSrc +
                          "/data/trajectories/rings.yaml --home 0,-0.785,0,-2.356,0,1.571,3.5");
  EXPECT_EQ(st2, 2) << text2;  // slightly outside in rad: no degrees hint
  EXPECT_EQ(text2.find("degrees given?"), std::string::npos) << text2;
}
