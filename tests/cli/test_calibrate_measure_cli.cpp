// `metrobot calibrate measure` against the fake NatNet server (issue 13.2):
// the simulated Panda of `calibrate simulate` (its true.urdf and its tracker
// pose, truth.json) is what the fake tracker sees, through the campaign's
// own journal (the joint state the driver reported when the arm stopped:
// fake_natnet_server --arm-journal), with 0.2 mm noise per frame and 5 % of
// the markers occluded at each configuration. Identified from what
// `calibrate measure` wrote, the model must be as good as the simulated
// tracker's path on the same robot (validation against the noise-free truth
// below 0.1 mm); a SIGKILL in the middle and the same command again must
// measure every configuration once; a tracker that is not there is exit 2
// before the arm moves.
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "cli_runner.hpp"
#include "fake_natnet.hpp"
#include "test_util.hpp"

using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

const std::string kMarkers = std::string(METROBOT_DATA_DIR) + "/tools/markers7.yaml";

/// The tracker's scene of a simulated robot: body 1 is the tool at the robot
/// base's pose in the tracker frame, with the true markers (truth.json).
testutil::NatNetScene scene_of(const std::string& truth_json) {
  const json t = json::parse(testutil::slurp(truth_json));
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = t["T_tracker_base"][r][c].get<double>();
  testutil::NatNetSceneBody b{
      1, "tool", T.block<3, 1>(0, 3), Eigen::Quaterniond(Eigen::Matrix3d(T.block<3, 3>(0, 0))), {}};
  for (const auto& m : t["markers"]) b.markers.emplace_back(m[0].get<double>(), m[1].get<double>(), m[2].get<double>());
  return {{b}, {}};
}

/// The first 7 columns (q1..q7) of measurement CSVs, as one configurations CSV.
std::string configurations_of(const std::vector<std::string>& csvs) {
  std::string out = "q1,q2,q3,q4,q5,q6,q7\n";
  for (const auto& f : csvs) {
    const auto lines = testutil::lines_of(testutil::slurp(f));
    for (size_t i = 1; i < lines.size(); ++i) {
      size_t pos = 0;
      for (int k = 0; k < 7; ++k) pos = lines[i].find(',', pos) + 1;
      out += lines[i].substr(0, pos - 1) + "\n";
    }
  }
  return out;
}

std::string campaign_yaml(int port, double time_scale) {
  return "campaign: {id: calib-measure, seed: 1}\n"
         "robot: {urdf: panda, tool_link: panda_link8}\n"
         "trajectory: {type: joints, file: configs.csv}\n"
         "driver: {type: simulated, time_scale: " +
         std::to_string(time_scale) +
         "}\n"
         "device:\n  type: natnet\n  command_port: " +
         std::to_string(port) + "\n  data_port: 0\n  markers: " + kMarkers +
         "\n  rigid_body: 1\n  frames: 4\n  settle_time_s: 0.05\n";
}

/// Rows of a CSV (header first) whose indices are in `keep`.
std::string rows_of(const std::string& csv_path, const std::vector<int>& keep) {
  const auto lines = testutil::lines_of(testutil::slurp(csv_path));
  std::string out = lines[0] + "\n";
  for (int i : keep) out += lines[size_t(i) + 1] + "\n";
  return out;
}

/// What calibrate measure wrote in M, split for identify: its rows of
/// waypoints below `n_cal` (calibrate simulate's calibration configurations)
/// to base/mcal.csv, the others (its validation ones) to base/mval.csv, and
/// their noise-free truth from S/validation_truth.csv to base/mval_truth.csv.
struct MeasuredSplit {
  size_t calibration = 0, validation = 0;
};
MeasuredSplit split_measured(const std::string& base, const std::string& M, const std::string& S, int n_cal) {
  const json mj = json::parse(testutil::slurp(M + "/measure.json"));
  std::vector<int> cal, val, val_truth;
  int row = 0;
  for (const auto& c : mj["configurations_measured"]) {
    const int w = c["waypoint"].get<int>();
    (w < n_cal ? cal : val).push_back(row++);
    if (w >= n_cal) val_truth.push_back(w - n_cal);
  }
  testutil::spit(base + "/mcal.csv", rows_of(M + "/measurements.csv", cal));
  testutil::spit(base + "/mval.csv", rows_of(M + "/measurements.csv", val));
  testutil::spit(base + "/mval_truth.csv", rows_of(S + "/validation_truth.csv", val_truth));
  return {cal.size(), val.size()};
}

