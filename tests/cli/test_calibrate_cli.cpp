// End-to-end tests of the `metrobot calibrate` commands through the real
// binary: file formats, round trips, and bad input (exit status 2, a message
// naming file, line and field, and no output written).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace fs = std::filesystem;
using namespace metrobot;

namespace {
const std::string kBin = METROBOT_BINARY;
const std::string kData = METROBOT_DATA_DIR;
const std::string kPanda = kData + "/robots/panda.urdf";
const std::string kMarkers = kData + "/tools/markers7.yaml";

struct CliResult {
  int status;
  std::string out;  // stdout + stderr
};

CliResult run(const std::string& args) {
  const auto r = testsupport::run_cli_merged("-q " + args);
  return {r.status, r.out};
}

fs::path scratch(const std::string& name) {
  // Per process: ctest runs the cases of this file in parallel processes.
  fs::path d = fs::temp_directory_path() / ("metrobot_cli_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

// A small valid simulated data set shared by the tests (made once).
const fs::path& dataset() {
  static fs::path d = [] {
    fs::path dir = scratch("data");
    CliResult r = run("calibrate simulate --robot " + kPanda + " --markers " + kMarkers +
                      " --configs 40 --validation-configs 15 --seed 3 --output " + (dir / "sim").string());
    EXPECT_EQ(r.status, 0) << r.out;
    return dir / "sim";
  }();
  return d;
}

std::string identify_args(const std::string& meas, const std::string& out, const std::string& robot = kPanda,
                          const std::string& tool = "panda_link8", const std::string& markers = kMarkers) {
  return "calibrate identify --robot " + robot + " --tool-link " + tool + " --markers " + markers + " --measurements " +
         meas + " --output " + out;
}

void expect_bad_input(const CliResult& r, const fs::path& out, const std::vector<std::string>& must_contain) {
  EXPECT_EQ(r.status, 2) << r.out;
  for (const auto& s : must_contain)
    EXPECT_NE(r.out.find(s), std::string::npos) << "missing '" << s << "' in: " << r.out;
  EXPECT_FALSE(fs::exists(out)) << "output written despite bad input";
}

std::string read_lines(const fs::path& p) { return read_text_file(p.string()); }
}  // namespace

TEST(CalibrateCli, SimulateIdentifyCompensateRoundTrip) {
  const fs::path d = dataset();
  const fs::path out = scratch("ident") / "cal";
  CliResult r = run(identify_args((d / "calibration.csv").string(), out.string()) + " --validation " +
                    (d / "validation.csv").string() + " --validation-truth " + (d / "validation_truth.csv").string());
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* f : {"calibrated.urdf", "calibration.json", "report.md", "report.html"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  auto j = nlohmann::json::parse(read_lines(out / "calibration.json"));
  EXPECT_EQ(j["n_parameters"], 49);
  EXPECT_EQ(j["parameters"].size(), 49u);
  EXPECT_EQ(j["markers"].size(), 7u);
  EXPECT_EQ(j["base_in_tracker"].size(), 4u);
  EXPECT_EQ(j["seed"], 1);
  EXPECT_TRUE(j.contains("options"));
  EXPECT_EQ(j["reliable"], true);
  EXPECT_TRUE(j["reliability_issues"].empty());
  for (const auto& p : j["parameters"]) EXPECT_TRUE(p.contains("std"));
  EXPECT_LT(j["validation"]["truth_after"]["mean_mm"].get<double>(), 0.1);
  EXPECT_GT(j["validation"]["truth_before"]["mean_mm"].get<double>(), 1.0);

  // The calibrated URDF keeps names and limits, and with base_in_tracker and
  // the calibrated markers it reproduces the noise-free truth.
  auto nominal = RobotModel::from_urdf_file(kPanda);
  auto cal = RobotModel::from_urdf_file((out / "calibrated.urdf").string());
  ASSERT_EQ(cal.joints().size(), nominal.joints().size());
  for (const auto& jn : nominal.joints()) {
    bool found = false;
    for (const auto& jc : cal.joints())
      if (jc.name == jn.name) {
        found = true;
        EXPECT_EQ(jc.lower, jn.lower);
        EXPECT_EQ(jc.upper, jn.upper);
        EXPECT_EQ(jc.parent_link, jn.parent_link);
      }
    EXPECT_TRUE(found) << jn.name;
  }
  auto chain = cal.chain("panda_link8");
  Eigen::Matrix4d Tm;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) Tm(a, b) = j["base_in_tracker"][a][b];
  Iso3 T_tb;
  T_tb.matrix() = Tm;
  auto truth = calib::read_measurements((d / "validation_truth.csv").string(), chain, 7);
  double worst = 0;
  for (const auto& o : truth) {
    Iso3 F = T_tb * forward_kinematics(chain, o.q);
    for (int m = 0; m < 7; ++m) {
      Vec3 mk(j["markers"][m][0], j["markers"][m][1], j["markers"][m][2]);
      worst = std::max(worst, (F * mk - o.markers[m]).norm());
    }
  }
  EXPECT_LT(worst, 0.5e-3);  // 0.2 mm noise: well below the nominal's several mm

  // Compensation of nominal joint commands.
  const fs::path targets = out.parent_path() / "targets.csv";
  write(targets, "q1,q2,q3,q4,q5,q6,q7\n0.1,-0.5,0.2,-2.0,0.3,1.6,0.5\n-0.4,0.2,-0.3,-1.5,-0.2,2.0,-0.8\n");
  const fs::path comp = out.parent_path() / "comp.csv";
  r = run("calibrate compensate --calibration " + out.string() + " --targets " + targets.string() + " --output " +
          comp.string());
  ASSERT_EQ(r.status, 0) << r.out;
  auto ct = parse_csv(read_lines(comp), comp.string());
  ASSERT_EQ(ct.rows.size(), 2u);
  const auto nominal_cmds = parse_csv(read_lines(targets), targets.string());
  for (size_t i = 0; i < ct.rows.size(); ++i) {
    const auto& row = ct.rows[i];
    EXPECT_EQ(row[ct.require_column("ok")], 1.0);
    EXPECT_LT(row[ct.require_column("position_error_mm")], 1e-3);
    // Same branch, a small correction: no joint moves 0.05 rad from its
    // nominal command (the old null-space pull moved them up to 2.17 rad).
    double dq = 0;
    for (int k = 0; k < 7; ++k) dq = std::max(dq, std::abs(row[k] - nominal_cmds.rows[i][k]));
    EXPECT_LT(dq, 0.05) << "target " << i;
    EXPECT_NEAR(row[ct.require_column("max_joint_change_rad")], dq, 1e-12);
  }
}

TEST(CalibrateCli, SelectWritesTheRequestedConfigurations) {
  const fs::path out = scratch("select") / "sel.csv";
  CliResult r = run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
                    " --candidates 120 --select 30 --seed 5 --output " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  auto t = parse_csv(read_lines(out), out.string());
  EXPECT_EQ(t.header.size(), 7u);
  EXPECT_EQ(t.header[0], "q1");
  EXPECT_EQ(t.rows.size(), 30u);
  EXPECT_NE(r.out.find("O1"), std::string::npos);
  // Same seed, same result.
  const fs::path out2 = out.parent_path() / "sel2.csv";
  run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
      " --candidates 120 --select 30 --seed 5 --output " + out2.string());
  EXPECT_EQ(read_lines(out), read_lines(out2));
  // Scan sampler: written, but a half-sphere of views looking at one point
  // cannot excite every parameter (condition ~1e7): exit 5, reliable false.
  r = run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
          " --candidates 60 --select 20 --sampler scan --seed 5 --output " + (out.parent_path() / "scan.csv").string());
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_TRUE(fs::exists(out.parent_path() / "scan.csv"));
  auto js = nlohmann::json::parse(read_lines(out.parent_path() / "scan.json"));
  EXPECT_EQ(js["reliable"], false);
  EXPECT_GT(js["condition_own_scaling"].get<double>(), 1e4);
  EXPECT_EQ(nlohmann::json::parse(read_lines(out.parent_path() / "sel.json"))["reliable"],
            true);  // OUTPUT.json beside OUTPUT.csv
}

