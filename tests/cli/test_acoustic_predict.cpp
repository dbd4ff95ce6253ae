// `acoustic predict` and `acoustic evaluate`: jobs and the real binary.
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/reconstruction.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/acoustic_jobs.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
namespace fs = std::filesystem;

namespace {
fs::path scratch_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("metrobot_acpred_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int run_cli(const std::string& args, std::string* out = nullptr, std::string* err = nullptr) {
  const auto r = testsupport::run_cli_shell("--quiet " + args);
  if (out) *out = r.out;
  if (err) *err = r.err;
  return r.status;
}

std::vector<Vec3> ring(int n, double r) {
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    out.emplace_back(r * std::cos(t), 0.1 * std::sin(3 * t), r * std::sin(t));
  }
  return out;
}
}  // namespace

TEST(AcousticEvaluate, KnownErrorOfAPerturbedFile) {
  const fs::path d = scratch_dir("eval");
  const auto pts = ring(40, 0.5);
  const auto src = parse_source_spec("monopole:0.02,0,0.01");
  std::vector<PressureSample> ref, pred;
  for (const auto& x : pts)
    for (double f : {500.0, 1000.0}) {
      const cd p = pressure(src, x, f, Medium{});
      ref.push_back({x, f, p});
    }
  // Predicted file in another order with a tiny position jitter; 500 Hz scaled by
  // 1.01 (error 0.01), 1000 Hz rotated by 0.02 rad (error 2 sin(0.01)).
  for (size_t i = ref.size(); i-- > 0;) {
    PressureSample s = ref[i];
    s.x_m += Vec3(3e-7, -2e-7, 1e-7);
    s.pressure_pa *= s.frequency_hz == 500 ? cd(1.01) : std::exp(cd(0, 0.02));
    pred.push_back(s);
  }
  const std::string rp = (d / "ref.csv").string(), pp = (d / "pred.csv").string();
  write_file_atomic(rp, format_measurements_csv(ref));
  write_file_atomic(pp, format_measurements_csv(pred));
  jobs::AcousticEvaluateJob job;
  job.predicted = pp;
  job.reference = rp;
  const auto j = jobs::run_acoustic_evaluate(job).to_json();
  ASSERT_EQ(j["frequencies"].size(), 2u);
  EXPECT_NEAR(j["frequencies"][0]["relative_l2_error"].get<double>(), 0.01, 1e-12);
  EXPECT_NEAR(j["frequencies"][1]["relative_l2_error"].get<double>(), 2 * std::sin(0.01), 1e-12);
  EXPECT_NEAR(j["frequencies"][0]["max_error_relative"].get<double>(), 0.01, 1e-12);
  EXPECT_EQ(j["frequencies"][0]["points"].get<int>(), 40);

  // A reference row without a prediction: InputError naming the file and line.
  ref.push_back({Vec3(1, 2, 3), 500, cd(1)});
  write_file_atomic(rp, format_measurements_csv(ref));
  try {
    jobs::run_acoustic_evaluate(job);
    FAIL() << "missing match accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), rp);
    EXPECT_EQ(e.line(), static_cast<int>(ref.size()) + 1);  // header on line 1
  }
  // Tighter tolerance than the jitter: no match.
  ref.pop_back();
  write_file_atomic(rp, format_measurements_csv(ref));
  job.tolerance_m = 1e-7;
  EXPECT_THROW(jobs::run_acoustic_evaluate(job), InputError);
  fs::remove_all(d);
}

