// Acoustic campaigns on the runner: trajectory, simulated microphone,
// collection, reconstruction and the noise study, against analytic fields.
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>
#include <tuple>

#include <signal.h>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/sources.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/devices/microphone_device.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/acoustic_report.hpp"
#include "metrobot/pipelines/calibration_sim_arm.hpp"
#include "metrobot/report/surface.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::acoustics;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return testsupport::scratch_dir("jobs", name); }
int run(const std::string& args, std::string* err = nullptr) { return testsupport::run_quiet(args, err); }

const char* kSource = "monopole:0.52,0.01,0.46+pointdipole:0.49,-0.01,0.45,1,0.5,0.2,0.05";

std::string config(const fs::path& dir, const std::string& device_extra = "", const std::string& elements = "P1") {
  const std::string text = fmt::format(
      "campaign: {{id: ac-test, seed: 1}}\n"
      "robot: {{urdf: panda, tool_link: panda_link8, home: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]}}\n"
      "cell: \"{0}/cells/acoustic-stand.yaml\"\n"
      "trajectory: {{type: acoustic_mesh, diameter: 0.5, resolution: 0.1, elements: {2}}}\n"
      "driver: {{type: simulated, time_scale: 0.001, seed: 3}}\n"
      "device: {{type: microphone, source: \"{1}\", frequencies: \"500,1000\", measure_time_s: 0.1, "
      "settle_time_s: 0.1, seed: 4{3}}}\n",
      METROBOT_DATA_DIR, kSource, elements, device_extra);
  const fs::path p = dir / "campaign.yaml";
  write_file_atomic(p.string(), text);
  return p.string();
}

}  // namespace

TEST(AcousticCampaign, MeasuresReachablePointsAndReconstructsTheField) {
  const fs::path d = scratch("campaign");
  jobs::AcousticCampaignJob job;
  job.config = config(d);
  job.output = (d / "out").string();
  const auto r = jobs::run_acoustic_campaign(job);
  const auto s = r.summary.to_json();
  ASSERT_TRUE(s.contains("frequencies"));
  const int points = s["points"].get<int>();
  EXPECT_EQ(points, 92);  // P1 geodesic sphere, frequency 3
  EXPECT_EQ(s["measured"].get<int>() + s["skipped"].get<int>() + s["failed"].get<int>(), points);
  EXPECT_GT(s["measured"].get<int>(), points / 3);  // the Panda reaches a good part of the sphere
  EXPECT_GT(s["skipped"].get<int>(), 0);            // ... but not the far side and the stand's foot
  // Every measured row is the analytic field at its point (noise-free device).
  const auto rows = read_measurements_csv((d / "out" / "measurements.csv").string());
  ASSERT_EQ(rows.size(), 2u * s["measured"].get<size_t>());
  const auto src = parse_source_spec(kSource);
  for (const auto& row : rows)
    EXPECT_LT(std::abs(row.pressure_pa - pressure(src, row.x_m, row.frequency_hz, Medium{})), 1e-9);
  // Reconstruction from the partial sphere predicts the circle within a few per cent.
  for (const auto& f : s["frequencies"]) EXPECT_LT(f["relative_l2_error"].get<double>(), 0.05) << f.dump();
  const std::string html = read_text_file((d / "out" / "report.html").string());
  EXPECT_NE(html.find("Directivity balloon"), std::string::npos);
  EXPECT_NE(html.find("Measured phase"), std::string::npos);
  // Running the same command again resumes the finished campaign: nothing re-measured.
  const auto again = jobs::run_acoustic_campaign(job);
  EXPECT_EQ(again.summary.to_json()["measured"], s["measured"]);
  fs::remove_all(d);
}

TEST(AcousticCampaign, DeviceDrawsDependOnlyOnTheWaypoint) {
  const fs::path d = scratch("device");
  nlohmann::json sec = {{"source", kSource},
                        {"frequencies", "1000"},
                        {"sigma_measure", 0.05},
                        {"sigma_position", 0.001},
                        {"measure_time_s", 0.0},
                        {"settle_time_s", 0.0},
                        {"seed", 9}};
  auto dev = dev::make_microphone_device(dev::MicrophoneDeviceOptions::from_json(sec, "test"));
  exec::MeasurementRequest q;
  q.waypoint_id = 3;
  q.T_base_tool.translation() = Vec3(0.5, 0.25, 0.45);
  q.data_dir = d.string();
  auto a = dev->measure(q);
  ASSERT_EQ(a.status, exec::MeasureStatus::Ok);
  const std::string first = read_text_file((d / a.files[0].path).string());
  q.attempt = 2;
  auto b = dev->measure(q);
  EXPECT_EQ(read_text_file((d / b.files[0].path).string()), first);
  EXPECT_EQ(a.files[0].sha256, b.files[0].sha256);
  q.waypoint_id = 4;
  auto c = dev->measure(q);
  EXPECT_NE(c.files[0].sha256, a.files[0].sha256);
  fs::remove_all(d);
}