TEST(CalibrateCli, BadMeasurementFilesNameFileLineAndField) {
  const fs::path d = dataset();
  const fs::path dir = scratch("bad");
  std::string good = read_lines(d / "calibration.csv");
  std::vector<std::string> lines;
  std::istringstream ss(good);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  // Locate the header and the first data line.
  size_t h = 0;
  while (lines[h][0] == '#') ++h;
  auto with_line = [&](size_t idx, const std::string& repl) {
    std::string s;
    for (size_t i = 0; i < lines.size(); ++i) s += (i == idx ? repl : lines[i]) + "\n";
    return s;
  };
  const std::string row = lines[h + 2];
  const int lineno = static_cast<int>(h + 3);
  // 1. Wrong column count.
  write(dir / "cols.csv", with_line(h + 2, row + ",1.0"));
  expect_bad_input(run(identify_args((dir / "cols.csv").string(), (dir / "o1").string())), dir / "o1",
                   {"cols.csv:" + std::to_string(lineno), "columns"});
  // 2. Text in a number field (m3_y).
  {
    std::string r2 = row;
    size_t pos = 0;
    for (int c = 0; c < 7 + 7; ++c) pos = r2.find(',', pos) + 1;
    size_t end = r2.find(',', pos);
    r2 = r2.substr(0, pos) + "abc" + r2.substr(end);
    write(dir / "text.csv", with_line(h + 2, r2));
    expect_bad_input(run(identify_args((dir / "text.csv").string(), (dir / "o2").string())), dir / "o2",
                     {"text.csv:" + std::to_string(lineno), "m3_y", "abc"});
  }
  // 3. NaN joint.
  write(dir / "nanq.csv", with_line(h + 2, "nan" + row.substr(row.find(','))));
  expect_bad_input(run(identify_args((dir / "nanq.csv").string(), (dir / "o3").string())), dir / "o3",
                   {"nanq.csv:" + std::to_string(lineno), "q1", "NaN"});
  // 4. Joints in degrees.
  write(dir / "deg.csv", with_line(h + 2, "95.0" + row.substr(row.find(','))));
  expect_bad_input(run(identify_args((dir / "deg.csv").string(), (dir / "o4").string())), dir / "o4",
                   {"deg.csv:" + std::to_string(lineno), "q1", "degrees"});
  // 5. Marker count mismatch: a markers file with 6 markers.
  write(dir / "m6.yaml",
        "markers:\n  - [0.05, 0.02, 0.045]\n  - [-0.045, 0.055, 0.05]\n  - [-0.055, -0.06, 0.065]\n"
        "  - [0.085, -0.05, 0.09]\n  - [0.005, 0.1, 0.13]\n  - [-0.1, -0.015, 0.155]\n");
  expect_bad_input(run(identify_args((d / "calibration.csv").string(), (dir / "o5").string(), kPanda, "panda_link8",
                                     (dir / "m6.yaml").string())),
                   dir / "o5", {"calibration.csv:1", "7 markers", "defines 6"});
}

