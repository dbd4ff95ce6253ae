// WAV input through libsndfile: round trips and input errors.
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>
#include <sndfile.h>

#include "metrobot/core/error.hpp"
#include "metrobot/signal/audio_io.hpp"

using namespace metrobot;
using namespace metrobot::signal;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("metrobot_signal_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Writes interleaved frames with libsndfile directly (independent of
// encode_wav), from integers / floats so that the expected values are exact.
template <typename T>
void sf_write(const fs::path& p, int format, int rate, int channels, const std::vector<T>& inter) {
  SF_INFO info{};
  info.samplerate = rate;
  info.channels = channels;
  info.format = SF_FORMAT_WAV | format;
  SNDFILE* f = sf_open(p.c_str(), SFM_WRITE, &info);
  ASSERT_NE(f, nullptr) << sf_strerror(nullptr);
  const sf_count_t frames = static_cast<sf_count_t>(inter.size() / static_cast<size_t>(channels));
  sf_count_t put = 0;
  if constexpr (std::is_same_v<T, short>)
    put = sf_writef_short(f, inter.data(), frames);
  else if constexpr (std::is_same_v<T, int>)
    put = sf_writef_int(f, inter.data(), frames);
  else
    put = sf_writef_float(f, inter.data(), frames);
  ASSERT_EQ(put, frames);
  sf_close(f);
}
}  // namespace

TEST(AudioIo, RoundTripInt16Int24FloatMultiChannel) {
  const fs::path d = scratch("wav");
  const int channels = 3, frames = 4801, rate = 96000;
  auto value = [](int i, int ch) { return 0.9 * std::sin(0.001 * i * (ch + 1) + ch); };
  for (const char* name : {"PCM_16", "PCM_24", "FLOAT"}) {
    const fs::path p = d / (std::string(name) + ".wav");
    std::vector<double> want(static_cast<size_t>(channels * frames));
    const std::string n = name;
    if (n == "PCM_16") {
      std::vector<short> q(want.size());
      for (size_t k = 0; k < q.size(); ++k) {
        q[k] = static_cast<short>(
            std::lround(value(static_cast<int>(k) / channels, static_cast<int>(k) % channels) * 32767));
        want[k] = q[k] / 32768.0;
      }
      sf_write(p, SF_FORMAT_PCM_16, rate, channels, q);
    } else if (n == "PCM_24") {
      std::vector<int> q(want.size());
      for (size_t k = 0; k < q.size(); ++k) {
        const long v = std::lround(value(static_cast<int>(k) / channels, static_cast<int>(k) % channels) * 8388607);
        q[k] = static_cast<int>(v * 256);  // sf_writef_int: the top 24 bits go to the file
        want[k] = static_cast<double>(v) / 8388608.0;
      }
      sf_write(p, SF_FORMAT_PCM_24, rate, channels, q);
    } else {
      std::vector<float> q(want.size());
      for (size_t k = 0; k < q.size(); ++k) {
        q[k] = static_cast<float>(value(static_cast<int>(k) / channels, static_cast<int>(k) % channels));
        want[k] = q[k];
      }
      sf_write(p, SF_FORMAT_FLOAT, rate, channels, q);
    }
    const AudioData a = read_audio(p.string());
    EXPECT_EQ(a.format, name);
    EXPECT_EQ(a.sample_rate_hz, rate);
    ASSERT_EQ(a.channels.size(), 3u);
    ASSERT_EQ(a.frames(), static_cast<size_t>(frames));
    double worst = 0;
    for (int i = 0; i < frames; ++i)
      for (int ch = 0; ch < channels; ++ch)
        worst = std::max(worst, std::abs(a.channels[static_cast<size_t>(ch)][static_cast<size_t>(i)] -
                                         want[static_cast<size_t>(i * channels + ch)]));
    EXPECT_EQ(worst, 0.0) << name;
    const AudioInfo info = probe_audio(p.string());
    EXPECT_EQ(info.channels, 3);
    EXPECT_EQ(info.frames, frames);
  }
  // encode_wav (in memory, virtual I/O) reads back with libsndfile too.
  std::vector<std::vector<double>> ch = {{0.5, -0.25, 0.125, 0.0}, {1.5, -2.0, 0.0, 0.25}};  // 2nd clips
  write_wav((d / "enc.wav").string(), ch, 44100, SampleFormat::Pcm24);
  const AudioData b = read_audio((d / "enc.wav").string());
  EXPECT_EQ(b.sample_rate_hz, 44100);
  EXPECT_EQ(b.format, "PCM_24");
  EXPECT_EQ(b.channels[0], ch[0]);
  EXPECT_NEAR(b.channels[1][0], 1.0, 2.0 / 8388608);  // clipped at full scale, not wrapped
  EXPECT_NEAR(b.channels[1][1], -1.0, 2.0 / 8388608);
  fs::remove_all(d);
}