TEST(AcousticCli, SimulatePredictEvaluateRoundTrip) {
  const fs::path d = scratch_dir("cli");
  const std::string mesh = (d / "s.msh").string(), meas = (d / "m.csv").string(), targets = (d / "t.csv").string(),
                    reference_mesh = (d / "ref.msh").string(), refcsv = (d / "ref.csv").string(),
                    pred = (d / "p.csv").string();
  const std::string spec = "monopole:0.03,0.02,-0.02+pointdipole:-0.02,0,0.03,0,0,1,0.02";
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 0.5 --resolution 0.1 --elements P1 --output " + mesh), 0);
  ASSERT_EQ(run_cli("acoustic simulate --mesh " + mesh + " --elements P1 --source " + spec +
                    " --frequencies 500,800 --output " + meas),
            0);
  // Reference: the same sources simulated on a larger sphere (its points are the targets).
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 1.0 --resolution 0.3 --elements P1 --output " + reference_mesh),
            0);
  ASSERT_EQ(run_cli("acoustic simulate --mesh " + reference_mesh + " --elements P1 --source " + spec +
                    " --frequencies 500,800 --output " + refcsv),
            0);
  write_file_atomic(targets, read_text_file(reference_mesh + ".points.csv"));
  std::string out, err;
  for (const std::string method : {"expansion", "equivalent-sources"}) {
    ASSERT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + targets + " --method " + method +
                          " --output " + pred,
                      &out, &err),
              0)
        << err;
    const auto side = nlohmann::json::parse(read_text_file((d / "p.json").string()));
    EXPECT_EQ(side["method"], method);
    ASSERT_EQ(side["frequencies"].size(), 2u);
    EXPECT_GT(side["frequencies"][0]["condition_number"].get<double>(), 1.0);
    EXPECT_NEAR(side["center_m"][0].get<double>(), 0.0, 1e-9);
    ASSERT_EQ(run_cli("acoustic evaluate --predicted " + pred + " --reference " + refcsv + " --output " +
                          (d / "e.json").string(),
                      &out, &err),
              0)
        << err;
    const auto ev = nlohmann::json::parse(read_text_file((d / "e.json").string()));
    std::printf("CLI %s: relative L2 error %.3e (500 Hz %.3e, 800 Hz %.3e)\n", method.c_str(),
                ev["relative_l2_error"].get<double>(), ev["frequencies"][0]["relative_l2_error"].get<double>(),
                ev["frequencies"][1]["relative_l2_error"].get<double>());
    EXPECT_LT(ev["relative_l2_error"].get<double>(), 1e-2);
    EXPECT_NE(out.find("800.000"), std::string::npos) << out;
  }
  // Exit status 2: missing target column, unknown method, bem-cl, missing match.
  write_file_atomic((d / "bad.csv").string(), "x,y\n0,1\n");
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + (d / "bad.csv").string() +
                        " --output " + pred,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("bad.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("field 'z'"), std::string::npos) << err;
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + targets +
                        " --method holography --output " + pred,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("holography"), std::string::npos) << err;
  EXPECT_EQ(
      run_cli("acoustic predict --measurements " + meas + " --targets " + targets + " --method bem-cl --output " + pred,
              nullptr, &err),
      2);
  EXPECT_NE(err.find("--mesh"), std::string::npos) << err;  // bem-* need the mesh
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + targets +
                        " --regularisation fixed:abc --output " + pred,
                    nullptr, &err),
            2);
  EXPECT_EQ(run_cli("acoustic evaluate --predicted " + pred + " --reference " + meas, nullptr, &err), 2);
  EXPECT_NE(err.find("m.csv"), std::string::npos) << err;
  fs::remove_all(d);
}

