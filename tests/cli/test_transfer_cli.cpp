// `metrobot acoustic transfer` end to end: a recordings directory written
// here (WAV + manifest) -> CSV of complex pressures; bad input -> exit 2.
#include <sys/wait.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/acoustic_transfer.hpp"
#include "metrobot/signal/audio_io.hpp"
#include "metrobot/signal/sweep.hpp"
#include "metrobot/signal/synthetic.hpp"

using namespace metrobot;
using namespace metrobot::signal;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return testsupport::scratch_dir("transfer", name); }
int run(const std::string& args, std::string* err = nullptr) { return testsupport::run_quiet(args, err); }

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream f(p);
  f << s;
}

const double kFs = 48000;
const double kCalibration = 2.0;  // Pa per full scale

SweepParams cli_sweep() {
  SweepParams p;
  p.f1_hz = 20;
  p.f2_hz = 20000;
  p.duration_s = 2.0;
  p.sample_rate_hz = kFs;
  p.amplitude = 0.5;
  return p;
}

const char* kYaml =
    "# sweep played by the loudspeaker, recorded from its first sample\n"
    "sample_rate: 48000\n"
    "calibration: 2.0\n"
    "frequencies: [100, 1000, 5000, 10000]\n"
    "sweep:\n"
    "  f1: 20\n"
    "  f2: 20000\n"
    "  duration: 2.0\n"
    "  amplitude: 0.5\n";

struct Point {
  double x, y, z;
};
const std::vector<Point> kPoints = {{0.5, 0, 0}, {0, 0.7, 0}, {0, 0, 0.9}};

// Directory with one 2-channel WAV per point (microphone, loop-back) of a
// loudspeaker at the origin.
fs::path make_recordings(const std::string& name) {
  const fs::path d = scratch(name);
  const auto x = generate_sweep(cli_sweep());
  std::string manifest = "x,y,z,file,channel,reference,reference_channel\n";
  for (size_t i = 0; i < kPoints.size(); ++i) {
    const Point& p = kPoints[i];
    SyntheticOptions so;
    so.system = LinearSystem::loudspeaker_at(std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z), kFs);
    so.snr_db = 60;
    so.seed = 100 + i;
    const auto rec = synthesize_recording(x, kFs, so);
    const std::string wav = "point" + std::to_string(i + 1) + ".wav";
    write_wav((d / wav).string(), {rec.recording, rec.reference}, kFs, SampleFormat::Pcm24);
    manifest += fmt::format("{},{},{},{},1,{},2\n", p.x, p.y, p.z, wav, wav);
  }
  write_text(d / "recordings.csv", manifest);
  write_text(d / "recordings.yaml", kYaml);
  return d;
}

void check_csv(const fs::path& csv, double tol_rel) {
  const std::string text = read_text_file(csv.string());
  EXPECT_EQ(text.substr(0, text.find('\n')), "x,y,z,frequency,re,im");
  const auto rows = acoustics::read_measurements_csv(csv.string());
  ASSERT_EQ(rows.size(), kPoints.size() * 4);
  double worst = 0;
  for (const auto& r : rows) {
    const auto sys = LinearSystem::loudspeaker_at(r.x_m.norm(), kFs);
    const cd want = kCalibration * sys.response(r.frequency_hz, kFs);
    worst = std::max(worst, std::abs(r.pressure_pa / want - 1.0));
  }
  std::printf("%s: largest relative error of P against the known response: %.2e\n", csv.filename().c_str(), worst);
  EXPECT_LT(worst, tol_rel);
}

}  // namespace