TEST(AudioIo, InputErrorsNameFileAndField) {
  const fs::path d = scratch("wav_err");
  try {
    read_audio((d / "missing.wav").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "file");
    EXPECT_NE(std::string(e.what()).find("missing.wav"), std::string::npos);
  }
  {
    FILE* f = std::fopen((d / "junk.wav").c_str(), "w");
    std::fputs("not a wav file at all", f);
    std::fclose(f);
    EXPECT_THROW(read_audio((d / "junk.wav").string()), InputError);
  }
  std::vector<double> x(1000, 0.1);
  x[500] = std::nan("");
  try {
    check_recording(x, "a.wav", 2);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "samples");
    EXPECT_EQ(e.file(), "a.wav");
    EXPECT_NE(e.value().find("frame 500 of channel 2"), std::string::npos) << e.what();
  }
  x[500] = 0.1;
  x[700] = x[701] = x[702] = 1.0;  // three samples at full scale
  try {
    check_recording(x, "a.wav", 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("clipped"), std::string::npos);
    EXPECT_NE(e.value().find("frame 700"), std::string::npos) << e.what();
  }
  EXPECT_THROW(check_recording(std::vector<double>(100, 0.0), "s.wav", 1), InputError);  // silent
  EXPECT_THROW(check_recording({}, "e.wav", 1), InputError);                             // empty
  x[700] = x[701] = x[702] = 0.1;
  EXPECT_NO_THROW(check_recording(x, "a.wav", 1));
  fs::remove_all(d);
}

// Issue 10.9: a header announcing a huge frame count must not be allocated
// before reading. libsndfile clamps a WAV data chunk to the file, but takes a
// FLAC STREAMINFO sample count as it is: patched to 2^36 - 1 frames (1 TB of
// doubles), the old reader died of bad_alloc (exit 1). Now memory follows the
// samples present and the lie is an InputError naming the file and field.
TEST(AudioIo, HeaderAnnouncingHugeFrameCountIsAnInputErrorNotAnAllocation) {
  const fs::path d = scratch("wav_huge");
  const std::string p = (d / "huge.flac").string();
  {
    SF_INFO info{};
    info.samplerate = 48000;
    info.channels = 2;
    info.format = SF_FORMAT_FLAC | SF_FORMAT_PCM_16;
    SNDFILE* f = sf_open(p.c_str(), SFM_WRITE, &info);
    ASSERT_NE(f, nullptr);
    std::vector<double> x(2000);
    for (size_t i = 0; i < x.size(); ++i) x[i] = 0.5 * std::sin(0.01 * double(i));
    ASSERT_EQ(sf_writef_double(f, x.data(), 1000), 1000);
    sf_close(f);
  }
  const AudioData good = read_audio(p);
  ASSERT_EQ(good.frames(), 1000u);
  {  // STREAMINFO's 36-bit total sample count: low nibble of byte 21, bytes 22-25
    std::FILE* f = std::fopen(p.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    unsigned char b[26];
    ASSERT_EQ(std::fread(b, 1, 26, f), 26u);
    ASSERT_EQ(std::string(reinterpret_cast<char*>(b), 4), "fLaC");
    b[21] |= 0x0F;
    b[22] = b[23] = b[24] = b[25] = 0xFF;
    std::fseek(f, 0, SEEK_SET);
    std::fwrite(b, 1, 26, f);
    std::fclose(f);
  }
  ASSERT_EQ(probe_audio(p).frames, 68719476735L);  // the header's claim
  try {
    (void)read_audio(p);
    ADD_FAILURE() << "a file holding 1000 of 68719476735 announced frames was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), p);
    EXPECT_EQ(e.field(), "frames");
    EXPECT_NE(e.message().find("1000"), std::string::npos) << e.what();
  }
}
