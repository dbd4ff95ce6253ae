// `metrobot scan evaluate` end to end: rendered views of the bunny, outputs, bad input (exit 2).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/objects.hpp"

using namespace metrobot;
using namespace metrobot::scan;
namespace fs = std::filesystem;

namespace {

const std::string kBin = METROBOT_BINARY;
const std::string kBunny = std::string(METROBOT_DATA_DIR) + "/objects/bunny.ply";

struct CliResult {
  int status;
  std::string out;
};

CliResult run(const std::string& args) {
  const auto r = testsupport::run_cli_merged("-q " + args);
  return {r.status, r.out};
}

Iso3 look_at(const Vec3& c, const Vec3& target) {
  Iso3 T = Iso3::Identity();
  const Vec3 z = (target - c).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-9) x = Vec3::UnitX();
  x.normalize();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = c;
  return T;
}

struct Fixture {
  fs::path dir;
  std::string pose = "0.5,0.1,0.2,0,0,0.25881904510252074,0.9659258262890683";  // 30 deg about z
  Iso3 T_base_object = Iso3::Identity();
  std::string cloud, views_csv, views_json;
  size_t points = 0;
};

const Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    x.dir = fs::temp_directory_path() / ("metrobot_scan_cli_" + std::to_string(::getpid()));
    fs::remove_all(x.dir);
    fs::create_directories(x.dir);
    x.T_base_object.translation() = Vec3(0.5, 0.1, 0.2);
    x.T_base_object.linear() = Eigen::AngleAxisd(M_PI / 6, Vec3::UnitZ()).toRotationMatrix();
    const TriMesh bunny = transformed(load_bunny(kBunny), x.T_base_object);
    const MeshBvh bvh(bunny);
    DepthCameraModel cam = DepthCameraModel::d435();
    cam.noise = false;
    TriMesh cloud;
    std::string csv = "x,y,z,qx,qy,qz,qw\n";
    nlohmann::json js = nlohmann::json::array();
    for (int k = 0; k < 4; ++k) {  // ring at latitude pi/4, radius 0.2 m around the object centre
      const double az = 2 * M_PI * k / 4;
      const Vec3 c = x.T_base_object.translation() + 0.2 * Vec3(std::cos(M_PI / 4) * std::cos(az),
                                                                std::cos(M_PI / 4) * std::sin(az), std::sin(M_PI / 4));
      const Iso3 T = look_at(c, x.T_base_object.translation());
      Rng rng(k);
      for (const auto& p : back_project(render(cam, bvh, T, rng)).points_m) cloud.vertices_m.push_back(T * p);
      const Eigen::Quaterniond q(T.linear());
      csv += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", c.x(), c.y(), c.z(), q.x(), q.y(),
                         q.z(), q.w());
      js.push_back(to_rows(T));
    }
    // Keep the test quick: every 4th point.
    TriMesh thin;
    for (size_t i = 0; i < cloud.vertices_m.size(); i += 4) thin.vertices_m.push_back(cloud.vertices_m[i]);
    x.points = thin.vertices_m.size();
    x.cloud = (x.dir / "rec.ply").string();
    write_file_atomic(x.cloud, format_ply(thin));
    x.views_csv = (x.dir / "views.csv").string();
    write_file_atomic(x.views_csv, csv);
    x.views_json = (x.dir / "views.json").string();
    write_file_atomic(x.views_json, nlohmann::json{{"T_base_camera", js}}.dump());
    return x;
  }();
  return f;
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(read_text_file(p.string())); }

}  // namespace