TEST(AcousticCli, BemMeshSimulatePredictEvaluate) {
  // mesh sphere -> simulate -> predict --method bem-cl / bem-sl -> evaluate, through the binary.
  const fs::path d = scratch_dir("bem");
  const std::string mesh = (d / "s.msh").string(), meas = (d / "m.csv").string(), targets = (d / "t.csv").string(),
                    refcsv = (d / "ref.csv").string(), pred = (d / "p.csv").string();
  const std::string spec = "monopole:0.03,-0.02,0.05+pointdipole:-0.04,0.02,0.01,0,0.6,0.8,0.02";
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 0.5 --resolution 0.05 --elements P0 --output " + mesh), 0);
  ASSERT_EQ(run_cli("acoustic simulate --mesh " + mesh + " --elements P0 --source " + spec +
                    " --frequencies 800,1000 --output " + meas),
            0);
  // Targets on a circle of radius 0.5 m, analytic reference there.
  std::vector<Vec3> circle;
  std::vector<PressureSample> ref;
  const auto src = parse_source_spec(spec);
  for (int i = 0; i < 100; ++i) {
    const double t = 2 * M_PI * i / 100;
    circle.emplace_back(0.5 * std::cos(t), 0.5 * std::sin(t), 0.0);
    for (double f : {800.0, 1000.0}) ref.push_back({circle.back(), f, pressure(src, circle.back(), f, Medium{})});
  }
  write_file_atomic(targets, format_targets_csv(circle));
  write_file_atomic(refcsv, format_measurements_csv(ref));
  std::string out, err;
  for (const std::string method : {"bem-cl", "bem-sl"}) {
    ASSERT_EQ(run_cli("acoustic predict --measurements " + meas + " --mesh " + mesh + " --elements P0 --targets " +
                          targets + " --method " + method + " --output " + pred,
                      &out, &err),
              0)
        << err;
    const auto side = nlohmann::json::parse(read_text_file((d / "p.json").string()));
    EXPECT_EQ(side["method"], method);
    EXPECT_EQ(side["geometry"], "sphere");
    EXPECT_EQ(side["unknowns"].get<int>(), 720);
    ASSERT_EQ(side["frequencies"].size(), 2u);
    for (const auto& e : side["frequencies"]) {
      EXPECT_EQ(e["method"], method);
      EXPECT_EQ(e["unknowns"].get<int>(), 720);
      EXPECT_LT(e["residual_relative"].get<double>(), 1e-7);
      EXPECT_GT(e["assembly_s"].get<double>(), 0.0);
      EXPECT_TRUE(e.contains("iterations"));
      EXPECT_TRUE(e.contains("solve_s"));
    }
    ASSERT_EQ(run_cli("acoustic evaluate --predicted " + pred + " --reference " + refcsv + " --output " +
                          (d / "e.json").string(),
                      &out, &err),
              0)
        << err;
    const auto ev = nlohmann::json::parse(read_text_file((d / "e.json").string()));
    std::printf("CLI %s: relative L2 error %.3e\n", method.c_str(), ev["relative_l2_error"].get<double>());
    EXPECT_LT(ev["relative_l2_error"].get<double>(), 2e-3);
  }
  // Bad input, exit 2 with file:line:field.
  const std::string text = read_text_file(meas);
  std::vector<std::string> lines;
  {
    std::stringstream in(text);
    std::string l;
    while (std::getline(in, l)) lines.push_back(l);
  }
  const std::string bad = (d / "bad.csv").string();
  // (1) a measurement point off the mesh: move the point of data line 5 (file line 6) by 1 cm.
  {
    auto rows = read_measurements_csv(meas);
    rows[4].x_m += Vec3(0.01, 0, 0);
    write_file_atomic(bad, format_measurements_csv(rows));
    EXPECT_EQ(run_cli("acoustic predict --measurements " + bad + " --mesh " + mesh + " --targets " + targets +
                          " --method bem-cl --output " + pred,
                      nullptr, &err),
              2);
    EXPECT_NE(err.find("bad.csv:6:"), std::string::npos) << err;
    EXPECT_NE(err.find("field 'x,y,z'"), std::string::npos) << err;
    EXPECT_NE(err.find("off the mesh"), std::string::npos) << err;
    // A looser tolerance accepts it.
    EXPECT_EQ(run_cli("acoustic predict --measurements " + bad + " --mesh " + mesh + " --targets " + targets +
                          " --method bem-cl --match-tolerance 0.012 --output " + pred,
                      nullptr, &err),
              0)
        << err;  // 1 cm from its own point, the neighbours are more than 2 cm away
  }
  // (2) a collocation point without a measurement at 1000 Hz: drop file line 3 (point 1, 1000 Hz).
  {
    std::string t;
    for (size_t i = 0; i < lines.size(); ++i)
      if (i != 2) t += lines[i] + "\n";
    write_file_atomic(bad, t);
    EXPECT_EQ(run_cli("acoustic predict --measurements " + bad + " --mesh " + mesh + " --targets " + targets +
                          " --method bem-cl --output " + pred,
                      nullptr, &err),
              2);
    EXPECT_NE(err.find("bad.csv:"), std::string::npos) << err;
    EXPECT_NE(err.find("field 'x,y,z'"), std::string::npos) << err;
    EXPECT_NE(err.find("no measurement at 1000 Hz"), std::string::npos) << err;
  }
  // (3) the P1 collocation points (vertices) are not the P0 measurements.
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --mesh " + mesh + " --elements P1 --targets " +
                        targets + " --method bem-cl --output " + pred,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("m.csv:2:"), std::string::npos) << err;
  // (4) a target inside the sphere: written, warned about by file:line, marked, exit 5 (unreliable);
  // (5) unknown geometry.
  write_file_atomic((d / "in.csv").string(), "x,y,z\n0.5,0,0\n0.1,0,0\n");
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --mesh " + mesh + " --targets " +
                        (d / "in.csv").string() + " --method bem-cl --output " + pred,
                    nullptr, &err),
            5);
  EXPECT_NE(err.find("in.csv:3"), std::string::npos) << err;
  {
    const auto side = nlohmann::json::parse(read_text_file((d / "p.json").string()));
    EXPECT_FALSE(side["reliable"].get<bool>());
    EXPECT_EQ(side["targets_valid"], nlohmann::json({true, false}));
    ASSERT_EQ(side["invalid_targets"].size(), 1u);
    EXPECT_EQ(side["invalid_targets"][0]["line"].get<int>(), 3);
  }
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --mesh " + mesh + " --targets " + targets +
                        " --method bem-cl --geometry round --output " + pred,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("--geometry"), std::string::npos) << err;
  fs::remove_all(d);
}