TEST(AcousticCampaign, CollectRefusesAlteredDataAndBadConfigsNameTheKey) {
  const fs::path d = scratch("collect");
  const std::string cfg = config(d);
  ASSERT_EQ(run("campaign run " + cfg + " --journal " + (d / "j").string()), 0);
  ASSERT_EQ(run("acoustic collect --journal " + (d / "j").string() + " --output " + (d / "m.csv").string()), 0);
  EXPECT_GT(read_measurements_csv((d / "m.csv").string()).size(), 20u);
  // Alter one data file: its checksum no longer matches the journal.
  fs::path victim;
  for (const auto& e : fs::directory_iterator(d / "j" / "data")) victim = e.path();
  {
    std::ofstream f(victim, std::ios::app);
    f << "0.1,0.2,0.3,1000,1,1\n";
  }
  std::string err;
  EXPECT_EQ(run("acoustic collect --journal " + (d / "j").string() + " --output " + (d / "m2.csv").string(), &err), 2);
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "m2.csv"));
  // Bad device sections: exit 2, file:line and the key.
  const std::string bad1 = config(d, ", sigma_measure: -0.1");
  EXPECT_EQ(run("campaign run " + bad1 + " --journal " + (d / "b1").string(), &err), 2);
  EXPECT_NE(err.find("device.sigma_measure"), std::string::npos) << err;
  EXPECT_NE(err.find("campaign.yaml:6"), std::string::npos) << err;
  const std::string bad2 = config(d, ", frequencies: \"0,1000\"");
  EXPECT_EQ(run("campaign run " + bad2 + " --journal " + (d / "b2").string(), &err), 2);
  EXPECT_NE(err.find("device.frequencies"), std::string::npos) << err;
  const std::string bad3 = config(d, "", "P2");
  EXPECT_EQ(run("campaign run " + bad3 + " --journal " + (d / "b3").string(), &err), 2);
  EXPECT_NE(err.find("trajectory.elements"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "b1" / "campaign.json"));
  fs::remove_all(d);
}

TEST(AcousticNoiseStudy, UnbiasedErrorFallsWithPointsAndTheSeedModelShrinksAmplitudes) {
  pipelines::NoiseStudyOptions o;
  o.edges_m = {0.12, 0.07, 0.045};
  o.trials = 6;
  const auto r = pipelines::run_noise_study(o);
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_LT(r.points[0], r.points[2]);
  EXPECT_GT(r.error_unbiased[0], r.error_unbiased[1]);
  EXPECT_GT(r.error_unbiased[1], r.error_unbiased[2]);
  // Unbiased: the mean predicted amplitude is the true one (least squares is
  // linear and unbiased); the seed's model (phase sigma 2 pi 0.05) shrinks it
  // by exp(-sigma_phi^2 / 2) = 0.952 (the 4.8 %) at every count.
  const double sphi = 2 * M_PI * 0.05;
  EXPECT_NEAR(r.expected_biased_gain, std::exp(-0.5 * sphi * sphi), 1e-12);
  EXPECT_NEAR(r.expected_biased_gain, 0.952, 1e-3);
  for (size_t i = 0; i < r.points.size(); ++i) {
    EXPECT_NEAR(r.gain_unbiased[i], 1.0, 5e-3);
    EXPECT_NEAR(r.gain_biased[i], r.expected_biased_gain, 1e-2);
  }
  // ... so its error stays above the bias floor while the unbiased one falls below it.
  EXPECT_GT(r.error_biased.back(), 1 - r.expected_biased_gain);
  EXPECT_LT(r.error_unbiased.back(), 0.5 * r.error_biased.back());
  EXPECT_NE(r.html.find("<svg"), std::string::npos);
}