TEST(TransferCli, FarinaAndWelchWriteTheExpectedPressures) {
  const fs::path d = make_recordings("ok");
  const fs::path out = d / "out" / "farina.csv";
  std::string err;
  ASSERT_EQ(run("acoustic transfer --recordings " + d.string() + " --output " + out.string(), &err), 0) << err;
  check_csv(out, 2e-3);
  const auto j = nlohmann::json::parse(read_text_file((d / "out" / "farina.json").string()));
  EXPECT_EQ(j["method"], "farina");
  EXPECT_EQ(j["points"].size(), 3u);
  EXPECT_NE(j["convention"].get<std::string>().find("exp(+i omega t)"), std::string::npos);
  for (const auto& p : j["points"]) {
    ASSERT_EQ(p["coherence"].size(), 4u);
    for (const auto& c : p["coherence"]) EXPECT_GT(c.get<double>(), 0.99);
  }
  const fs::path outw = d / "out" / "welch.csv";
  ASSERT_EQ(run("acoustic transfer --method welch --recordings " + d.string() + " --output " + outw.string(), &err), 0)
      << err;
  check_csv(outw, 2e-3);
  const auto jw = nlohmann::json::parse(read_text_file((d / "out" / "welch.json").string()));
  for (const auto& p : jw["points"])
    for (const auto& c : p["coherence"]) EXPECT_GT(c.get<double>(), 0.99);
  // --frequencies overrides the file's list.
  ASSERT_EQ(run("acoustic transfer --recordings " + d.string() + " --frequencies 250,500 --output " +
                (d / "out" / "two.csv").string()),
            0);
  EXPECT_EQ(acoustics::read_measurements_csv((d / "out" / "two.csv").string()).size(), 6u);
  fs::remove_all(d);
}

TEST(TransferCli, BadInputExitsTwoNamingFileAndFieldAndWritesNothing) {
  const fs::path d = make_recordings("bad");
  const std::string man = read_text_file((d / "recordings.csv").string());
  const fs::path out = d / "out.csv";
  auto expect_bad = [&](const std::string& what, const std::vector<std::string>& needles,
                        const std::string& extra = "") {
    std::string err;
    EXPECT_EQ(run("acoustic transfer --recordings " + d.string() + " --output " + out.string() + extra, &err), 2)
        << what;
    for (const auto& n : needles)
      EXPECT_NE(err.find(n), std::string::npos) << what << ": '" << n << "' not in: " << err;
    EXPECT_FALSE(fs::exists(out)) << what;
    EXPECT_FALSE(fs::exists(d / "out.json")) << what;
  };
  // Missing column.
  write_text(d / "recordings.csv", "x,y,file\n0.5,0,point1.wav\n");
  expect_bad("missing column", {"recordings.csv:1", "field 'z'", "missing column"});
  // Missing WAV (row 3 of the file).
  std::string m2 = man;
  m2.replace(m2.find("point2.wav"), 10, "nope.wav");
  write_text(d / "recordings.csv", m2);
  expect_bad("missing wav", {"recordings.csv:3", "field 'file'", "nope.wav"});
  // NaN in a float WAV.
  {
    auto a = read_audio((d / "point2.wav").string());
    a.channels[0][1234] = std::nan("");
    write_wav((d / "nan.wav").string(), a.channels, kFs, SampleFormat::Float);
    std::string m3 = man;
    m3.replace(m3.find("point2.wav,1,point2.wav"), 23, "nan.wav,1,nan.wav");
    write_text(d / "recordings.csv", m3);
    expect_bad("nan", {"nan.wav", "field 'samples'", "frame 1234"});
  }
  // Sample rate differing from the others.
  {
    auto a = read_audio((d / "point3.wav").string());
    write_wav((d / "rate44.wav").string(), a.channels, 44100, SampleFormat::Pcm24);
    std::string m4 = man;
    m4.replace(m4.find("point3.wav,1,point3.wav"), 23, "rate44.wav,1,rate44.wav");
    write_text(d / "recordings.csv", m4);
    expect_bad("sample rate", {"rate44.wav", "field 'sample_rate'", "44100"});
  }
  // A recording shorter than the sweep.
  {
    auto a = read_audio((d / "point1.wav").string());
    for (auto& c : a.channels) c.resize(c.size() / 3);
    write_wav((d / "short.wav").string(), a.channels, kFs, SampleFormat::Pcm24);
    std::string m5 = man;
    m5.replace(m5.find("point1.wav,1,point1.wav"), 23, "short.wav,1,short.wav");
    write_text(d / "recordings.csv", m5);
    expect_bad("short", {"short.wav", "field 'frames'", "shorter than the sweep"});
  }
  // A clipped microphone channel.
  {
    auto a = read_audio((d / "point1.wav").string());
    for (double& v : a.channels[0]) v *= 100;  // write_wav clips at full scale
    write_wav((d / "loud.wav").string(), a.channels, kFs, SampleFormat::Pcm16);
    std::string m6 = man;
    m6.replace(m6.find("point1.wav,1,point1.wav"), 23, "loud.wav,1,loud.wav");
    write_text(d / "recordings.csv", m6);
    expect_bad("clipped", {"loud.wav", "field 'samples'", "clipped"});
  }
  write_text(d / "recordings.csv", man);
  // Welch without a reference column.
  write_text(d / "recordings.csv", "x,y,z,file\n0.5,0,0,point1.wav\n");
  expect_bad("welch without reference", {"recordings.csv:2", "field 'reference'"}, " --method welch");
  // A frequency outside the sweep band, a bad YAML value.
  write_text(d / "recordings.csv", man);
  expect_bad("frequency", {"--frequencies", "outside the sweep band"}, " --frequencies 10");
  write_text(d / "recordings.yaml", std::string(kYaml) + "  fade_in: lots\n");
  expect_bad("yaml", {"recordings.yaml:10", "field 'sweep.fade_in'"});
  fs::remove_all(d);
}