/// The share of marker observations calibrate measure wrote as not seen.
double missing_share(const std::string& M) {
  const json mj = json::parse(testutil::slurp(M + "/measure.json"));
  return mj["missing"].get<double>() / (mj["missing"].get<double>() + mj["observations"].get<double>());
}

double truth_after_mean_mm(const std::string& identify_dir) {
  return json::parse(testutil::slurp(identify_dir + "/calibration.json"))["validation"]["truth_after"]["mean_mm"]
      .get<double>();
}

}  // namespace

TEST(CalibrateMeasureCli, TheFakeTrackerPathIsAsAccurateAsTheSimulatedTrackers) {
  const std::string base = testutil::temp_dir("calib-measure");
  const std::string S = base + "/sim", I1 = base + "/id-sim", M = base + "/measure", I2 = base + "/id-natnet";
  auto r = testutil::run_cli({"-q", "calibrate", "simulate", "--robot", "panda", "--markers", kMarkers, "--configs",
                              "60", "--validation-configs", "30", "--noise-mm", "0.2", "--occlusion", "0.05", "--seed",
                              "3", "--output", S});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<std::string> identify = {"-q",          "calibrate",   "identify",  "--robot", "panda",
                                             "--tool-link", "panda_link8", "--markers", kMarkers};
  auto id = identify;
  id.insert(id.end(), {"--measurements", S + "/calibration.csv", "--validation", S + "/validation.csv",
                       "--validation-truth", S + "/validation_truth.csv", "--noise-mm", "0.2", "--output", I1});
  r = testutil::run_cli(id);
  ASSERT_EQ(r.status, 0) << r.err;
  const double simulated = truth_after_mean_mm(I1);

  // The same robot seen by the fake tracker through calibrate measure.
  testutil::FakeNatNet fake(
      scene_of(S + "/truth.json"),
      {"--rate", "240", "--noise", "0.0002", "--drop-fraction", "0.05", "--seed", "5", "--arm-journal",
       M + "/journal/journal.jsonl", "--arm-urdf", S + "/true.urdf", "--arm-tool-link", "panda_link8"});
  testutil::spit(base + "/configs.csv", configurations_of({S + "/calibration.csv", S + "/validation.csv"}));
  testutil::spit(base + "/measure.yaml", campaign_yaml(fake.command_port(), 0.01));
  r = testutil::run_cli({"-q", "calibrate", "measure", base + "/measure.yaml", "--output", M});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  // Calibration rows are waypoints 0..59, validation 60..89.
  const MeasuredSplit split = split_measured(base, M, S, 60);
  EXPECT_GE(split.calibration, 55u);
  EXPECT_GE(split.validation, 27u);
  const double missing = missing_share(M);
  EXPECT_NEAR(missing, 0.05, 0.03);  // 5 % occluded, about 600 observations
  EXPECT_NEAR(json::parse(testutil::slurp(M + "/measure.json"))["median_spread_m"].get<double>(), 0.0003,
              0.0001);  // 4 frames of 0.2 mm per axis: 0.3 mm rms
  id = identify;        // the frames' average: 0.2 mm / sqrt(4) per axis
  id.insert(id.end(), {"--measurements", base + "/mcal.csv", "--validation", base + "/mval.csv", "--validation-truth",
                       base + "/mval_truth.csv", "--noise-mm", "0.1", "--output", I2});
  r = testutil::run_cli(id);
  ASSERT_EQ(r.status, 0) << r.err;
  const double natnet = truth_after_mean_mm(I2);
  std::printf(
      "validation mean against the truth: simulated tracker %.4f mm, fake NatNet (4 frames) %.4f mm; %.1f %% "
      "of the marker observations occluded\n",
      simulated, natnet, 100 * missing);
  EXPECT_LT(simulated, 0.1);
  EXPECT_LT(natnet, 0.1);
  EXPECT_LT(natnet, 1.2 * simulated);  // four frames averaged: no worse than one
  fs::remove_all(base);
}