TEST(SurfacePictures, MapAndBalloonDrawEveryFacetWithItsColour) {
  using namespace metrobot::report;
  EXPECT_EQ(color_of(0.0, ColorMap::Viridis), "#440154");
  EXPECT_EQ(color_of(1.0, ColorMap::Viridis), "#fde725");
  EXPECT_EQ(color_of(0.25, ColorMap::Cyclic), color_of(1.25, ColorMap::Cyclic));
  std::vector<Facet> f(2);
  f[0].corners = {P3{1, 0, 0}, P3{0, 1, 0}, P3{0, 0, 1}};
  f[0].value = 0;
  f[1].corners = {P3{-1, 0, 0}, P3{0, 0, -1}, P3{0, -1, 0}};  // outward (counter-clockwise seen from outside)
  f[1].value = 1;
  SurfaceMapOptions so;
  const std::string m = surface_map(f, so);
  EXPECT_NE(m.find("#440154"), std::string::npos);
  EXPECT_NE(m.find("#fde725"), std::string::npos);
  BalloonOptions bo;
  const std::string b = balloon(f, bo);
  size_t polys = 0;
  for (size_t p = b.find("<polygon"); p != std::string::npos; p = b.find("<polygon", p + 1)) ++polys;
  EXPECT_EQ(polys, 1u);  // the octant facing away from the default view is hidden
  bo.view_azimuth_rad += M_PI;
  bo.view_elevation_rad = -bo.view_elevation_rad;
  const std::string b2 = balloon(f, bo);
  EXPECT_NE(b2.find("#fde725"), std::string::npos);  // now the other one shows, with the max colour
}

TEST(SurfacePictures, MeshViewCullsBackFacesAndColoursByValue) {
  using namespace metrobot::report;
  // A closed tetrahedron, outward winding: from any direction 1-3 faces show.
  const P3 a{1, 1, 1}, b{1, -1, -1}, c{-1, 1, -1}, d{-1, -1, 1};
  std::vector<Facet> f(4);
  f[0].corners = {a, b, c};
  f[1].corners = {a, d, b};
  f[2].corners = {a, c, d};
  f[3].corners = {b, d, c};
  for (int i = 0; i < 4; ++i) f[i].value = i;
  MeshViewOptions o;
  o.vmin = 0;
  o.vmax = 3;
  o.view_azimuth_rad = M_PI / 4;
  o.view_elevation_rad = std::atan(1 / std::sqrt(2.0));  // looking from (1, 1, 1): faces 0, 1, 2 face the viewer
  const std::string s = mesh_view(f, o);
  size_t polys = 0;
  for (size_t p = s.find("<polygon"); p != std::string::npos; p = s.find("<polygon", p + 1)) ++polys;
  EXPECT_EQ(polys, 3u);
  // Each face is its value's colour darkened by its facing: all three make cos = 1/3 with the view.
  const double light = 0.55 + 0.45 / 3.0;
  auto shaded = [&](double t) {
    const std::string c = color_of(t, ColorMap::Viridis);
    int v[3];
    for (int k = 0; k < 3; ++k)
      v[k] = static_cast<int>(std::lround(std::stoi(c.substr(1 + 2 * k, 2), nullptr, 16) * light));
    return fmt::format("#{:02x}{:02x}{:02x}", v[0], v[1], v[2]);
  };
  for (int i = 0; i < 3; ++i) EXPECT_NE(s.find("fill=\"" + shaded(i / 3.0) + "\""), std::string::npos) << i;
  EXPECT_EQ(s.find("fill=\"" + shaded(1.0) + "\""), std::string::npos);  // face 3 (value 3) is hidden
}

// Issue 17.8: Ctrl-C on `acoustic campaign` pauses after the current
// measurement (exit 3, a `paused` event, the resume command printed) instead
// of killing it; the same command then finishes the campaign.
TEST(AcousticCampaign, SigintPausesAndTheSameCommandResumes) {
  const fs::path d = scratch("sigint");
  std::string cfg = config(d);
  {  // slow the simulated hardware down so that the signal lands mid-campaign
    std::string text = read_text_file(cfg);
    text.replace(text.find("time_scale: 0.001"), 17, "time_scale: 0.02");
    write_file_atomic(cfg, text);
  }
  const fs::path out = d / "out", log = d / "log.txt";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd = std::string(METROBOT_BINARY) + " acoustic campaign " + cfg + " --output " + out.string() +
                            " >" + log.string() + " 2>&1";
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for the first measured waypoint, then press Ctrl-C.
  const fs::path journal = out / "journal" / "journal.jsonl";
  bool measuring = false;
  for (int i = 0; i < 600 && !measuring; ++i) {
    ::usleep(50000);
    measuring = fs::exists(journal) && read_text_file(journal.string()).find("\"measured\"") != std::string::npos;
  }
  ASSERT_TRUE(measuring) << "no measurement within 30 s";
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by a signal instead of pausing";
  EXPECT_EQ(WEXITSTATUS(status), 3);
  const std::string printed = read_text_file(log.string());
  EXPECT_NE(printed.find("resume with `metrobot acoustic campaign"), std::string::npos) << printed;
  const std::string events = read_text_file(journal.string());
  EXPECT_NE(events.find("\"paused\""), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "report.html"));  // paused: nothing but the journal
  // The same command resumes and finishes; every point is measured once.
  ASSERT_EQ(run("acoustic campaign " + cfg + " --output " + out.string()), 0);
  EXPECT_TRUE(fs::exists(out / "report.html"));
  const auto collected = jobs::collect_acoustic_campaign((out / "journal").string());
  std::set<int> unique(collected.measured_waypoints.begin(), collected.measured_waypoints.end());
  EXPECT_EQ(unique.size(), collected.measured_waypoints.size());
  EXPECT_TRUE(collected.pending.empty());
}