// Issue 17.4: targets inside the source region (2.8 cm from the centre) got
// 869 Pa and exit 0. Now they are named (file:line), flagged in the sidecar
// and the command exits 5; targets outside keep exit 0.
TEST(AcousticCli, TargetsInsideTheSourceRegionAreMarked) {
  const fs::path d = scratch_dir("inside");
  const std::string mesh = (d / "s.msh").string(), meas = (d / "m.csv").string(), pred = (d / "p.csv").string(),
                    inside = (d / "in.csv").string(), outside = (d / "out.csv").string();
  const std::string spec = "monopole:0.04,0.02,-0.03+pointdipole:-0.03,0.03,0.02,0,0,1,0.02";
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 0.5 --resolution 0.05 --elements P1 --output " + mesh), 0);
  ASSERT_EQ(run_cli("acoustic simulate --mesh " + mesh + " --source " + spec + " --frequencies 1000 --output " + meas),
            0);
  write_file_atomic(inside, "x,y,z\n0.5,0,0\n0.028,0,0\n0,0.3,0\n0,0,-0.02\n");
  write_file_atomic(outside, "x,y,z\n0.5,0,0\n0,0.3,0\n");
  std::string out, err;
  for (const std::string method : {"expansion", "equivalent-sources"}) {
    for (const std::string radius : {"", " --source-radius 0.06"}) {
      EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + inside + " --method " + method +
                            radius + " --output " + pred,
                        &out, &err),
                5)
          << method << radius << " " << err;
      EXPECT_NE(err.find("in.csv:3"), std::string::npos) << err;
      EXPECT_NE(err.find("in.csv:5"), std::string::npos) << err;
      const auto side = nlohmann::json::parse(read_text_file((d / "p.json").string()));
      EXPECT_FALSE(side["reliable"].get<bool>());
      EXPECT_EQ(side["targets_valid"], nlohmann::json({true, false, true, false})) << method << radius;
      ASSERT_EQ(side["invalid_targets"].size(), 2u);
      EXPECT_EQ(side["invalid_targets"][0]["line"].get<int>(), 3);
      EXPECT_FALSE(side["reliability_issues"].empty());
      EXPECT_GT(side["frequencies"][0]["validity_radius_m"].get<double>(), 0.028);
      // Outside only: trusted.
      EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + outside + " --method " + method +
                            radius + " --output " + pred,
                        &out, &err),
                0)
          << method << radius << " " << err;
      const auto ok = nlohmann::json::parse(read_text_file((d / "p.json").string()));
      EXPECT_TRUE(ok["reliable"].get<bool>());
      EXPECT_EQ(ok["targets_valid"], nlohmann::json({true, true}));
    }
  }
  fs::remove_all(d);
}

