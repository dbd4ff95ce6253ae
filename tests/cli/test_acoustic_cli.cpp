// Mesh -> simulate -> CSV round trips through the jobs and through the CLI.
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/acoustic_jobs.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) { return testsupport::scratch_dir("acoustic", name); }
int run(const std::string& args, std::string* err = nullptr) { return testsupport::run_quiet(args, err); }

// Noise-free pressures in the CSV equal the analytic field at the points.
void check_noise_free(const std::string& csv, const std::string& spec, size_t points, size_t nfreq) {
  const auto rows = read_measurements_csv(csv);
  ASSERT_EQ(rows.size(), points * nfreq);
  const auto src = parse_source_spec(spec);
  for (const auto& r : rows) {
    const cd p = pressure(src, r.x_m, r.frequency_hz, Medium{});
    EXPECT_LT(std::abs(r.pressure_pa - p), 1e-14 * std::abs(p) + 1e-300);
  }
}
}  // namespace

TEST(AcousticJobs, MeshThenSimulateRoundTrip) {
  const fs::path d = scratch("jobs");
  jobs::AcousticMeshSphereJob mj;
  mj.diameter_m = 0.5;
  mj.resolution_m = 0.05;
  mj.elements = "P0";
  mj.center = "0.1,0,0.4";
  mj.output = (d / "sphere.msh").string();
  const auto mjson = jobs::run_acoustic_mesh_sphere(mj).to_json();
  EXPECT_EQ(mjson["triangles"].get<int>(), 720);
  const auto pts = parse_targets_csv(read_text_file(mj.output + ".points.csv"), "points");
  ASSERT_EQ(pts.size(), 720u);
  for (const auto& p : pts) EXPECT_NEAR((p - Vec3(0.1, 0, 0.4)).norm(), 0.25, 1e-12);

  jobs::AcousticSimulateJob sj;
  sj.mesh = mj.output;
  sj.elements = "P0";
  sj.source = "monopole:0.12,0.01,0.41,2+pointdipole:0.1,0,0.4,0,0,1,0.01";
  sj.frequencies = "500,1000";
  sj.output = (d / "meas.csv").string();
  const auto sjson = jobs::run_acoustic_simulate(sj).to_json();
  EXPECT_EQ(sjson["rows"].get<int>(), 1440);
  check_noise_free(sj.output, sj.source, 720, 2);
  // Rows follow the points file (visiting order), point-major.
  const auto rows = read_measurements_csv(sj.output);
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(rows[2 * i].x_m, pts[i]);
    EXPECT_EQ(rows[2 * i].frequency_hz, 500);
    EXPECT_EQ(rows[2 * i + 1].frequency_hz, 1000);
  }
  const auto side = nlohmann::json::parse(read_text_file((d / "meas.json").string()));
  EXPECT_EQ(side["source"], sj.source);
  EXPECT_EQ(side["seed"], 1);
  EXPECT_NE(side["convention"].get<std::string>().find("+i omega t"), std::string::npos);

  // Noisy run: seeded (same seed -> same file), noise of the requested size.
  sj.sigma_measure = 0.05;
  sj.sigma_position_m = 0.0;
  sj.seed = 42;
  jobs::run_acoustic_simulate(sj);
  const std::string a = read_text_file(sj.output);
  jobs::run_acoustic_simulate(sj);
  EXPECT_EQ(a, read_text_file(sj.output));
  const auto noisy = read_measurements_csv(sj.output);
  const auto src = parse_source_spec(sj.source);
  double rel2 = 0;
  for (const auto& r : noisy) rel2 += std::norm(r.pressure_pa / pressure(src, r.x_m, r.frequency_hz, Medium{}) - 1.0);
  EXPECT_NEAR(std::sqrt(rel2 / noisy.size()), 0.05, 0.005);

  // A source on the measurement surface is refused.
  sj.source = "sphere:0.1,0,0.4,0.3,0.01";
  EXPECT_THROW(jobs::run_acoustic_simulate(sj), InputError);
  fs::remove_all(d);
}