// `rigid_body: 0`: no asset in Motive, the tool's markers come as an
// unlabelled point cloud in a different order every frame (the fake's
// --unlabelled). Each frame's markers are matched to the layout by their
// distances; the identified model is as good as with the rigid body.
TEST(CalibrateMeasureCli, UnlabelledMarkersAreMatchedByTheLayoutsDistances) {
  const std::string base = testutil::temp_dir("calib-measure-unlabelled");
  const std::string S = base + "/sim", M = base + "/measure", I = base + "/id";
  auto r = testutil::run_cli({"-q", "calibrate", "simulate", "--robot", "panda", "--markers", kMarkers, "--configs",
                              "40", "--validation-configs", "15", "--noise-mm", "0.2", "--seed", "8", "--output", S});
  ASSERT_EQ(r.status, 0) << r.err;
  testutil::FakeNatNet fake(
      scene_of(S + "/truth.json"),
      {"--rate", "240", "--noise", "0.0002", "--drop-fraction", "0.05", "--seed", "9", "--unlabelled", "--arm-journal",
       M + "/journal/journal.jsonl", "--arm-urdf", S + "/true.urdf", "--arm-tool-link", "panda_link8"});
  testutil::spit(base + "/configs.csv", configurations_of({S + "/calibration.csv", S + "/validation.csv"}));
  std::string yaml = campaign_yaml(fake.command_port(), 0.01);
  // The layout is the drawing, 1 mm per axis from the true markers (calibrate simulate's marker_sigma_m):
  // with 3 mm some pairs of a noisy frame fall outside and their markers go unmatched (14.8 % missed here).
  yaml.replace(yaml.find("rigid_body: 1"), 13, "rigid_body: 0\n  match_tolerance_m: 0.006");
  testutil::spit(base + "/measure.yaml", yaml);
  r = testutil::run_cli({"-q", "calibrate", "measure", base + "/measure.yaml", "--output", M});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const MeasuredSplit split = split_measured(base, M, S, 40);
  EXPECT_GE(split.calibration, 36u);
  EXPECT_GE(split.validation, 13u);
  const double missing = missing_share(M);
  EXPECT_NEAR(missing, 0.05, 0.03);
  r = testutil::run_cli({"-q", "calibrate", "identify", "--robot", "panda", "--tool-link", "panda_link8", "--markers",
                         kMarkers, "--measurements", base + "/mcal.csv", "--validation", base + "/mval.csv",
                         "--validation-truth", base + "/mval_truth.csv", "--noise-mm", "0.1", "--output", I});
  ASSERT_EQ(r.status, 0) << r.err;
  const double after = truth_after_mean_mm(I);
  std::printf("unlabelled markers: validation mean against the truth %.4f mm, %.1f %% occluded\n", after,
              100 * missing);
  EXPECT_LT(after, 0.1);
  fs::remove_all(base);
}