TEST(CalibrateCli, BadRobotInputsAreReported) {
  const fs::path d = dataset();
  const fs::path dir = scratch("badrobot");
  // Unknown tool link.
  expect_bad_input(run(identify_args((d / "calibration.csv").string(), (dir / "o1").string(), kPanda, "panda_hand")),
                   dir / "o1", {"--tool-link", "panda_hand", "no such link"});
  // Non-URDF file given as the robot (an HTML page, then a YAML file).
  write(dir / "page.urdf", "<?xml version=\"1.0\"?>\n<html>\n<body/></html>\n");
  expect_bad_input(
      run(identify_args((d / "calibration.csv").string(), (dir / "o2").string(), (dir / "page.urdf").string())),
      dir / "o2", {"page.urdf:2", "not a URDF"});
  expect_bad_input(run(identify_args((d / "calibration.csv").string(), (dir / "o3").string(), kMarkers)), dir / "o3",
                   {"markers7.yaml:", "URDF"});
  // Malformed markers YAML.
  write(dir / "bad.yaml", "markers:\n  - [0.1, 0.2\n");
  expect_bad_input(run(identify_args((d / "calibration.csv").string(), (dir / "o4").string(), kPanda, "panda_link8",
                                     (dir / "bad.yaml").string())),
                   dir / "o4", {"bad.yaml:", "YAML"});
  // Missing file.
  expect_bad_input(run(identify_args((dir / "nope.csv").string(), (dir / "o5").string())), dir / "o5",
                   {"nope.csv", "cannot open"});
  // Unknown flag value.
  CliResult r = run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
                    " --sampler grid --output " + (dir / "s.csv").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--sampler"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "s.csv"));
}

