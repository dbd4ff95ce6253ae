// recordings.csv / recordings.yaml readers and the per-point transfer
// functions, against analytic truth.
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "config_doc.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/signal/recordings.hpp"
#include "metrobot/signal/synthetic.hpp"

using namespace metrobot;
using namespace metrobot::signal;

using testutil::documented_rows;

TEST(RecordingsConfigArchive, EveryKeyIsDocumentedWithTheCodesDefault) {
  const auto rows = documented_rows("## Recordings configuration (`recordings.yaml`");
  const auto keys = config::list_keys<RecordingsConfig>();
  ASSERT_EQ(keys.size(), 21u);
  for (const auto& k : keys) {
    auto it = rows.find(k.key);
    ASSERT_NE(it, rows.end()) << "`" << k.key << "` is not documented in docs/CONFIG.md";
    if (!k.value.empty()) {  // frequencies: resolved by the command
      EXPECT_EQ(it->second, k.value) << k.key;
    }
  }
  EXPECT_EQ(rows.size(), keys.size()) << "docs/CONFIG.md documents a key the reader does not accept";
  // The defaults are the libraries' own.
  const RecordingsConfig c;
  EXPECT_EQ(c.sweep.f2_hz, SweepParams{}.f2_hz);
  EXPECT_EQ(c.farina.harmonics, DeconvolutionOptions{}.harmonics);
  EXPECT_EQ(c.welch.segment_length, WelchOptions{}.segment_length);
}

TEST(RecordingsConfigArchive, ReadsValuesAndRefusesUnknownKeysWithTheirLine) {
  const auto c = config::read_config<RecordingsConfig>(
      YAML::Load("calibration: 2.5\nsweep:\n  f1: 50\n  f2: 8000\n  duration: 1.5\nwelch: {segment: 2048}\n"),
      "r.yaml");
  EXPECT_EQ(c.calibration, 2.5);
  EXPECT_EQ(c.sweep.f1_hz, 50);
  EXPECT_EQ(c.sweep.duration_s, 1.5);
  EXPECT_EQ(c.sweep.fade_in_s, SweepParams{}.fade_in_s);  // absent: the default
  EXPECT_EQ(c.welch.segment_length, 2048);
  // The effective configuration reads back to the same.
  const auto r = config::read_config<RecordingsConfig>(YAML::Load(config::write_config(c)), "echo.yaml");
  EXPECT_EQ(config::write_config(r), config::write_config(c));
  try {
    (void)config::read_config<RecordingsConfig>(YAML::Load("sweep:\n  f1: 20\n  f3: 1\n"), "r.yaml");
    FAIL() << "accepted sweep.f3";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "r.yaml");
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "sweep.f3");
  }
}

TEST(RecordingsManifest, ParsesRowsAndNamesTheLineAndColumn) {
  const auto rows = parse_recordings_manifest(
      "# positions in "
      "m\nx,y,z,file,channel,reference,reference_channel\n0.5,0,0.25,a.wav,1,a.wav,2\n\n0,0.7,0,/abs/b.wav,2,,\n",
      "/data", "m.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].line, 3);
  EXPECT_EQ(rows[0].z, 0.25);
  EXPECT_EQ(rows[0].file_path, "/data/a.wav");
  EXPECT_EQ(rows[0].reference_channel, 2);
  EXPECT_TRUE(std::isnan(rows[0].calibration));
  EXPECT_EQ(rows[1].line, 5);
  EXPECT_EQ(rows[1].file_path, "/abs/b.wav");
  EXPECT_EQ(rows[1].channel, 2);
  EXPECT_TRUE(rows[1].reference.empty());
  const std::vector<std::pair<std::string, std::pair<int, std::string>>> bad = {
      {"x,y,file\n", {1, "z"}},                    // missing column
      {"x,y,z,file,gain\n", {1, "gain"}},          // unknown column
      {"x,y,z,file\n1,2,nope,a.wav\n", {2, "z"}},  // not a number
      {"x,y,z,file,channel\n1,2,3,a.wav,0\n", {2, "channel"}},
      {"x,y,z,file,reference\n1,2,3,a.wav,a.wav\n", {2, "reference_channel"}},  // the reference is the channel itself
  };
  for (const auto& [text, want] : bad) {
    try {
      (void)parse_recordings_manifest(text, "/data", "m.csv");
      FAIL() << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "m.csv") << text;
      EXPECT_EQ(e.line(), want.first) << text;
      EXPECT_EQ(e.field(), want.second) << text;
    }
  }
}