TEST(CalibrateMeasureCli, SigkillMidCampaignThenTheSameCommandMeasuresEveryConfigurationOnce) {
  const std::string base = testutil::temp_dir("calib-measure-kill");
  const std::string S = base + "/sim", M = base + "/measure";
  auto r = testutil::run_cli({"-q", "calibrate", "simulate", "--robot", "panda", "--markers", kMarkers, "--configs",
                              "16", "--noise-mm", "0.2", "--seed", "4", "--output", S});
  ASSERT_EQ(r.status, 0) << r.err;
  testutil::FakeNatNet fake(scene_of(S + "/truth.json"), {"--rate", "240", "--noise", "0.0002", "--seed", "6",
                                                          "--arm-journal", M + "/journal/journal.jsonl", "--arm-urdf",
                                                          S + "/true.urdf", "--arm-tool-link", "panda_link8"});
  testutil::spit(base + "/configs.csv", configurations_of({S + "/calibration.csv"}));
  testutil::spit(base + "/measure.yaml", campaign_yaml(fake.command_port(), 0.15));
  const std::vector<std::string> args = {"-q", "calibrate", "measure", base + "/measure.yaml", "--output", M};
  const pid_t pid = testutil::spawn_cli(args, base + "/out", base + "/err");
  bool killed = false;
  for (int i = 0; i < 6000 && !killed; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    int measured = 0;
    for (const auto& l : testutil::lines_of(testutil::slurp(M + "/journal/journal.jsonl")))
      measured += json::parse(l)["type"] == "measured";
    if (measured >= 4) {
      ::kill(pid, SIGKILL);
      killed = true;
    }
  }
  ASSERT_EQ(testutil::wait_status(pid), 128 + SIGKILL) << testutil::slurp(base + "/err");
  ASSERT_TRUE(killed);
  EXPECT_FALSE(fs::exists(M + "/measurements.csv"));
  r = testutil::run_cli(args);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  std::map<int, int> measured;
  for (const auto& l : testutil::lines_of(testutil::slurp(M + "/journal/journal.jsonl"))) {
    const json e = json::parse(l);
    if (e["type"] == "measured") ++measured[e["waypoint"].get<int>()];
  }
  const json mj = json::parse(testutil::slurp(M + "/measure.json"));
  EXPECT_EQ(mj["rows"].get<int>(), static_cast<int>(measured.size()));
  EXPECT_EQ(testutil::lines_of(testutil::slurp(M + "/measurements.csv")).size(), measured.size() + 1);
  for (const auto& [w, n] : measured) EXPECT_EQ(n, 1) << "waypoint " << w;
  EXPECT_GE(measured.size(), 14u);
  // Each row is its own configuration: the joints of row k are configuration w_k's (the simulated driver
  // reaches its targets exactly), and its markers are where the true robot puts them there (0.2 mm noise,
  // 4 frames averaged; the truth of calibrate simulate for that configuration, same tracker frame).
  const auto configs = testutil::lines_of(testutil::slurp(base + "/configs.csv"));
  const auto truth = testutil::lines_of(testutil::slurp(S + "/calibration_truth.csv"));
  const auto rows = testutil::lines_of(testutil::slurp(M + "/measurements.csv"));
  auto numbers = [](const std::string& line) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(c.empty() ? NAN : std::strtod(c.c_str(), nullptr));
    return v;
  };
  size_t k = 1;
  double worst_q = 0, worst_marker = 0;
  for (const auto& [w, n] : measured) {
    const auto row = numbers(rows.at(k++)), q = numbers(configs.at(size_t(w) + 1)),
               t = numbers(truth.at(size_t(w) + 1));
    for (size_t j = 0; j < 7; ++j) worst_q = std::max(worst_q, std::abs(row[j] - q[j]));
    for (size_t j = 7; j < row.size(); j += 3)
      if (std::isfinite(row[j]))
        worst_marker = std::max(worst_marker, std::hypot(row[j] - t[j], row[j + 1] - t[j + 1], row[j + 2] - t[j + 2]));
  }
  std::printf("rows against their configurations: joints within %.2g rad, markers within %.3f mm of the truth\n",
              worst_q, 1e3 * worst_marker);
  EXPECT_LT(worst_q, 1e-9);
  EXPECT_LT(worst_marker, 0.0008);  // 0.1 mm per axis after averaging: 0.8 mm is about 4.6 sigma in 3D
  EXPECT_GT(worst_marker, 0.0);
  fs::remove_all(base);
}