TEST(RunCli, MainJobRunsTheWholeChainOnASmallConfigurationAndIsRepeatable) {
  const fs::path dir = scratch("run");
  write(dir / "small.yaml",
        "seed: 5\ncalibration:\n  candidates: 80\n  select: 30\n  validation: 20\n  budgets: [15, 30]\n"
        "  random_draws: 2\ncell:\n  trajectory: " +
            kData +
            "/trajectories/rings.yaml\n"
            // the acoustic stand campaign (quick) instead of the whole-system characterisation (MainJob.DefaultRun...)
            "characterize:\n  enabled: false\nacoustics:\n  enabled: true\n");
  for (int pass = 0; pass < 1; ++pass) {  // a second run into the same folder: MainJob.DefaultRun... checks it
    CliResult r = run("run " + (dir / "small.yaml").string() + " --output " + (dir / "out").string());
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("calibration accuracy"), std::string::npos);
    auto s = nlohmann::json::parse(read_lines(dir / "out" / "summary.json"));
    EXPECT_EQ(s["seed"], 5);
    EXPECT_EQ(s["n_parameters"], 49);
    EXPECT_GT(s["before_mean_mm"].get<double>(), 1.0);
    EXPECT_LT(s["after_mean_mm"].get<double>(), 0.2);
    EXPECT_EQ(s["cell"]["total"], 24);
    EXPECT_EQ(s["campaign"]["total"], 24);
    EXPECT_EQ(s["campaign"]["exit_status"], 0);
    EXPECT_EQ(s["campaign"]["measured"].get<int>() + s["campaign"]["skipped"].get<int>(), 24);
    const std::string html = read_lines(dir / "out" / "report.html");
    EXPECT_NE(html.find("<svg"), std::string::npos);
    EXPECT_NE(html.find("Accuracy versus number of measured configurations"), std::string::npos);
    // The rest of the chain: scan (hand-eye calibrated first), then acoustics.
    ASSERT_FALSE(s["scan"].is_null());
    EXPECT_LT(s["scan"]["handeye_after_m"].get<double>(), s["scan"]["handeye_before_m"].get<double>());
    EXPECT_LT(s["scan"]["chamfer_m"].get<double>(), 1e-3);
    ASSERT_FALSE(s["acoustics"].is_null());
    EXPECT_GT(s["acoustics"]["measured"].get<int>(), 100);
    EXPECT_LT(s["acoustics"]["frequencies"][0]["relative_l2_error"].get<double>(), 0.05);
    EXPECT_NE(html.find("Directivity balloon"), std::string::npos);
    EXPECT_NE(html.find("scan/report.html"), std::string::npos);
  }
  // A bad configuration is exit 2 with file, line and key.
  write(dir / "bad.yaml", "calibration:\n  candidates: 80\n  selekt: 30\n");
  CliResult r = run("run " + (dir / "bad.yaml").string() + " --output " + (dir / "out2").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("bad.yaml:3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("selekt"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out2"));
}

// --- Trust: refusals (exit 2), unreliable results (exit 5), honest figures ---

TEST(CalibrateCli, IdentifyRefusesFewerEquationsThanParameters) {
  // The case: 3 UR10e configurations "identified 33 of 45", exit 0.
  const fs::path dir = scratch("three");
  const std::string ur = kData + "/robots/ur10e.urdf";
  CliResult r = run("calibrate simulate --robot " + ur + " --tool-link tool0 --markers " + kMarkers +
                    " --configs 3 --validation-configs 10 --seed 4 --output " + (dir / "sim").string());
  ASSERT_EQ(r.status, 0) << r.out;
  expect_bad_input(run(identify_args((dir / "sim" / "calibration.csv").string(), (dir / "cal").string(), ur, "tool0") +
                       " --validation " + (dir / "sim" / "validation.csv").string()),
                   dir / "cal", {"--measurements", "33 independent equations", "45 parameters", "at least 5"});
}

TEST(CalibrateCli, SelectRefusesTooFewConfigurations) {
  // `--select 2` printed "condition inf" and exited 0.
  const fs::path out = scratch("select2") / "sel.csv";
  expect_bad_input(run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
                       " --candidates 50 --select 2 --output " + out.string()),
                   out, {"--select", "at least 6"});
  EXPECT_FALSE(fs::exists(out.parent_path() / "sel.json"));
}

