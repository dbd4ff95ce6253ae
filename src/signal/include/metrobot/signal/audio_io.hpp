#pragma once
// Audio files through libsndfile (WAV and whatever else libsndfile reads:
// FLAC, AIFF, ...). Samples are in full scale (FS): integer formats are
// normalised to [-1, 1) (int16 32767 -> 32767/32768), float formats are
// returned as stored.
#include <string>
#include <vector>

namespace metrobot::signal {

struct AudioData {
  std::string path;
  double sample_rate_hz = 0.0;
  std::vector<std::vector<double>> channels;  ///< channels[c][frame]
  std::string format;                         ///< "PCM_16", "PCM_24", "PCM_32", "FLOAT", "DOUBLE", ...
  size_t frames() const { return channels.empty() ? 0 : channels.front().size(); }
};

struct AudioInfo {
  double sample_rate_hz = 0.0;
  int channels = 0;
  long frames = 0;
  std::string format;
};
/// Header only (rate, channels, frames, format); same errors as read_audio.
AudioInfo probe_audio(const std::string& path);

/// Reads a whole file. InputError(path, 0, "file", ...) if it is missing or
/// not an audio file libsndfile can read; (path, 0, "frames") if it has no frames.
AudioData read_audio(const std::string& path);

enum class SampleFormat { Pcm16, Pcm24, Pcm32, Float, Double };
const char* to_string(SampleFormat f);

/// WAV file contents (RIFF, or RF64 above 4 GB) of the channels (all the same
/// length) at the sample rate, encoded in memory by libsndfile. Integer
/// formats are quantised as round(v 2^(bits-1)), clipped to full scale (so
/// read_audio returns grid values exactly; NaN becomes 0); float formats
/// keep the values (NaN included). std::runtime_error on failure.
std::string encode_wav(const std::vector<std::vector<double>>& channels, double sample_rate_hz,
                       SampleFormat format = SampleFormat::Pcm24);
/// encode_wav written atomically (core/files.hpp write_file_atomic).
void write_wav(const std::string& path, const std::vector<std::vector<double>>& channels, double sample_rate_hz,
               SampleFormat format = SampleFormat::Pcm24);

struct RecordingChecks {
  double clip_level = 0.999;    ///< |x| at or above this is at full scale
  int clip_run = 3;             ///< this many consecutive full-scale samples = clipped
  double silence_level = 1e-9;  ///< peak |x| below this = silent (empty)
};

/// Input validation of one channel of a recording (user input, so it
/// throws): InputError(path, 0, field, ...) with field "samples" for NaN/inf
/// (value: frame and channel), clipping (value: first clipped frame) or a
/// silent/empty channel. `channel` is 1-based, for the message.
void check_recording(const std::vector<double>& x, const std::string& path, int channel,
                     const RecordingChecks& checks = {});

}  // namespace metrobot::signal