TEST(CalibrateMeasureCli, NoTrackerIsExitTwoBeforeTheArmMoves) {
  const std::string base = testutil::temp_dir("calib-measure-none");
  testutil::spit(base + "/configs.csv", "q1,q2,q3,q4,q5,q6,q7\n0,-0.3,0,-2,0,1.8,0.8\n");
  testutil::spit(base + "/measure.yaml", campaign_yaml(1, 0.01));  // nothing listens on UDP port 1 here
  const auto r = testutil::run_cli({"-q", "calibrate", "measure", base + "/measure.yaml", "--output", base + "/m"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("tracker (NatNet at 127.0.0.1:1)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("measure.yaml"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(base + "/m/measurements.csv"));
  EXPECT_FALSE(fs::exists(base + "/m/journal/journal.jsonl"));
  fs::remove_all(base);
}

// A tracker that stops streaming in the middle: the campaign pauses (exit 3)
// at the configuration it was lost at, which stays pending; what was
// measured is kept and no measurements.csv is written.
TEST(CalibrateMeasureCli, ATrackerThatGoesSilentPausesTheCampaign) {
  const std::string base = testutil::temp_dir("calib-measure-silent");
  const std::string S = base + "/sim", M = base + "/measure";
  auto r = testutil::run_cli({"-q", "calibrate", "simulate", "--robot", "panda", "--markers", kMarkers, "--configs",
                              "16", "--noise-mm", "0.2", "--seed", "4", "--output", S});
  ASSERT_EQ(r.status, 0) << r.err;
  // 240 Hz for 600 frames (2.5 s), then silence; the campaign needs about 0.3 s per configuration.
  testutil::FakeNatNet fake(scene_of(S + "/truth.json"),
                            {"--rate", "240", "--close-after", "600", "--arm-journal", M + "/journal/journal.jsonl",
                             "--arm-urdf", S + "/true.urdf", "--arm-tool-link", "panda_link8"});
  testutil::spit(base + "/configs.csv", configurations_of({S + "/calibration.csv"}));
  std::string yaml = campaign_yaml(fake.command_port(), 0.1);
  yaml += "  frame_timeout_s: 0.3\nexecution: {measure_retries: 1}\n";
  testutil::spit(base + "/measure.yaml", yaml);
  r = testutil::run_cli({"-q", "calibrate", "measure", base + "/measure.yaml", "--output", M});
  EXPECT_EQ(r.status, 3) << r.err << r.out;
  EXPECT_NE(r.out.find("paused: run the same command again (`metrobot calibrate measure"), std::string::npos) << r.out;
  int measured = 0, failed = 0;
  json paused;
  for (const auto& l : testutil::lines_of(testutil::slurp(M + "/journal/journal.jsonl"))) {
    const json e = json::parse(l);
    measured += e["type"] == "measured";
    failed += e["type"] == "failed";
    if (e["type"] == "paused") paused = e;
  }
  EXPECT_GE(measured, 2);
  EXPECT_LT(measured, 16);
  EXPECT_EQ(failed, 0);
  ASSERT_FALSE(paused.is_null());
  EXPECT_NE(paused["payload"]["reason"].get<std::string>().find("device lost"), std::string::npos) << paused.dump();
  EXPECT_NE(paused["payload"]["reason"].get<std::string>().find("no NatNet frames"), std::string::npos)
      << paused.dump();
  EXPECT_FALSE(fs::exists(M + "/measurements.csv"));
  fs::remove_all(base);
}

// The simulated tracker (device type tracker, what `metrobot run` measures
// with): a campaign paused by SIGINT resumes from its journal folder alone,
// its truth file gone (campaign.json keeps its copy; a gone file is fine, an
// edited one is refused), and every configuration is measured once, each
// within the noise of the true robot's markers.
TEST(CalibrateMeasureCli, SimulatedTrackerCampaignResumesWithItsTruthFileGone) {
  const std::string base = testutil::temp_dir("calib-measure-tracker");
  const std::string S = base + "/sim", M = base + "/measure";
  auto r = testutil::run_cli({"-q", "calibrate", "simulate", "--robot", "panda", "--markers", kMarkers, "--configs",
                              "16", "--noise-mm", "0.2", "--seed", "4", "--output", S});
  ASSERT_EQ(r.status, 0) << r.err;
  testutil::spit(base + "/configs.csv", configurations_of({S + "/calibration.csv"}));
  testutil::spit(base + "/measure.yaml",
                 "campaign: {id: tracker-measure, seed: 1}\n"
                 "robot: {urdf: panda, tool_link: panda_link8, true_urdf: sim/true.urdf}\n"
                 "trajectory: {type: joints, file: configs.csv}\n"
                 "driver: {type: simulated, time_scale: 0.1}\n"
                 "device: {type: tracker, truth: sim/truth.json, noise_m: 0.0002, seed: 3}\n");
  const std::vector<std::string> args = {"-q", "calibrate", "measure", base + "/measure.yaml", "--output", M};
  const pid_t pid = testutil::spawn_cli(args, base + "/out", base + "/err");
  for (int i = 0; i < 2000; ++i) {  // pause after the third measurement
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    int measured = 0;
    for (const auto& l : testutil::lines_of(testutil::slurp(M + "/journal/journal.jsonl")))
      measured += json::parse(l)["type"] == "measured";
    if (measured >= 3) break;
  }
  ::kill(pid, SIGINT);
  ASSERT_EQ(testutil::wait_status(pid), 3) << testutil::slurp(base + "/err");
  fs::rename(S + "/truth.json", base + "/truth.json.moved");
  r = testutil::run_cli({"-q", "campaign", "resume", "--journal", M + "/journal"});
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_TRUE(fs::exists(M + "/journal/inputs/truth-truth.json"));
  // An edited truth file is refused, naming it.
  testutil::spit(S + "/truth.json", "{}");
  r = testutil::run_cli({"-q", "campaign", "resume", "--journal", M + "/journal"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("truth.json"), std::string::npos) << r.err;
  fs::rename(base + "/truth.json.moved", S + "/truth.json");
  // The finished campaign's measurement CSV: every configuration once, each at its truth.
  r = testutil::run_cli(args);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  std::map<int, int> measured;
  for (const auto& l : testutil::lines_of(testutil::slurp(M + "/journal/journal.jsonl"))) {
    const json e = json::parse(l);
    if (e["type"] == "measured") ++measured[e["waypoint"].get<int>()];
  }
  for (const auto& [w, n] : measured) EXPECT_EQ(n, 1) << "waypoint " << w;
  const auto rows = testutil::lines_of(testutil::slurp(M + "/measurements.csv"));
  const auto truth = testutil::lines_of(testutil::slurp(S + "/calibration_truth.csv"));
  EXPECT_GE(measured.size(), 14u);
  EXPECT_EQ(rows.size(), measured.size() + 1);
  size_t k = 1;
  double sq = 0;
  int n = 0;
  for (const auto& [w, c] : measured) {
    std::vector<double> a, b;
    for (auto [line, v] : {std::pair{rows.at(k), &a}, std::pair{truth.at(size_t(w) + 1), &b}}) {
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) v->push_back(std::strtod(cell.c_str(), nullptr));
    }
    ++k;
    for (size_t j = 7; j < a.size(); ++j) sq += (a[j] - b[j]) * (a[j] - b[j]), ++n;
  }
  EXPECT_NEAR(std::sqrt(sq / n), 2e-4, 4e-5);  // about 300 coordinates at 0.2 mm
  fs::remove_all(base);
}