// y = g x delayed by d samples: H1 = g e^{-i 2 pi f d / fs}, coherence 1.
TEST(PointTransfer, WelchOfAPureDelayIsTheDelayAndGain) {
  const double fs = 8000, g = 0.3;
  const int d = 25;
  Rng rng(5);
  const auto x = white_noise(static_cast<size_t>(4 * fs), 0.2, rng);
  std::vector<double> y(x.size(), 0.0);
  for (size_t n = d; n < x.size(); ++n) y[n] = g * x[n - d];
  WelchOptions o;
  o.segment_length = 1024;
  const std::vector<double> freqs = {200, 1000, 3000};
  const PointTransfer t = welch_transfer(welch_h1(x, y, fs, o), freqs);
  ASSERT_EQ(t.status, SignalStatus::Ok);
  EXPECT_EQ(t.delay_samples, d);
  EXPECT_GT(t.segments, 10);
  for (size_t k = 0; k < freqs.size(); ++k) {
    const cd want = g * std::exp(cd(0, -2 * M_PI * freqs[k] * d / fs));
    EXPECT_LT(std::abs(t.response[k] - want), 1e-3 * g) << freqs[k];
    EXPECT_GT(t.coherence[k], 0.999) << freqs[k];
  }
}

// The sweep through a gain and a delay, deconvolved: H = g e^{-i 2 pi f tau};
// with the sweep itself as the reference, the ratio.
TEST(PointTransfer, FarinaOfADelayedSweepIsTheDelayAndGain) {
  SweepParams s;
  s.sample_rate_hz = 16000;
  s.f1_hz = 20;
  s.f2_hz = 6000;
  s.duration_s = 3.0;
  const std::vector<double> sweep = generate_sweep(s);
  const double g = 0.5;
  const int d = 40;
  std::vector<double> rec(sweep.size() + 8000, 0.0), ref(sweep.size() + 8000, 0.0);
  for (size_t n = 0; n < sweep.size(); ++n) {
    rec[n + d] = g * sweep[n];
    ref[n] = sweep[n];
  }
  DeconvolutionOptions o;
  const std::vector<double> freqs = {200, 1000, 4000};
  const DeconvolutionResult dm = deconvolve_sweep(rec, s, o), dr = deconvolve_sweep(ref, s, o);
  const PointTransfer alone = farina_transfer(dm, nullptr, s, freqs);
  const PointTransfer ratio = farina_transfer(dm, &dr, s, freqs);
  ASSERT_EQ(alone.status, SignalStatus::Ok);
  ASSERT_EQ(ratio.status, SignalStatus::Ok);
  EXPECT_NEAR(alone.peak_time_s, d / s.sample_rate_hz, 1.0 / s.sample_rate_hz);
  EXPECT_NEAR(ratio.reference_peak_time_s, 0.0, 1.0 / s.sample_rate_hz);
  for (size_t k = 0; k < freqs.size(); ++k) {
    const cd want = g * std::exp(cd(0, -2 * M_PI * freqs[k] * d / s.sample_rate_hz));
    EXPECT_LT(std::abs(alone.response[k] - want), 2e-2 * g) << freqs[k];
    EXPECT_LT(std::abs(ratio.response[k] - want), 1e-3 * g) << freqs[k];
  }
  EXPECT_FALSE(alone.harmonics.empty());  // a linear system: the harmonic responses are far below the linear one
  for (const auto& h : alone.harmonics) EXPECT_LT(h.level_db_re_linear, -40) << h.order;
}