// The campaign-side writer produces a directory the job reads back: 40 dB SNR,
// the weak loudspeaker nonlinearity, a microphone calibration factor.
TEST(TransferJob, SyntheticCampaignDirectoryRoundTrip) {
  const fs::path d = scratch("campaign");
  const Vec3 source(0.1, 0.0, 0.0);
  std::vector<SyntheticPoint> pts;
  for (int i = 0; i < 4; ++i) {
    const double a = 2 * M_PI * i / 4;
    SyntheticPoint p;
    p.x_m = Vec3(0.6 * std::cos(a), 0.6 * std::sin(a), 0.2);
    p.system = LinearSystem::loudspeaker_at((p.x_m - source).norm(), kFs, 0.8);
    pts.push_back(p);
  }
  SyntheticCampaignOptions o;
  o.sweep = cli_sweep();
  o.recording.polynomial = {0.01, 0.005};
  o.recording.snr_db = 40;
  o.recording.seed = 21;
  o.calibration_pa_per_fs = 0.5;
  const auto names = write_synthetic_recordings(d.string(), pts, o);
  ASSERT_EQ(names.size(), 4u);
  EXPECT_EQ(names[0], "point0001.wav");
  jobs::AcousticTransferJob job;
  job.recordings = d.string();
  job.output = (d / "p.csv").string();
  job.frequencies = "100,300,1000,3000,10000";
  const auto j = jobs::run_acoustic_transfer(job).to_json();
  EXPECT_EQ(j["rows"].get<size_t>(), 20u);
  const auto rows = acoustics::read_measurements_csv(job.output);
  double max_db = 0, max_deg = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const cd want = pts[i / 5].system.response(rows[i].frequency_hz, kFs);
    EXPECT_EQ(rows[i].x_m, pts[i / 5].x_m);
    const cd r = rows[i].pressure_pa / want;
    max_db = std::max(max_db, std::abs(20 * std::log10(std::abs(r))));
    max_deg = std::max(max_deg, std::abs(std::arg(r)) * 180 / M_PI);
  }
  std::printf("synthetic campaign -> transfer job (40 dB SNR, nonlinearity, 2 s sweep): max %.4f dB, %.4f deg\n",
              max_db, max_deg);
  EXPECT_LT(max_db, 0.1);
  EXPECT_LT(max_deg, 1.0);
  fs::remove_all(d);
}
