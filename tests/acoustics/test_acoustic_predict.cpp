// `acoustic predict` and `acoustic evaluate`: jobs and the real binary.
#include <cstdio>
#include <cstdlib>
#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/acoustics/measurement_io.hpp"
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
  const std::string base = (fs::temp_directory_path() / ("mb_acpred_" + std::to_string(::getpid()))).string();
  const int rc = std::system(
      (std::string(METROBOT_BINARY) + " --quiet " + args + " >" + base + ".out 2>" + base + ".err").c_str());
  if (out) *out = read_text_file(base + ".out");
  if (err) *err = read_text_file(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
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
  const auto j = jobs::run_acoustic_evaluate(job);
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
  ASSERT_EQ(run_cli("acoustic mesh sphere --diameter 1.0 --resolution 0.3 --elements P1 --output " + reference_mesh), 0);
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
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + targets + " --method bem-cl --output " +
                        pred,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("not available yet"), std::string::npos) << err;
  EXPECT_EQ(run_cli("acoustic predict --measurements " + meas + " --targets " + targets +
                        " --regularisation fixed:abc --output " + pred,
                    nullptr, &err),
            2);
  EXPECT_EQ(run_cli("acoustic evaluate --predicted " + pred + " --reference " + meas, nullptr, &err), 2);
  EXPECT_NE(err.find("m.csv"), std::string::npos) << err;
  fs::remove_all(d);
}