// Issue 10.6 through the CLI: an explicit order the data cannot carry (the old
// default from the measurement radius) makes GCV pick lambda at the top of its
// range: written, but exit 5 with the reason.
TEST(AcousticCli, LambdaAtTheSearchBorderIsUnreliable) {
  const fs::path d = scratch_dir("border");
  const std::string mesh = (d / "s.msh").string(), meas = (d / "m.csv").string(), pred = (d / "p.csv").string(),
                    targets = (d / "t.csv").string();
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 2.8 --resolution 0.4 --elements P1 --output " + mesh), 0);
  ASSERT_EQ(run_cli("acoustic simulate --mesh " + mesh +
                    " --source monopole:0.05,0,0+monopole:-0.05,0.03,0 "
                    "--sigma-measure 0.02 --frequencies 2000 --output " +
                    meas),
            0);
  write_file_atomic(targets, "x,y,z\n0.5,0,0\n0,0.5,0\n");
  std::string out, err;
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + targets +
                        " --source-radius 1.4 --output " + pred,
                    &out, &err),
            5)
      << err;
  const auto side = nlohmann::json::parse(read_text_file((d / "p.json").string()));
  EXPECT_FALSE(side["reliable"].get<bool>());
  EXPECT_TRUE(side["frequencies"][0]["lambda_at_search_border"].get<bool>());
  EXPECT_NE(err.find("top of its search range"), std::string::npos) << err;
  // The default (source region estimated) is fine on the same data.
  EXPECT_EQ(
      run_cli("acoustic predict --measurements " + meas + " --targets " + targets + " --output " + pred, &out, &err), 0)
      << err;
  fs::remove_all(d);
}

// Issue 10.7: P0 data at the centroids of the flat triangles of a PLY sphere
// (what a mesh tool or FreeFEM gives) were refused by --geometry auto, which
// took the exact sphere and its curved centroids. Auto now collocates at the
// flat centroids (and says so); a remaining refusal names --geometry.
TEST(AcousticCli, BemAutoGeometryAcceptsFlatCentroids) {
  const fs::path d = scratch_dir("flat");
  const std::string mesh = (d / "s.ply").string(), pts = (d / "c.csv").string(), meas = (d / "m.csv").string(),
                    targets = (d / "t.csv").string(), refcsv = (d / "ref.csv").string(), pred = (d / "p.csv").string();
  const std::string spec = "monopole:0.03,-0.02,0.05+pointdipole:-0.04,0.02,0.01,0,0.6,0.8,0.02";
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 0.5 --resolution 0.05 --elements P0 --output " + mesh), 0);
  const TriMesh m = read_mesh(mesh);
  std::vector<Vec3> centroids;
  for (const auto& t : m.triangles)
    centroids.push_back((m.vertices_m[t[0]] + m.vertices_m[t[1]] + m.vertices_m[t[2]]) / 3.0);
  write_file_atomic(pts, format_targets_csv(centroids));
  ASSERT_EQ(run_cli("acoustic simulate --points " + pts + " --source " + spec + " --frequencies 800 --output " + meas),
            0);
  std::vector<Vec3> circle;
  std::vector<PressureSample> ref;
  const auto src = parse_source_spec(spec);
  for (int i = 0; i < 60; ++i) {
    const double t = 2 * M_PI * i / 60;
    circle.emplace_back(0.5 * std::cos(t), 0.5 * std::sin(t), 0.1);
    ref.push_back({circle.back(), 800.0, pressure(src, circle.back(), 800.0, Medium{})});
  }
  write_file_atomic(targets, format_targets_csv(circle));
  write_file_atomic(refcsv, format_measurements_csv(ref));
  std::string out, err;
  ASSERT_EQ(run_cli("acoustic predict --method bem-cl --mesh " + mesh + " --elements P0 --measurements " + meas +
                        " --targets " + targets + " --output " + pred,
                    &out, &err),
            0)
      << err;
  const auto side = nlohmann::json::parse(read_text_file((d / "p.json").string()));
  EXPECT_EQ(side["geometry"], "flat");
  EXPECT_NE(side["geometry_rule"].get<std::string>().find("flat centroids"), std::string::npos);
  EXPECT_EQ(side["unknowns"].get<int>(), static_cast<int>(m.triangles.size()));
  ASSERT_EQ(run_cli("acoustic evaluate --predicted " + pred + " --reference " + refcsv + " --output " +
                        (d / "e.json").string(),
                    &out, &err),
            0)
      << err;
  const double e = nlohmann::json::parse(read_text_file((d / "e.json").string()))["relative_l2_error"].get<double>();
  std::printf("bem-cl on flat centroids of a PLY sphere (%zu triangles): relative L2 error %.3e\n", m.triangles.size(),
              e);
  EXPECT_LT(e, 0.03);
  // A target inside the (flat) mesh: the winding-number test marks it, exit 5.
  write_file_atomic((d / "in.csv").string(), "x,y,z\n0.5,0,0.1\n0.2,0.1,0\n");
  EXPECT_EQ(run_cli("acoustic predict --method bem-cl --mesh " + mesh + " --measurements " + meas + " --targets " +
                        (d / "in.csv").string() + " --output " + pred,
                    &out, &err),
            5)
      << err;
  EXPECT_EQ(nlohmann::json::parse(read_text_file((d / "p.json").string()))["targets_valid"],
            nlohmann::json({true, false}));
  EXPECT_NE(err.find("in.csv:3"), std::string::npos) << err;
  // Forcing the exact sphere: refused, and the message names the option that fixes it.
  EXPECT_EQ(
      run_cli("acoustic predict --method bem-cl --mesh " + mesh + " --elements P0 --geometry sphere --measurements " +
                  meas + " --targets " + targets + " --output " + pred,
              &out, &err),
      2);
  EXPECT_NE(err.find("--geometry flat"), std::string::npos) << err;
  fs::remove_all(d);
}