TEST(CalibrateCli, ScanOnlyCalibrationIsWrittenButExits5) {
  // UR10e configurations from the scan sampler only (tool looking at one
  // point; the issue: condition 1.85e7, exit 0): the selection is written but
  // marked ill-conditioned, the identification cannot fix a marker
  // coordinate and holds it at nominal; both exit 5 with reliable false.
  const fs::path dir = scratch("scan");
  const std::string ur = kData + "/robots/ur10e.urdf";
  CliResult r = run("calibrate select --robot " + ur + " --tool-link tool0 --markers " + kMarkers +
                    " --candidates 100 --select 40 --sampler scan --seed 2 --output " + (dir / "scan.csv").string());
  ASSERT_EQ(r.status, 5) << r.out;
  EXPECT_NE(r.out.find("ill-conditioned"), std::string::npos) << r.out;
  r = run("calibrate simulate --robot " + ur + " --tool-link tool0 --markers " + kMarkers + " --configs-file " +
          (dir / "scan.csv").string() + " --validation-configs 20 --sampler scan --seed 2 --output " +
          (dir / "sim").string());
  ASSERT_EQ(r.status, 0) << r.out;
  r = run(identify_args((dir / "sim" / "calibration.csv").string(), (dir / "cal").string(), ur, "tool0") +
          " --validation " + (dir / "sim" / "validation.csv").string());
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_NE(r.out.find("NOT reliable"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(dir / "cal" / "calibration.json"));
  auto j = nlohmann::json::parse(read_lines(dir / "cal" / "calibration.json"));
  EXPECT_EQ(j["reliable"], false);
  ASSERT_FALSE(j["reliability_issues"].empty());
  EXPECT_NE(j["reliability_issues"][0].get<std::string>().find("held at nominal"), std::string::npos);
  EXPECT_FALSE(j["unidentifiable"].empty());
  EXPECT_NE(read_lines(dir / "cal" / "report.md").find("NOT RELIABLE"), std::string::npos);
}

TEST(CalibrateCli, ResidualBeyondTheStatedNoiseExits5AndTheNoiseFloorIsShown) {
  const fs::path d = dataset();  // 0.2 mm per axis
  const fs::path dir = scratch("noise");
  const std::string val = " --validation " + (d / "validation.csv").string();
  // Honest noise: reliable, and the validation lines state the noise floor.
  CliResult r = run(identify_args((d / "calibration.csv").string(), (dir / "ok").string()) + val + " --noise-mm 0.2");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("includes the tracker noise"), std::string::npos) << r.out;
  auto j = nlohmann::json::parse(read_lines(dir / "ok" / "calibration.json"));
  EXPECT_EQ(j["reliable"], true);
  EXPECT_TRUE(j["reliability_issues"].empty());
  EXPECT_NEAR(j["validation"]["noise_floor"]["rms_mm"].get<double>(), 0.2 * std::sqrt(3.0), 1e-9);
  // The floor explains the validation error: after ~ floor, far above the model error.
  const double after = j["validation"]["after"]["rms_mm"].get<double>();
  EXPECT_NEAR(after, 0.2 * std::sqrt(3.0), 0.06);
  EXPECT_LT(j["validation"]["model_error_rms_mm"].get<double>(), 0.5 * after);
  // The default --tracker-noise is 0.2 mm: the same result, tested adequate.
  r = run(identify_args((d / "calibration.csv").string(), (dir / "default").string()) + val);
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(read_lines(dir / "default" / "calibration.json"));
  EXPECT_EQ(j["validation"]["noise_floor"]["source"], "--tracker-noise");
  EXPECT_EQ(j["adequacy"]["adequate"], true);
  EXPECT_NE(r.out.find("model adequacy"), std::string::npos) << r.out;
  // With --tracker-noise 0 (unknown) the floor comes from the fitted residual and nothing is tested.
  r = run(identify_args((d / "calibration.csv").string(), (dir / "fit").string()) + val + " --tracker-noise 0");
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(read_lines(dir / "fit" / "calibration.json"));
  EXPECT_EQ(j["validation"]["noise_floor"]["source"], "fitted residual sigma");
  EXPECT_NEAR(j["validation"]["noise_floor"]["sigma_mm"].get<double>(), 0.2, 0.03);
  EXPECT_TRUE(j["adequacy"]["adequate"].is_null());
  // A tracker claimed 10x better than the data: inadequate, unreliable, exit 5 with a warning.
  r = run(identify_args((d / "calibration.csv").string(), (dir / "bad").string()) + " --noise-mm 0.02");
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_NE(r.out.find("does not explain the data"), std::string::npos) << r.out;
  j = nlohmann::json::parse(read_lines(dir / "bad" / "calibration.json"));
  EXPECT_EQ(j["reliable"], false);
  EXPECT_EQ(j["adequacy"]["adequate"], false);
  EXPECT_NEAR(j["adequacy"]["ratio"].get<double>(), 10.0, 1.0);
}