// Issue 10.4: the acoustic campaign never moved the true robot: the
// microphone sampled the field at the commanded pose. With robot.true_urdf
// the microphone stands where the true arm puts the tool link (base and
// flange constants registered out), while the rows keep the believed point.
TEST(AcousticCampaign, MicrophoneStandsWhereTheTrueArmPutsIt) {
  const fs::path d = scratch("truearm");
  ASSERT_EQ(run(std::string("calibrate simulate --robot panda --markers ") + METROBOT_DATA_DIR +
                "/tools/markers7.yaml --configs 3 --validation-configs 1 --seed 2 --output " + (d / "sim").string()),
            0);
  const RobotModel model = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf");
  const KinematicChain chain = model.chain("panda_link8");
  // The nominal model's stated error (5 mm) with the arm's repeatability: the survey fits.
  calib::ModelError me;
  me.translation_m = calib::kUncalibratedModelError_m;
  me.rotation_rad = me.translation_m / 0.5;
  auto arm = pipelines::load_true_arm(chain, (d / "sim" / "true.urdf").string(), "panda_link8", me,
                                      calib::kRobotRepeatabilityTranslation_m, calib::kRobotRepeatabilityRotation_rad,
                                      5, "test");
  EXPECT_LT(arm->survey.sigma0, 5);
  EXPECT_EQ(arm->survey.configurations, calib::kSurveyConfigurations);
  nlohmann::json sec = {
      {"source", kSource}, {"frequencies", "1000,1500"}, {"measure_time_s", 0.0}, {"settle_time_s", 0.0}, {"seed", 9}};
  auto opt = dev::MicrophoneDeviceOptions::from_json(sec, "test");
  opt.arm.true_mount = [arm](const Eigen::VectorXd& q) { return Eigen::Isometry3d(arm->tool_pose(q)); };
  auto dev = dev::make_microphone_device(opt);
  const auto src = parse_source_spec(kSource);
  Eigen::VectorXd q(7);
  q << 0.1, -0.3, 0.05, -2.2, 0.1, 1.9, 0.6;
  exec::MeasurementRequest req;
  req.waypoint_id = 1;
  req.q = q;
  req.T_base_tool = forward_kinematics(chain, q);
  req.data_dir = d.string();
  const auto reply = dev->measure(req);
  ASSERT_EQ(reply.status, exec::MeasureStatus::Ok) << reply.message;
  const auto rows = parse_measurements_csv(read_text_file((d / reply.files[0].path).string()), "wp");
  ASSERT_EQ(rows.size(), 2u);
  const Vec3 believed = req.T_base_tool.translation(), truth = arm->tool_pose(q).translation();
  const double offset = (truth - believed).norm();
  EXPECT_GT(offset, 2e-4);  // the simulated kinematic error: a few mm, not zero...
  EXPECT_LT(offset, 0.02);  // ... and not a misplaced robot
  for (const auto& r : rows) {
    EXPECT_LT((r.x_m - believed).norm(), 1e-12);  // recorded where the software believes it is
    const cd at_truth = pressure(src, truth, r.frequency_hz, Medium{});
    const cd at_belief = pressure(src, believed, r.frequency_hz, Medium{});
    EXPECT_LT(std::abs(r.pressure_pa - at_truth), 1e-12 * std::abs(at_truth));
    EXPECT_GT(std::abs(r.pressure_pa - at_belief), 1e-3 * std::abs(at_truth));
  }
  fs::remove_all(d);
}

