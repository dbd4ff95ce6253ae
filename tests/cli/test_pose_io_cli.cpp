// Pose CSV round trips and errors, and `metrobot handeye` through the CLI
// (exit status 2 with file, line and field for bad input).
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <algorithm>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/handeye/pose_io.hpp"
#include "metrobot/handeye/simulation.hpp"
#include "metrobot/jobs/handeye_jobs.hpp"

using namespace metrobot;
using namespace metrobot::handeye;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return testsupport::scratch_dir("handeye", name); }
int run(const std::string& args, std::string* err = nullptr) { return testsupport::run_quiet(args, err); }

void write(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

InputError parse_error(const std::string& text) {
  try {
    parse_pose_csv(text, "poses.csv");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return InputError("", 0, "", "");
}

}  // namespace

TEST(HandEyePoseCsv, RoundTripAndNormalisation) {
  SimulationOptions so;
  Rng rng(2);
  const SimulatedData s = simulate_half_sphere(so, rng);
  const PoseFile f = parse_pose_csv(format_pose_csv(s.measured.T_base_flange), "robot.csv");
  ASSERT_EQ(f.poses.size(), 24u);
  EXPECT_EQ(f.lines.front(), 2);
  for (size_t i = 0; i < f.poses.size(); ++i)
    EXPECT_LT((f.poses[i].matrix() - s.measured.T_base_flange[i].matrix()).norm(), 1e-14);
  // |q| = 1.0005 is normalised (within the 1e-3 tolerance).
  const PoseFile g = parse_pose_csv("x,y,z,qx,qy,qz,qw\n0.1,0.2,0.3,0,0,0.70746,0.70746\n", "p.csv");
  EXPECT_NEAR(Eigen::AngleAxisd(g.poses[0].linear()).angle(), M_PI / 2, 1e-12);
  EXPECT_NEAR(g.poses[0].linear().determinant(), 1.0, 1e-14);
}

TEST(HandEyePoseCsv, ErrorsNameFileLineAndField) {
  InputError e = parse_error("x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n0,0,0,0,0,0.5,0.5\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "qx,qy,qz,qw");
  EXPECT_NE(std::string(e.what()).find("poses.csv:3"), std::string::npos) << e.what();
  e = parse_error("x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n");
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.field(), "qw");
  e = parse_error("x,y,z,qx,qy,qz\n0,0,0,0,0,0\n");
  EXPECT_EQ(e.field(), "qw");
  e = parse_error("x,y,z,qx,qy,qz,qw\n0,nan,0,0,0,0,1\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "y");
  e = parse_error("x,y,z,qx,qy,qz,qw\n0,0,0,0,0,zero,1\n");
  EXPECT_EQ(e.field(), "qz");
  const fs::path d = scratch("io");
  write(d / "r.csv", "x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n0,0,0,0,0,0,1\n0,0,0,0,0,0,1\n");
  write(d / "c.csv", "x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n0,0,0,0,0,0,1\n");
  try {
    read_pose_data((d / "r.csv").string(), (d / "c.csv").string());
    ADD_FAILURE();
  } catch (const InputError& ex) {
    EXPECT_EQ(ex.field(), "rows");
    EXPECT_EQ(ex.line(), 4);
    EXPECT_EQ(ex.file(), (d / "r.csv").string());
  }
  fs::remove_all(d);
}

TEST(HandEyeCli, SimulateThenSolveWritesTheTransformAndItsStd) {
  const fs::path d = scratch("cli");
  ASSERT_EQ(run("handeye simulate --seed 4 --output " + (d / "sim").string()), 0);
  const std::string rp = (d / "sim" / "robot_poses.csv").string(), cp = (d / "sim" / "camera_poses.csv").string();
  ASSERT_EQ(
      run("handeye solve --robot-poses " + rp + " --camera-poses " + cp + " --output " + (d / "he.json").string()), 0);
  const auto j = nlohmann::json::parse(read_text_file((d / "he.json").string()));
  const auto t = nlohmann::json::parse(read_text_file((d / "sim" / "truth.json").string()));
  const Iso3 X = from_rows(j["T_flange_camera"].get<std::vector<std::vector<double>>>());
  const Iso3 Xt = from_rows(t["T_flange_camera"].get<std::vector<std::vector<double>>>());
  EXPECT_LT(pose_error(X, Xt).translation_m, 3e-3);
  EXPECT_EQ(j["method"], "refined");
  EXPECT_EQ(j["T_flange_camera_std"]["translation_m"].size(), 3u);
  EXPECT_GT(j["T_flange_camera_std"]["translation_m"][0].get<double>(), 1e-5);
  EXPECT_TRUE(j.contains("T_base_target"));
  EXPECT_TRUE(j["motion_consistency"].contains("note"));
  EXPECT_EQ(t["seed"].get<unsigned long>(), 4u);
  // Eye-to-hand round trip through the CLI.
  ASSERT_EQ(run("handeye simulate --eye-to-hand --seed 4 --output " + (d / "e2h").string()), 0);
  ASSERT_EQ(
      run("handeye solve --eye-to-hand --method shah --robot-poses " + (d / "e2h" / "robot_poses.csv").string() +
          " --camera-poses " + (d / "e2h" / "camera_poses.csv").string() + " --output " + (d / "e2h.json").string()),
      0);
  const auto k = nlohmann::json::parse(read_text_file((d / "e2h.json").string()));
  EXPECT_TRUE(k.contains("T_base_camera"));
  EXPECT_TRUE(k.contains("T_flange_target"));
  fs::remove_all(d);
}

TEST(HandEyeCli, BadInputExitsTwoNamingFileLineField) {
  const fs::path d = scratch("bad");
  ASSERT_EQ(run("handeye simulate --seed 4 --output " + (d / "sim").string()), 0);
  const std::string rp = (d / "sim" / "robot_poses.csv").string(), cp = (d / "sim" / "camera_poses.csv").string();
  const std::string out = " --output " + (d / "out.json").string();
  std::string text = read_text_file(rp), err;
  // Non-unit quaternion on line 5.
  {
    std::vector<std::string> lines;
    std::string l;
    std::istringstream in(text);
    while (std::getline(in, l)) lines.push_back(l);
    lines[4] = "0.5,0.1,0.3,0.5,0.5,0.5,0.6";
    std::string s;
    for (auto& x : lines) s += x + "\n";
    write(d / "nonunit.csv", s);
  }
  EXPECT_EQ(run("handeye solve --robot-poses " + (d / "nonunit.csv").string() + " --camera-poses " + cp + out, &err),
            2);
  EXPECT_NE(err.find("nonunit.csv:5"), std::string::npos) << err;
  EXPECT_NE(err.find("qx,qy,qz,qw"), std::string::npos) << err;
  // Wrong columns.
  write(d / "cols.csv", "x,y,z,qw,qx,qy,qz\n" + text.substr(text.find('\n') + 1));
  EXPECT_EQ(run("handeye solve --robot-poses " + (d / "cols.csv").string() + " --camera-poses " + cp + out, &err), 2);
  EXPECT_NE(err.find("cols.csv:1"), std::string::npos) << err;
  EXPECT_NE(err.find("'qw'"), std::string::npos) << err;
  // Fewer than 3 poses.
  write(d / "r2.csv", "x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n0.1,0,0,0,0,0.2,0.9797958971\n");
  write(d / "c2.csv", "x,y,z,qx,qy,qz,qw\n0,0,0.2,0,0,0,1\n0,0,0.2,0,0,0.2,0.9797958971\n");
  EXPECT_EQ(
      run("handeye solve --robot-poses " + (d / "r2.csv").string() + " --camera-poses " + (d / "c2.csv").string() + out,
          &err),
      2);
  EXPECT_NE(err.find("r2.csv:3"), std::string::npos) << err;
  EXPECT_NE(err.find("'rows'"), std::string::npos) << err;
  EXPECT_NE(err.find("at least 3"), std::string::npos) << err;
  // Row count mismatch.
  EXPECT_EQ(run("handeye solve --robot-poses " + rp + " --camera-poses " + (d / "c2.csv").string() + out, &err), 2);
  EXPECT_NE(err.find("row count mismatch"), std::string::npos) << err;
  // Parallel rotation axes: a single latitude ring (rotation about one vertical axis).
  ASSERT_EQ(run("handeye simulate --latitudes 0.785398 --rolls 0 --seed 4 --output " + (d / "ring").string()), 0);
  EXPECT_EQ(run("handeye solve --robot-poses " + (d / "ring" / "robot_poses.csv").string() + " --camera-poses " +
                    (d / "ring" / "camera_poses.csv").string() + out,
                &err),
            2);
  EXPECT_NE(err.find("robot_poses.csv"), std::string::npos) << err;
  EXPECT_NE(err.find("parallel axes"), std::string::npos) << err;
  EXPECT_NE(err.find("qx,qy,qz,qw"), std::string::npos) << err;
  // Bad flag value.
  EXPECT_EQ(run("handeye solve --method tsai --robot-poses " + rp + " --camera-poses " + cp + out, &err), 2);
  EXPECT_NE(err.find("method"), std::string::npos) << err;
  // Nothing was written by any failing run.
  EXPECT_FALSE(fs::exists(d / "out.json"));
  fs::remove_all(d);
}

namespace {
// The pose file with its quaternions written scalar first (w,x,y,z) under
// the x,y,z,qx,qy,qz,qw header: a common export mistake.
std::string scalar_first(const std::vector<Iso3>& poses) {
  std::string s = "x,y,z,qx,qy,qz,qw\n";
  for (const Iso3& T : poses) {
    Eigen::Quaterniond q(T.linear());
    const Vec3 t = T.translation();
    s += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", t.x(), t.y(), t.z(), q.w(), q.x(),
                     q.y(), q.z());
  }
  return s;
}
}  // namespace

// Issue 17.2: data in the other frame convention, or quaternions scalar first,
// gave "residuals 230.8x the noise model" with exit 0 and a 0.225 mm std. Now:
// exit 2, nothing written, and the message names the mistake it found.
TEST(HandEyeCli, WrongConventionOrQuaternionOrderIsRefusedWithTheCause) {
  const fs::path d = scratch("misfit");
  const std::string out = (d / "out.json").string();
  std::string err;
  // Eye-to-hand data solved as eye-in-hand.
  ASSERT_EQ(run("handeye simulate --eye-to-hand --seed 5 --output " + (d / "e2h").string()), 0);
  EXPECT_EQ(run("handeye solve --robot-poses " + (d / "e2h" / "robot_poses.csv").string() + " --camera-poses " +
                    (d / "e2h" / "camera_poses.csv").string() + " --output " + out,
                &err),
            2);
  EXPECT_NE(err.find("x the noise model"), std::string::npos) << err;
  EXPECT_NE(err.find("add --eye-to-hand"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
  // Quaternions w,x,y,z in both files (eye-in-hand, right mode).
  SimulationOptions so;
  Rng rng(5);
  const SimulatedData s = simulate_half_sphere(so, rng);
  write(d / "r.csv", scalar_first(s.measured.T_base_flange));
  write(d / "c.csv", scalar_first(s.measured.T_camera_target));
  EXPECT_EQ(run("handeye solve --robot-poses " + (d / "r.csv").string() + " --camera-poses " + (d / "c.csv").string() +
                    " --output " + out,
                &err),
            2);
  EXPECT_NE(err.find("x the noise model"), std::string::npos) << err;
  EXPECT_NE(err.find("scalar last (x,y,z,qx,qy,qz,qw)"), std::string::npos) << err;
  EXPECT_EQ(err.find("--eye-to-hand"), std::string::npos) << err;  // the convention was right
  EXPECT_FALSE(fs::exists(out));
  // Rows that do not belong together (the robot positions of other stations,
  // rotations intact, so the rotation-angle check passes): no variant fits,
  // every likely cause is listed.
  std::vector<Iso3> mixed = s.measured.T_base_flange;
  for (size_t i = 0; i < mixed.size(); ++i)
    mixed[i].translation() = s.measured.T_base_flange[(i + 5) % mixed.size()].translation();
  write(d / "r_mixed.csv", format_pose_csv(mixed));
  write(d / "c_ok.csv", format_pose_csv(s.measured.T_camera_target));
  EXPECT_EQ(run("handeye solve --robot-poses " + (d / "r_mixed.csv").string() + " --camera-poses " +
                    (d / "c_ok.csv").string() + " --output " + out,
                &err),
            2);
  EXPECT_NE(err.find("x the noise model"), std::string::npos) << err;
  for (const char* cause : {"frame convention", "--eye-to-hand", "scalar last", "pose pairing"})
    EXPECT_NE(err.find(cause), std::string::npos) << cause << ": " << err;
  EXPECT_FALSE(fs::exists(out));
  // The right convention still solves (exit 0), with a variance factor near 1.
  ASSERT_EQ(run("handeye solve --eye-to-hand --robot-poses " + (d / "e2h" / "robot_poses.csv").string() +
                " --camera-poses " + (d / "e2h" / "camera_poses.csv").string() + " --output " + out),
            0);
  const auto j = nlohmann::json::parse(read_text_file(out));
  EXPECT_LT(j["variance_factor"].get<double>(), 1.5);
  fs::remove_all(d);
}

// Issue 17.19b / 17.16: `simulate --trials N --evaluate` summarises the true
// errors (median, 95th percentile, max; checked against the per-trial
// results), and option errors name the flag the user typed.
TEST(HandEyeCli, SimulateEvaluateSummarisesAndErrorsNameFlags) {
  const fs::path d = scratch("eval");
  jobs::HandeyeSimulateJob job;
  job.trials = 5;
  job.evaluate = true;
  job.seed = 3;
  job.output = (d / "ev").string();
  const auto j = jobs::run_handeye_simulate(job).to_json();
  const auto e = nlohmann::json::parse(read_text_file((d / "ev" / "evaluation.json").string()));
  std::vector<double> t;
  for (const auto& r : e["results"]) t.push_back(r["refined"]["X"]["translation_m"].get<double>());
  std::sort(t.begin(), t.end());
  const auto& sx = j["error_summary"]["refined"]["X"]["translation_m"];
  EXPECT_DOUBLE_EQ(sx["median"].get<double>(), t[2]);
  EXPECT_DOUBLE_EQ(sx["max"].get<double>(), t[4]);
  EXPECT_NEAR(sx["p95"].get<double>(), t[3] + 0.8 * (t[4] - t[3]), 1e-15);
  EXPECT_EQ(e["summary"], j["error_summary"]);
  std::string err;
  EXPECT_EQ(run("handeye simulate --rolls 4 --output " + (d / "bad").string(), &err), 2);
  EXPECT_NE(err.find("--rolls"), std::string::npos) << err;
  EXPECT_EQ(err.find("rolls_rad"), std::string::npos) << err;
  EXPECT_EQ(run("handeye simulate --sigma-camera-translation -1 --output " + (d / "bad").string(), &err), 2);
  EXPECT_NE(err.find("--sigma-camera-translation"), std::string::npos) << err;
  fs::remove_all(d);
}

// --max-sigma0 0 turns the refusal off for a user who knows the noise model is
// far off: the result is written, its stds scaled by the fitted noise.
TEST(HandEyeCli, MaxSigma0ZeroWritesTheScaledResult) {
  const fs::path d = scratch("maxs0");
  ASSERT_EQ(run("handeye simulate --seed 6 --sigma-camera-translation 0.02 --sigma-camera-rotation 0.04 --output " +
                (d / "sim").string()),
            0);
  const std::string in = " --robot-poses " + (d / "sim" / "robot_poses.csv").string() + " --camera-poses " +
                         (d / "sim" / "camera_poses.csv").string();
  std::string err;
  EXPECT_EQ(run("handeye solve" + in + " --output " + (d / "a.json").string(), &err), 2);  // 20x the default model
  EXPECT_FALSE(fs::exists(d / "a.json"));
  ASSERT_EQ(run("handeye solve --max-sigma0 0" + in + " --output " + (d / "b.json").string()), 0);
  const auto j = nlohmann::json::parse(read_text_file((d / "b.json").string()));
  const double s0 = j["residuals"]["sigma0"].get<double>();
  EXPECT_GT(s0, 10);
  EXPECT_NEAR(j["variance_factor"].get<double>(), s0 * s0, 1e-9 * s0 * s0);
  EXPECT_EQ(run("handeye solve --max-sigma0 0.5" + in + " --output " + (d / "c.json").string(), &err), 2);
  EXPECT_NE(err.find("--max-sigma0"), std::string::npos) << err;
  fs::remove_all(d);
}