TEST(CalibrateCli, CompliantArmIsSimulatedAndTheRigidModelIsReportedInadequate) {
  const fs::path dir = scratch("compliance");
  write(dir / "tool.yaml", read_lines(kMarkers) + "mass_kg: 2.0\ncom: [0.0, 0.0, 0.1]\n");
  const std::string sim = "calibrate simulate --robot " + kPanda + " --markers " + (dir / "tool.yaml").string() +
                          " --configs 60 --validation-configs 20 --seed 4 --output ";
  CliResult r = run(sim + (dir / "rigid").string());
  ASSERT_EQ(r.status, 0) << r.out;
  r = run(sim + (dir / "soft").string() + " --compliance");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("compliant"), std::string::npos) << r.out;
  const auto truth = nlohmann::json::parse(read_lines(dir / "soft" / "truth.json"));
  EXPECT_EQ(truth["compliance"]["stiffness_Nm_per_rad"].size(), 7u);
  EXPECT_DOUBLE_EQ(truth["compliance"]["tool"]["mass_kg"].get<double>(), 2.0);
  EXPECT_FALSE(nlohmann::json::parse(read_lines(dir / "rigid" / "truth.json")).contains("compliance"));
  // The same seed, the same configurations and noise: only the deflection differs.
  const KinematicChain chain = RobotModel::from_urdf_file(kPanda).chain("panda_link8");
  const auto rigid = calib::read_measurements((dir / "rigid" / "calibration_truth.csv").string(), chain, 7);
  const auto soft = calib::read_measurements((dir / "soft" / "calibration_truth.csv").string(), chain, 7);
  ASSERT_EQ(rigid.size(), 60u);
  ASSERT_EQ(soft.size(), 60u);
  double moved = 0;
  for (size_t i = 0; i < rigid.size(); ++i) {
    EXPECT_EQ(rigid[i].q, soft[i].q);
    moved = std::max(moved, (rigid[i].markers[0] - soft[i].markers[0]).norm());
  }
  EXPECT_GT(moved, 1e-4);  // the 2 kg tool sags by more than 0.1 mm somewhere
  auto identify = [&](const std::string& which) {
    const fs::path d = dir / which;
    return run(identify_args((d / "calibration.csv").string(), (dir / ("cal_" + which)).string(), kPanda, "panda_link8",
                             (dir / "tool.yaml").string()) +
               " --validation " + (d / "validation.csv").string() + " --validation-truth " +
               (d / "validation_truth.csv").string());
  };
  r = identify("rigid");
  EXPECT_EQ(r.status, 0) << r.out;
  auto j = nlohmann::json::parse(read_lines(dir / "cal_rigid" / "calibration.json"));
  EXPECT_EQ(j["adequacy"]["adequate"], true);
  r = identify("soft");
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_NE(r.out.find("WARNING: the model is NOT adequate"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("compliance"), std::string::npos) << r.out;
  j = nlohmann::json::parse(read_lines(dir / "cal_soft" / "calibration.json"));
  for (const char* k : {"residual_rms_mm", "expected_rms_mm", "ratio", "adequate"})
    EXPECT_TRUE(j["adequacy"].contains(k)) << k;
  EXPECT_EQ(j["adequacy"]["adequate"], false);
  EXPECT_GT(j["adequacy"]["ratio"].get<double>(), 1.3);
  EXPECT_GT(j["validation"]["predicted_rms_mm"].get<double>(),
            j["validation"]["predicted_rms_unscaled_mm"].get<double>());
  EXPECT_NE(read_lines(dir / "cal_soft" / "report.md").find("NOT ADEQUATE"), std::string::npos);
  // The URDF's masses and the tool's mass_kg are enough to tell that compliance explains it.
  EXPECT_EQ(j["compliance_check"]["explains"], true);
  EXPECT_NE(r.out.find("joint compliance explains most of it"), std::string::npos) << r.out;
}