// Issue 17.4: `acoustic campaign --circle-radius 0.05` predicted inside the
// source region (relative errors 1.1-6.4) and exited 0. Now it says so and
// exits 5 with reliable: false; the default circle stays reliable.
TEST(AcousticCampaign, PredictionCircleInsideTheSourceRegionIsUnreliable) {
  const fs::path d = scratch("inside");
  const std::string cfg = config(d);
  std::string err;
  const std::string out = (d / "out").string();
  EXPECT_EQ(run("acoustic campaign " + cfg + " --output " + out + " --circle-radius 0.05", &err), 5) << err;
  auto s = nlohmann::json::parse(read_text_file(out + "/summary.json"));
  EXPECT_FALSE(s["reliable"].get<bool>());
  ASSERT_FALSE(s["reliability_issues"].empty());
  EXPECT_NE(s["reliability_issues"][0].get<std::string>().find("--circle-radius"), std::string::npos);
  EXPECT_EQ(run("acoustic campaign " + cfg + " --output " + out, &err), 0) << err;  // resumes, 0.5 m circle
  s = nlohmann::json::parse(read_text_file(out + "/summary.json"));
  EXPECT_TRUE(s["reliable"].get<bool>());
  fs::remove_all(d);
}

// A campaign on the true arm that is paused and resumed after the true URDF
// was deleted measures exactly what an uninterrupted one does: the survey's
// inputs (the journal's copy of the URDF, the model error recorded with the
// plan) are part of the durable state, not re-read from disk.
TEST(AcousticCampaign, TrueArmCampaignResumesFromTheJournalAlone) {
  const fs::path d = scratch("trueresume");
  ASSERT_EQ(run(std::string("calibrate simulate --robot panda --markers ") + METROBOT_DATA_DIR +
                "/tools/markers7.yaml --configs 3 --validation-configs 1 --seed 2 --output " + (d / "sim").string()),
            0);
  auto make = [&](const std::string& name) {
    fs::create_directories(d / name);
    fs::copy_file(d / "sim" / "true.urdf", d / name / "true.urdf");
    std::string text = read_text_file(config(d / name));
    text.replace(text.find("tool_link: panda_link8"), 22, "tool_link: panda_link8, true_urdf: true.urdf");
    text.replace(text.find("time_scale: 0.001"), 17, "time_scale: 0.01");
    write_file_atomic((d / name / "campaign.yaml").string(), text);
    return (d / name / "campaign.yaml").string();
  };
  const std::string straight = make("straight"), paused = make("paused");
  ASSERT_EQ(run("acoustic campaign " + straight + " --output " + (d / "straight" / "out").string()), 0);
  // Pause after a few measurements (the runner's stop flag, as Ctrl-C sets it).
  std::atomic<bool> stop{false};
  std::thread presser([&] {
    const fs::path j = d / "paused" / "out" / "journal" / "journal.jsonl";
    for (int i = 0; i < 600 && !stop; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (fs::exists(j)) {
        const std::string t = read_text_file(j.string());
        size_t n = 0;
        for (size_t at = t.find("\"measured\""); at != std::string::npos; at = t.find("\"measured\"", at + 1)) ++n;
        if (n >= 5) stop = true;
      }
    }
  });
  jobs::AcousticCampaignJob job;
  job.config = paused;
  job.output = (d / "paused" / "out").string();
  job.stop_flag = &stop;
  const auto first = jobs::run_acoustic_campaign(job);
  presser.join();
  ASSERT_EQ(first.summary.to_json().value("exit_status", 0), 3) << first.summary.to_json().dump();
  fs::remove(d / "paused" / "true.urdf");  // the journal holds its copy
  job.stop_flag = nullptr;
  const auto second = jobs::run_acoustic_campaign(job);
  ASSERT_TRUE(second.summary.to_json().contains("frequencies")) << second.summary.to_json().dump();
  // Every point both campaigns measured reads the same (the two plan on their
  // own, so OMPL's time limit under load may leave a point reachable in one only).
  std::map<std::tuple<double, double, double, double>, cd> a, b;
  for (const auto& r : read_measurements_csv((d / "paused" / "out" / "measurements.csv").string()))
    a[{r.x_m.x(), r.x_m.y(), r.x_m.z(), r.frequency_hz}] = r.pressure_pa;
  for (const auto& r : read_measurements_csv((d / "straight" / "out" / "measurements.csv").string()))
    b[{r.x_m.x(), r.x_m.y(), r.x_m.z(), r.frequency_hz}] = r.pressure_pa;
  size_t common = 0;
  for (const auto& [k, p] : a)
    if (auto it = b.find(k); it != b.end()) {
      ++common;
      EXPECT_EQ(p, it->second);  // bit for bit: the arm stands where it stood
    }
  EXPECT_GE(common, 9 * std::max(a.size(), b.size()) / 10);
  fs::remove_all(d);
}