// `acoustic predict` under mpirun on two ranks (the frequencies shared out):
// the same CSV and sidecar as one process, byte for byte, for the expansion
// and the combined-layer BEM.
TEST(AcousticCli, PredictOnTwoMpiRanksEqualsOneProcess) {
  const fs::path d = scratch_dir("mpi");
  const std::string mesh = (d / "s.msh").string(), meas = (d / "m.csv").string(), targets = (d / "t.csv").string();
  const std::string spec = "monopole:0.03,0.02,-0.02+pointdipole:-0.02,0,0.03,0,0,1,0.02";
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 0.5 --resolution 0.1 --elements P0 --output " + mesh), 0);
  ASSERT_EQ(run_cli("acoustic simulate --mesh " + mesh + " --elements P0 --source " + spec +
                    " --frequencies 100:100:800 --output " + meas),
            0);
  std::vector<Vec3> tx = ring(30, 0.6);
  tx.push_back(Vec3(0.01, 0.0, 0.0));  // inside the source region: invalid, named in the reliability issues
  write_file_atomic(targets, format_targets_csv(tx));
  for (const std::string method : {"expansion", "bem-cl"}) {
    const std::string args = " --quiet acoustic predict --measurements " + meas + " --targets " + targets +
                             " --method " + method + (method == "bem-cl" ? " --mesh " + mesh : "") + " --output ";
    const std::string one = (d / ("one_" + method + ".csv")).string(), two = (d / ("two_" + method + ".csv")).string();
    const int st1 = std::system((std::string(METROBOT_BINARY) + args + one + " > /dev/null 2>&1").c_str());
    ASSERT_EQ(WEXITSTATUS(st1), 5) << method;  // the invalid target: written, not reliable
    const std::string log = (d / "mpi.log").string();
    const int st = std::system(("mpirun --allow-run-as-root --oversubscribe -np 2 --mca btl self,vader --mca "
                                "btl_vader_single_copy_mechanism none " +
                                std::string(METROBOT_BINARY) + args + two + " > " + log + " 2>&1")
                                   .c_str());
    ASSERT_EQ(WEXITSTATUS(st), 5) << method << ": " << read_text_file(log);
    EXPECT_TRUE(read_text_file(one) == read_text_file(two)) << method << ": the CSVs differ";
    const std::string sa = read_text_file(sidecar_path(one)), sb = read_text_file(sidecar_path(two));
    auto strip = [](const std::string& text) {  // the timings (bem-cl's records) and the file name aside
      nlohmann::json j = nlohmann::json::parse(text);
      j.erase("csv");
      for (auto& f : j["frequencies"])
        for (const char* k : {"assembly_s", "solve_s", "predict_s"}) f.erase(k);
      return j;
    };
    EXPECT_EQ(strip(sa), strip(sb)) << method;
    EXPECT_EQ(strip(sa)["frequencies"].size(), 8u) << method;
    EXPECT_FALSE(strip(sa)["reliability_issues"].empty()) << method;
  }
}