TEST(CalibrateCli, BadComplianceInputsExit2AndWriteNothing) {
  const fs::path dir = scratch("compliance_bad");
  const std::string sim = "calibrate simulate --robot " + kPanda + " --markers " + kMarkers + " --configs 10 --output ";
  expect_bad_input(run(sim + (dir / "a").string() + " --joint-stiffness 3e4,3e4"), dir / "a",
                   {"--joint-stiffness", "expected 7 stiffnesses"});
  expect_bad_input(run(sim + (dir / "b").string() + " --joint-stiffness 3e4,3e4,-3e4,3e4,1e4,1e4,1e4"), dir / "b",
                   {"--joint-stiffness", "joint 3"});
  expect_bad_input(run(sim + (dir / "c").string() + " --joint-stiffness 3e4,3e4,nan,3e4,1e4,1e4,1e4"), dir / "c",
                   {"--joint-stiffness"});
  write(dir / "heavy.yaml", read_lines(kMarkers) + "mass_kg: -2\n");
  const std::string markers_text = read_lines(kMarkers);
  const int line = static_cast<int>(std::count(markers_text.begin(), markers_text.end(), '\n')) + 1;
  expect_bad_input(run("calibrate simulate --robot " + kPanda + " --markers " + (dir / "heavy.yaml").string() +
                       " --configs 10 --compliance --output " + (dir / "d").string()),
                   dir / "d", {"heavy.yaml:" + std::to_string(line), "mass_kg"});
  // A URDF link the joints move without <inertial>.
  std::string urdf = read_lines(kPanda);
  const size_t b = urdf.find("<inertial>", urdf.find("<link name=\"panda_link3\">"));
  urdf.erase(b, urdf.find("</inertial>", b) + 11 - b);
  write(dir / "noinertial.urdf", urdf);
  expect_bad_input(run("calibrate simulate --robot " + (dir / "noinertial.urdf").string() + " --markers " + kMarkers +
                       " --tool-link panda_link8 --configs 10 --compliance --output " + (dir / "e").string()),
                   dir / "e", {"noinertial.urdf:", "link 'panda_link3'.inertial"});
  // identify does not need the masses: without them it only skips the compliance check, and says why.
  const fs::path d = dataset();
  CliResult r =
      run(identify_args((d / "calibration.csv").string(), (dir / "f").string(), (dir / "noinertial.urdf").string()));
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(read_lines(dir / "f" / "calibration.json"));
  EXPECT_EQ(j["compliance_check"]["tested"], false);
  EXPECT_NE(j["compliance_check"]["note"].get<std::string>().find("panda_link3"), std::string::npos);
}

