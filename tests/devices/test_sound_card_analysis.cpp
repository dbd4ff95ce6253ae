// The loop-back sweep analysis (sound_card.hpp) on synthetic recordings
// with a known room and latency, and its refusals; the `soundcard` device's
// options as the registry checks them (no card opened).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "jack_loopback_filter.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/devices/sound_card.hpp"

using namespace metrobot;

namespace {

constexpr double kFs = 48000, kPre = 0.25, kTail = 1.0;

signal::SweepParams sweep() {
  signal::SweepParams s;
  s.f1_hz = 50;
  s.f2_hz = 20000;
  s.duration_s = 1.5;
  s.sample_rate_hz = kFs;
  return s;
}

/// drive delayed by `latency` frames, through the room for the microphone
/// (plus `room_delay` frames), with seeded noise.
struct Recording {
  std::vector<double> mic, ref;
};
Recording record(long latency, long room_delay, double mic_gain = 1.0, double ref_gain = 0.9, double noise = 1e-5) {
  const std::vector<double> d = dev::loopback_drive(sweep(), kPre, kTail);
  testutil::LoopFilter f;
  f.design(kFs);
  std::vector<double> room(d.size());
  for (size_t i = 0; i < d.size(); ++i) room[i] = f.step(d[i]);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0, noise);
  Recording r{std::vector<double>(d.size()), std::vector<double>(d.size())};
  for (size_t i = 0; i < d.size(); ++i) {
    const long a = static_cast<long>(i) - latency, b = a - room_delay;
    r.ref[i] = (a >= 0 ? ref_gain * d[a] : 0.0) + n(rng);
    r.mic[i] = (b >= 0 ? mic_gain * room[b] : 0.0) + n(rng);
  }
  return r;
}

std::vector<double> third_octaves() {
  std::vector<double> f;
  for (int k = -10; k <= 10; ++k) f.push_back(1000 * std::pow(2.0, k / 3.0));
  return f;
}

dev::LoopbackAnalysis analyse(const Recording& r) {
  return dev::analyse_loopback_sweep(r.mic, r.ref, sweep(), kPre, kTail, {}, third_octaves());
}

}  // namespace

TEST(SoundCardAnalysis, RecoversTheRoomAndTheLatency) {
  const long latency = 700, room_delay = 12;
  const dev::LoopbackAnalysis a = analyse(record(latency, room_delay));
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_NEAR(a.latency_s, latency / kFs, 1.5 / kFs);
  testutil::LoopFilter f;
  f.design(kFs);
  const auto freqs = third_octaves();
  double db = 0, deg = 0;
  for (size_t k = 0; k < freqs.size(); ++k) {
    // the reference's gain 0.9 divides out: H = room / 0.9
    const auto truth = f.response(freqs[k], kFs) / 0.9 * std::polar(1.0, -2 * M_PI * freqs[k] * room_delay / kFs);
    db = std::max(db, std::abs(20 * std::log10(std::abs(a.response[k] / truth))));
    deg = std::max(deg, std::abs(std::arg(a.response[k] / truth)) * 180 / M_PI);
    EXPECT_GT(a.coherence[k], 0.99) << freqs[k];
  }
  EXPECT_LT(db, 0.01);
  EXPECT_LT(deg, 0.05);
  EXPECT_NEAR(a.reference_peak_fs, 0.9 * sweep().amplitude, 1e-3);
}

TEST(SoundCardAnalysis, RefusesWhatCannotBeTrusted) {
  Recording clipped = record(300, 12, 4.0);
  for (double& x : clipped.mic) x = std::clamp(x, -1.0, 1.0);
  dev::LoopbackAnalysis a = analyse(clipped);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("microphone channel: clipped"), std::string::npos) << a.message;

  a = analyse(record(300, 12, 1.0, 0.0));  // no loop-back: noise alone on the reference
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("no loop-back on the reference channel"), std::string::npos) << a.message;

  a = analyse(record(300, 12, 0.0));  // a dead microphone
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("does not hear the sweep"), std::string::npos) << a.message;

  a = analyse(record(static_cast<long>(0.55 * kFs), 12));  // 0.55 s > tail / 2
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("beyond tail / 2"), std::string::npos) << a.message;

  Recording nan = record(300, 12);
  nan.ref[1000] = NAN;
  a = analyse(nan);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("reference channel: not a finite number"), std::string::npos) << a.message;

  Recording short_rec = record(300, 12);
  short_rec.mic.resize(1000);
  a = analyse(short_rec);
  EXPECT_FALSE(a.ok);
  EXPECT_NE(a.message.find("recorded frames"), std::string::npos) << a.message;
}

TEST(SoundCardAnalysis, DeviceOptionsAreCheckedWithoutOpeningTheCard) {
  auto check = [](nlohmann::json section) {
    dev::DeviceConfig c;
    section["type"] = "soundcard";
    c.section = section;
    c.source = "campaign.yaml";
    dev::check_device_config(dev::DeviceType::SoundCard, c);
  };
  auto field_of = [&](nlohmann::json section) -> std::string {
    try {
      check(section);
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "campaign.yaml");
      return e.field();
    }
    return "";
  };
  EXPECT_EQ(field_of({{"frequencies", "100,1000"}}), "");
  EXPECT_EQ(field_of({}), "device.frequencies");
  EXPECT_EQ(field_of({{"frequencies", "20,1000"}}), "device.frequencies");  // below the sweep's 50 Hz
  EXPECT_EQ(field_of({{"frequencies", "1000"}, {"host_api", "asio"}}), "device.host_api");
  EXPECT_EQ(field_of({{"frequencies", "1000"}, {"reference_channel", 1}}), "device.reference_channel");
  EXPECT_EQ(field_of({{"frequencies", "1000"}, {"sweep", {{"f2", 30000}}}}), "device.sweep.f2");  // above Nyquist
  EXPECT_EQ(field_of({{"frequencies", "1000"}, {"calibration", 0}}), "device.calibration");
  EXPECT_EQ(field_of({{"frequencies", "1000"}, {"tail", 0.5}}), "device.tail");  // unknown key
}