TEST(ScanCli, EvaluatesRenderedBunnyViewsWithTheMask) {
  const Fixture& f = fixture();
  const fs::path out = f.dir / "eval.json";
  const CliResult r = run("scan evaluate --reconstruction " + f.cloud + " --reference bunny --reference-pose " +
                          f.pose + " --views " + f.views_csv + " --samples 20000 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  std::printf("%s", r.out.c_str());
  EXPECT_NE(r.out.find("Chamfer"), std::string::npos);
  const auto j = read_json(out);
  EXPECT_EQ(j["reconstruction"]["points"].get<size_t>(), f.points);
  EXPECT_TRUE(j["mask"]["used"].get<bool>());
  EXPECT_EQ(j["mask"]["views"].get<int>(), 4);
  const double frac = j["mask"]["observed_fraction"].get<double>();
  EXPECT_GT(frac, 0.3);
  EXPECT_LT(frac, 0.95);
  // Noise-free rendering of the reference itself: points on the surface (float depth).
  EXPECT_LT(j["absolute"]["accuracy"]["max_m"].get<double>(), 2e-6);
  EXPECT_EQ(j["absolute"]["fscore"][0]["precision"].get<double>(), 1.0);
  EXPECT_GT(j["absolute"]["fscore"][2]["recall"].get<double>(), 0.97);  // 2 mm
  EXPECT_LT(j["alignment"]["translation_m"].get<double>(), 2e-5);
  EXPECT_EQ(j["seed"].get<int>(), 1);
  // The same views as JSON give the same mask.
  const fs::path out2 = f.dir / "eval2.json";
  const CliResult r2 = run("scan evaluate --reconstruction " + f.cloud + " --reference bunny --reference-pose " +
                           f.pose + " --views " + f.views_json + " --samples 20000 --output " + out2.string());
  ASSERT_EQ(r2.status, 0) << r2.out;
  EXPECT_EQ(read_json(out2)["mask"]["observed_samples"], j["mask"]["observed_samples"]);
  // Without the mask, completeness counts the unseen underside.
  const fs::path out3 = f.dir / "eval3.json";
  ASSERT_EQ(run("scan evaluate --reconstruction " + f.cloud + " --reference bunny --reference-pose " + f.pose +
                " --samples 20000 --no-align --output " + out3.string())
                .status,
            0);
  const auto j3 = read_json(out3);
  EXPECT_FALSE(j3.contains("aligned"));
  EXPECT_LT(j3["absolute"]["fscore"][2]["recall"].get<double>(),
            j["absolute"]["fscore"][2]["recall"].get<double>() - 0.05);
}

TEST(ScanCli, ShiftedReferencePoseShowsInAbsoluteNotInAligned) {
  const Fixture& f = fixture();
  const fs::path out = f.dir / "shift.json";
  // Reference 1.5 mm further along x than where the cloud was rendered.
  const std::string pose = "0.5015,0.1,0.2,0,0,0.25881904510252074,0.9659258262890683";
  const CliResult r = run("scan evaluate --reconstruction " + f.cloud + " --reference bunny --reference-pose " + pose +
                          " --views " + f.views_csv + " --samples 20000 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = read_json(out);
  const auto& T = j["alignment"]["T_reference_reconstruction"];
  std::printf("shifted reference: absolute Chamfer %.4f mm, aligned %.4f mm, recovered t = (%.4f, %.4f, %.4f) mm\n",
              1e3 * j["absolute"]["chamfer_m"].get<double>(), 1e3 * j["aligned"]["chamfer_m"].get<double>(),
              1e3 * T[0][3].get<double>(), 1e3 * T[1][3].get<double>(), 1e3 * T[2][3].get<double>());
  EXPECT_NEAR(T[0][3].get<double>(), 1.5e-3, 0.05e-3);
  EXPECT_NEAR(T[1][3].get<double>(), 0.0, 0.05e-3);
  EXPECT_NEAR(T[2][3].get<double>(), 0.0, 0.05e-3);
  EXPECT_GT(j["absolute"]["chamfer_m"].get<double>(), 0.3e-3);
  EXPECT_LT(j["aligned"]["accuracy"]["mean_m"].get<double>(), 0.02e-3);
  // --size-m rescales the reference: the bunny at 5 cm no longer matches.
  const fs::path out2 = f.dir / "size.json";
  ASSERT_EQ(run("scan evaluate --reconstruction " + f.cloud + " --reference bunny --size-m 0.05 --reference-pose " +
                f.pose + " --samples 5000 --no-align --output " + out2.string())
                .status,
            0);
  const auto j2 = read_json(out2);
  EXPECT_NEAR(j2["reference"]["bounds_max_m"][2].get<double>() - j2["reference"]["bounds_min_m"][2].get<double>(),
              0.5 * 0.0974824, 1e-5);
}

TEST(ScanCli, BadInputExitsWithStatus2AndNamesTheProblem) {
  const Fixture& f = fixture();
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = (f.dir / name).string();
    write_file_atomic(p, text);
    return p;
  };
  const std::string base = " --reference bunny --samples 2000";
  struct Case {
    std::string args, needle;
  };
  const std::string empty = write("empty.ply",
                                  "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                  "property float z\nend_header\n");
  const std::string bad = write("bad.ply",
                                "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                "property float z\nend_header\n0 0 0\n0 oops 0\n");
  const std::string nan = write("nan.ply",
                                "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                "property float z\nend_header\n0 0 0\nnan 0 0\n");
  const std::string flat = write("flat.ply",
                                 "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                 "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                 "end_header\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  const std::string badviews = write("badviews.csv", "x,y,z,qx,qy,qz,qw\n0,0,0.5,0,0,0,2\n");
  const std::vector<Case> cases = {
      {"--reconstruction " + empty + base, "no points"},
      {"--reconstruction " + bad + base, "bad.ply:9: field 'vertex.y': not a number"},
      {"--reconstruction " + nan + base, "nan.ply:9"},
      {"--reconstruction /nonexistent.ply" + base, "not found"},
      {"--reconstruction " + f.cloud + " --reference " + flat, "zero area"},
      {"--reconstruction " + f.cloud + " --reference box:0.1,0.1", "box:SX,SY,SZ"},
      {"--reconstruction " + f.cloud + base + " --reference-pose 0,0,0,0,0,0,2", "quaternion is not unit"},
      {"--reconstruction " + f.cloud + base + " --reference-pose 0,0,0", "7 numbers"},
      {"--reconstruction " + f.cloud + base + " --views " + badviews, "badviews.csv:2"},
      {"--reconstruction " + f.cloud + base + " --camera kinect", "unknown depth camera"},
      {"--reconstruction " + f.cloud + base + " --scale 2 --size-m 0.1", "excludes"},
  };
  for (const auto& c : cases) {
    const CliResult r = run("scan evaluate " + c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
  }
}