// `acoustic predict --model DIR` (the model `characterize` saves) under
// mpirun on two ranks: the frequencies shared out, the same CSV and sidecar
// as one process, byte for byte. The model is written here: a P0 combined
// layer density on a 0.3 m sphere at eight frequencies.
TEST(AcousticCli, PredictFromAModelOnTwoMpiRanksEqualsOneProcess) {
  const fs::path d = scratch_dir("mpi-model");
  GeodesicSphereOptions go;
  go.diameter_m = 0.3;
  go.target_edge_m = 0.06;
  const TriMesh sphere = geodesic_sphere(go);
  write_file_atomic((d / "model" / "object.ply").string(), format_ply(sphere, ElementKind::P0));
  nlohmann::json fr = nlohmann::json::array();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> N(0.0, 1e-3);
  for (int k = 1; k <= 8; ++k) {
    nlohmann::json re = nlohmann::json::array(), im = nlohmann::json::array();
    for (size_t t = 0; t < sphere.triangles.size(); ++t) re.push_back(N(rng)), im.push_back(N(rng));
    fr.push_back({{"frequency_hz", 150.0 * k}, {"density_re", re}, {"density_im", im}});
  }
  const nlohmann::json model = {{"format", "metrobot-holography-model/1"},
                                {"mesh", "object.ply"},
                                {"elements", "P0"},
                                {"geometry", "flat"},
                                {"layer", "combined"},
                                {"eta_factor", 1.0},
                                {"quadrature_tolerance", 1e-6},
                                {"sound_speed_m_s", 343.0},
                                {"density_kg_m3", 1.2},
                                {"frequencies", fr}};
  write_file_atomic((d / "model" / "model.json").string(), model.dump(1));
  const std::string targets = (d / "t.csv").string();
  write_file_atomic(targets, format_targets_csv(ring(24, 0.6)));
  const std::string args =
      " --quiet acoustic predict --model " + (d / "model").string() + " --targets " + targets + " --output ";
  const std::string one = (d / "one.csv").string(), two = (d / "two.csv").string(), log = (d / "mpi.log").string();
  const int st1 = std::system((std::string(METROBOT_BINARY) + args + one + " > " + log + " 2>&1").c_str());
  ASSERT_EQ(WEXITSTATUS(st1), 0) << read_text_file(log);
  const int st = std::system(("mpirun --allow-run-as-root --oversubscribe -np 2 --mca btl self,vader --mca "
                              "btl_vader_single_copy_mechanism none " +
                              std::string(METROBOT_BINARY) + args + two + " > " + log + " 2>&1")
                                 .c_str());
  ASSERT_EQ(WEXITSTATUS(st), 0) << read_text_file(log);
  const std::string a = read_text_file(one);
  EXPECT_TRUE(a == read_text_file(two)) << "the CSVs differ";
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 1 + 24 * 8);
  nlohmann::json sa = nlohmann::json::parse(read_text_file(sidecar_path(one))),
                 sb = nlohmann::json::parse(read_text_file(sidecar_path(two)));
  sa.erase("csv"), sb.erase("csv");
  EXPECT_EQ(sa, sb);
  fs::remove_all(d);
}