TEST(AcousticCli, MeshSimulateCsvAndExitStatus) {
  std::string err;
  const fs::path d = scratch("cli");
  const std::string mesh = (d / "s.ply").string(), csv = (d / "m.csv").string();
  ASSERT_EQ(run("acoustic mesh sphere --diameter 0.5 --resolution 0.1 --elements P1 --output " + mesh), 0);
  const TriMesh m = read_mesh(mesh);
  const auto pts = parse_targets_csv(read_text_file(mesh + ".points.csv"), "points");
  EXPECT_EQ(pts.size(), m.vertices_m.size());
  const std::string spec = "sphere:0,0,0.01,0.05,0.002+dipole:0.02,0,0,1,0,0,0.02";
  ASSERT_EQ(run("acoustic simulate --mesh " + mesh + " --elements P1 --source " + spec +
                " --frequencies 100:100:300 --sigma-position 0 --sigma-measure 0 --output " + csv),
            0);
  check_noise_free(csv, spec, pts.size(), 3);
  ASSERT_EQ(run("acoustic mesh sphere --diameter 0.5 --resolution 0.1 --output " + (d / "s.mesh").string()), 0);
  EXPECT_EQ(read_text_file((d / "s.mesh").string()).rfind("MeshVersionFormatted 2", 0), 0u);

  // Bad input: exit 2 with the offending token / file.
  EXPECT_EQ(run("acoustic simulate --mesh " + mesh + " --source monopole:0,0 --frequencies 500 --output " + csv, &err),
            2);
  EXPECT_NE(err.find("monopole:0,0"), std::string::npos) << err;
  EXPECT_EQ(run("acoustic simulate --mesh " + mesh + " --source monopole:0,0,0 --frequencies 0 --output " + csv, &err),
            2);
  EXPECT_NE(err.find("--frequencies"), std::string::npos) << err;
  TriMesh hole = m;
  hole.triangles.pop_back();
  const std::string holed = (d / "hole.msh").string();
  write_file_atomic(holed, format_gmsh(hole));
  EXPECT_EQ(
      run("acoustic simulate --mesh " + holed + " --source monopole:0,0,0 --frequencies 500 --output " + csv, &err), 2);
  EXPECT_NE(err.find("hole.msh"), std::string::npos) << err;
  EXPECT_NE(err.find("watertight"), std::string::npos) << err;
  EXPECT_EQ(run("acoustic mesh sphere --diameter 0.5 --resolution 0.1 --elements P2 --output " + mesh, &err), 2);
  fs::remove_all(d);
}

// Issue 17.13: `simulate --mesh` on a P1 mesh measured at P0 points unless
// told; Medit meshes were not read; no analytic reference at arbitrary points.
TEST(AcousticCli, SimulateTakesElementsFromTheMeshAndReadsPointsAndMedit) {
  const fs::path d = scratch("elements");
  const std::string csv = (d / "m.csv").string();
  const std::string spec = "monopole:0.02,0,0.01+pointdipole:0,0.02,0,0,0,1,0.01";
  for (const std::string ext : {".msh", ".ply", ".mesh"}) {
    const std::string mesh = (d / ("s" + ext)).string();
    ASSERT_EQ(run("acoustic mesh sphere --diameter 0.5 --resolution 0.1 --elements P1 --output " + mesh), 0) << ext;
    const TriMesh m = read_mesh(mesh);  // Medit read back too
    ASSERT_EQ(run("acoustic simulate --mesh " + mesh + " --source " + spec + " --frequencies 500 --output " + csv), 0)
        << ext;
    const auto side = nlohmann::json::parse(read_text_file((d / "m.json").string()));
    EXPECT_EQ(side["elements"], "P1") << ext;
    EXPECT_EQ(side["elements_rule"], "from the mesh file") << ext;
    check_noise_free(csv, spec, m.vertices_m.size(), 1);  // one row per vertex, not per triangle
    // An explicit --elements still wins.
    ASSERT_EQ(run("acoustic simulate --mesh " + mesh + " --elements P0 --source " + spec +
                  " --frequencies 500 --output " + csv),
              0);
    check_noise_free(csv, spec, m.triangles.size(), 1);
  }
  // A mesh that does not say (e.g. from another tool): P0 as before.
  {
    const std::string bare = (d / "bare.msh").string();
    GeodesicSphereOptions o;
    o.target_edge_m = 0.1;
    write_file_atomic(bare, format_gmsh(geodesic_sphere(o)));
    ASSERT_EQ(run("acoustic simulate --mesh " + bare + " --source " + spec + " --frequencies 500 --output " + csv), 0);
    EXPECT_EQ(nlohmann::json::parse(read_text_file((d / "m.json").string()))["elements"], "P0");
  }
  // --points: the analytic field at arbitrary targets, in file order.
  const std::string pts = (d / "t.csv").string();
  const std::vector<Vec3> targets = {Vec3(0.5, 0, 0), Vec3(0, 0.3, 0.1), Vec3(-0.2, -0.2, 0.4)};
  write_file_atomic(pts, format_targets_csv(targets));
  ASSERT_EQ(run("acoustic simulate --points " + pts + " --source " + spec + " --frequencies 500,700 --output " + csv),
            0);
  const auto rows = read_measurements_csv(csv);
  ASSERT_EQ(rows.size(), 6u);
  const auto src = parse_source_spec(spec);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].x_m, targets[i / 2]);
    const cd ref = pressure(src, targets[i / 2], rows[i].frequency_hz, Medium{});
    EXPECT_LT(std::abs(rows[i].pressure_pa - ref), 1e-12 * std::abs(ref));
  }
  std::string err;
  EXPECT_EQ(run("acoustic simulate --source " + spec + " --frequencies 500 --output " + csv, &err), 2);
  EXPECT_NE(err.find("--mesh"), std::string::npos) << err;
  fs::remove_all(d);
}