TEST(CalibrateCli, SamplingClearanceAndScanOptionsAreHonoured) {
  const fs::path dir = scratch("clearance");
  auto chain = RobotModel::from_urdf_file(kPanda).chain("panda_link8");
  const auto markers = read_point_list_yaml(kMarkers, "markers");
  auto lowest_marker = [&](const fs::path& csv) {
    double zmin = INFINITY;
    for (const auto& q : calib::read_configurations(csv.string(), chain)) {
      const Iso3 T = forward_kinematics(chain, q);
      for (const Vec3& m : markers) zmin = std::min(zmin, (T * m).z());
    }
    return zmin;
  };
  CliResult r = run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
                    " --candidates 60 --select 20 --clearance 0.35 --seed 5 --output " + (dir / "high.csv").string());
  ASSERT_EQ(r.status, 0) << r.out;
  // Every marker of every selected configuration is above the clearance
  // (the table is at z = 0); the default (0.05 m) accepts lower ones.
  EXPECT_GE(lowest_marker(dir / "high.csv"), 0.35);
  r = run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
          " --candidates 60 --select 20 --seed 5 --output " + (dir / "default.csv").string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_GE(lowest_marker(dir / "default.csv"), 0.05);
  EXPECT_LT(lowest_marker(dir / "default.csv"), 0.35);
  auto j = nlohmann::json::parse(read_lines(dir / "high.json"));
  EXPECT_EQ(j["sampling_options"]["clearance_m"], 0.35);
  r = run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
          " --candidates 20 --select 10 --sampler scan --scan-center 0.4,0.1,0.3 --scan-radius 0.25 --seed 5 "
          "--output " +
          (dir / "scan.csv").string());
  ASSERT_TRUE(r.status == 0 || r.status == 5) << r.out;
  for (const auto& q : calib::read_configurations((dir / "scan.csv").string(), chain))
    EXPECT_NEAR((forward_kinematics(chain, q).translation() - Vec3(0.4, 0.1, 0.3)).norm(), 0.25, 1e-5);
  // Bad values name the flag the user typed.
  expect_bad_input(run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
                       " --scan-center 0.4,0.1 --output " + (dir / "bad.csv").string()),
                   dir / "bad.csv", {"--scan-center"});
  expect_bad_input(run("calibrate select --robot " + kPanda + " --tool-link panda_link8 --markers " + kMarkers +
                       " --clearance 2 --output " + (dir / "bad.csv").string()),
                   dir / "bad.csv", {"--clearance"});
  // --help names units, frames and defaults.
  r = run("calibrate select --help");
  for (const char* s : {"--clearance", "m", "base frame", "0.05", "--scan-radius", "0.35", "0.5,0,0.15"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

TEST(CalibrateCli, ErrorsNameTheFlagTheUserTyped) {
  const fs::path dir = scratch("flags");
  CliResult r = run("calibrate simulate --robot " + kPanda + " --markers " + kMarkers +
                    " --configs 5 --outliers 1.5 --output " + (dir / "o").string());
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--outliers"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("outlier_probability"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "o"));
  r = run("calibrate simulate --robot " + kPanda + " --markers " + kMarkers + " --configs 5 --occlusion 1 --output " +
          (dir / "o").string());
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--occlusion"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("occlusion_probability"), std::string::npos) << r.out;
  // Compensation targets in degrees get the hint.
  const fs::path d = dataset();
  const fs::path cal = dir / "cal";
  ASSERT_EQ(run(identify_args((d / "calibration.csv").string(), cal.string())).status, 0);
  write(dir / "deg.csv", "q1,q2,q3,q4,q5,q6,q7\n10,-30,20,-120,15,90,45\n");
  expect_bad_input(run("calibrate compensate --calibration " + cal.string() + " --targets " +
                       (dir / "deg.csv").string() + " --output " + (dir / "c.csv").string()),
                   dir / "c.csv", {"deg.csv:2", "q1", "degrees given?"});
}

TEST(CalibrateCli, CompensationRefusesReconfigurationWithExit4) {
  // A pose target whose seed sits on another branch: ok = 0, NaN joints, the
  // reason in the JSON and on stderr, exit 4; the reachable row is written.
  const fs::path d = dataset();
  const fs::path dir = scratch("comp4");
  ASSERT_EQ(run(identify_args((d / "calibration.csv").string(), (dir / "cal").string())).status, 0);
  auto chain = RobotModel::from_urdf_file((dir / "cal" / "calibrated.urdf").string()).chain("panda_link8");
  Eigen::VectorXd qa(7);
  qa << 0.1, -0.5, 0.2, -2.0, 0.3, 1.6, 0.5;
  const Iso3 T = forward_kinematics(chain, qa);
  const Eigen::Quaterniond qt(T.linear());
  auto row = [&](const Eigen::VectorXd& seed) {
    std::string s = fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", T.translation().x(),
                                T.translation().y(), T.translation().z(), qt.x(), qt.y(), qt.z(), qt.w());
    for (int i = 0; i < 7; ++i) s += fmt::format(",{:.17g}", seed[i]);
    return s + "\n";
  };
  Eigen::VectorXd far = qa;
  far[0] += 0.8;
  far[3] += 0.6;
  write(dir / "targets.csv", "x,y,z,qx,qy,qz,qw,q1,q2,q3,q4,q5,q6,q7\n" + row(qa) + row(far));
  CliResult r = run("calibrate compensate --calibration " + (dir / "cal").string() + " --targets " +
                    (dir / "targets.csv").string() + " --output " + (dir / "c.csv").string());
  EXPECT_EQ(r.status, 4) << r.out;
  EXPECT_NE(r.out.find("refused"), std::string::npos) << r.out;
  auto ct = parse_csv(read_lines(dir / "c.csv"), "c.csv");
  ASSERT_EQ(ct.rows.size(), 2u);
  EXPECT_EQ(ct.rows[0][ct.require_column("ok")], 1.0);
  EXPECT_LT(ct.rows[0][ct.require_column("max_joint_change_rad")], 1e-6);  // the seed itself reaches it
  EXPECT_EQ(ct.rows[1][ct.require_column("ok")], 0.0);
  EXPECT_TRUE(std::isnan(ct.rows[1][ct.require_column("q1")]));
  auto j = nlohmann::json::parse(read_lines(dir / "c.json"));
  ASSERT_EQ(j["failed"].size(), 1u);
  EXPECT_EQ(j["failed"][0]["row"], 2);
  EXPECT_NE(j["failed"][0]["reason"].get<std::string>().find("joint change"), std::string::npos);
}

TEST(CalibrateCli, HelpNamesUnitsFramesAndDefaults) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> want = {
      {"select", {"rad", "base frame", ", m", "=500", "=98", "=random", "=0.05", "minimum"}},
      {"simulate", {"mm", "tracker frame", "=0.2", "=50", "[0, 1)", "base frame"}},
      {"identify", {"rad", "tracker frame", "tool-link frame", "mm", "=none", "Exit status", "unreliable"}},
      {"compensate", {"calibrated base frame", "rad", "=0.1", "Exit status: 0", "4 some targets"}}};
  for (const auto& [cmd, words] : want) {
    CliResult r = run("calibrate " + cmd + " --help");
    EXPECT_EQ(r.status, 0) << cmd;
    for (const auto& w : words) EXPECT_NE(r.out.find(w), std::string::npos) << cmd << ": no '" << w << "'";
  }
}
