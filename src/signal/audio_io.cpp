#include "metrobot/signal/audio_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <sndfile.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

namespace metrobot::signal {

namespace {
std::string format_name(int format) {
  switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_PCM_S8:
      return "PCM_S8";
    case SF_FORMAT_PCM_U8:
      return "PCM_U8";
    case SF_FORMAT_PCM_16:
      return "PCM_16";
    case SF_FORMAT_PCM_24:
      return "PCM_24";
    case SF_FORMAT_PCM_32:
      return "PCM_32";
    case SF_FORMAT_FLOAT:
      return "FLOAT";
    case SF_FORMAT_DOUBLE:
      return "DOUBLE";
    default:
      return fmt::format("0x{:x}", format & SF_FORMAT_SUBMASK);
  }
}

struct MemoryFile {
  std::string data;
  sf_count_t pos = 0;
};
sf_count_t vio_len(void* u) { return static_cast<sf_count_t>(static_cast<MemoryFile*>(u)->data.size()); }
sf_count_t vio_seek(sf_count_t off, int whence, void* u) {
  auto* m = static_cast<MemoryFile*>(u);
  sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->pos : static_cast<sf_count_t>(m->data.size());
  m->pos = std::max<sf_count_t>(0, base + off);
  return m->pos;
}
sf_count_t vio_read(void* ptr, sf_count_t count, void* u) {
  auto* m = static_cast<MemoryFile*>(u);
  const sf_count_t avail = std::max<sf_count_t>(0, static_cast<sf_count_t>(m->data.size()) - m->pos);
  const sf_count_t n = std::min(count, avail);
  if (n > 0) std::memcpy(ptr, m->data.data() + m->pos, static_cast<size_t>(n));
  m->pos += n;
  return n;
}
sf_count_t vio_write(const void* ptr, sf_count_t count, void* u) {
  auto* m = static_cast<MemoryFile*>(u);
  const size_t end = static_cast<size_t>(m->pos + count);
  if (end > m->data.size()) m->data.resize(end);
  std::memcpy(m->data.data() + m->pos, ptr, static_cast<size_t>(count));
  m->pos += count;
  return count;
}
sf_count_t vio_tell(void* u) { return static_cast<MemoryFile*>(u)->pos; }
}  // namespace

const char* to_string(SampleFormat f) {
  switch (f) {
    case SampleFormat::Pcm16:
      return "PCM_16";
    case SampleFormat::Pcm24:
      return "PCM_24";
    case SampleFormat::Pcm32:
      return "PCM_32";
    case SampleFormat::Float:
      return "FLOAT";
    case SampleFormat::Double:
      return "DOUBLE";
  }
  return "?";
}

AudioInfo probe_audio(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, 0, "file", "audio file not found");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "file", "is a directory, not an audio file");
  SF_INFO info;
  std::memset(&info, 0, sizeof(info));
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (!f) throw InputError(path, 0, "file", std::string("cannot read as audio: ") + sf_strerror(nullptr));
  sf_close(f);
  if (info.frames <= 0 || info.channels <= 0) throw InputError(path, 0, "frames", "the audio file has no samples");
  return AudioInfo{static_cast<double>(info.samplerate), info.channels, static_cast<long>(info.frames),
                   format_name(info.format)};
}

AudioData read_audio(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, 0, "file", "audio file not found");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "file", "is a directory, not an audio file");
  SF_INFO info;
  std::memset(&info, 0, sizeof(info));
  SNDFILE* f = sf_open(path.c_str(), SFM_READ, &info);
  if (!f) throw InputError(path, 0, "file", std::string("cannot read as audio: ") + sf_strerror(nullptr));
  AudioData a;
  a.path = path;
  a.sample_rate_hz = info.samplerate;
  a.format = format_name(info.format);
  if (info.frames <= 0 || info.channels <= 0) {
    sf_close(f);
    throw InputError(path, 0, "frames", "the audio file has no samples");
  }
  // Read in blocks: the header's frame count is a claim, not a size to
  // allocate (a corrupt or hostile header announces billions of frames), so
  // memory follows the samples actually present, up to a hard cap.
  constexpr size_t kMaxSamples = size_t(1) << 28;  // 2 GiB of doubles: no recording of a campaign is that long
  const size_t nch = static_cast<size_t>(info.channels);
  const sf_count_t kBlock =
      std::max<sf_count_t>(1, (1 << 16) / static_cast<sf_count_t>(nch));  // 512 KiB whatever the channel count
  std::vector<double> inter;
  std::vector<double> block(static_cast<size_t>(kBlock) * nch);
  sf_count_t got = 0;
  for (;;) {
    const sf_count_t n = sf_readf_double(f, block.data(), kBlock);
    if (n <= 0) break;
    if (inter.size() + static_cast<size_t>(n) * nch > kMaxSamples) {
      sf_close(f);
      throw InputError(path, 0, "frames", "recording too long (more than 2^28 samples)");
    }
    inter.insert(inter.end(), block.begin(), block.begin() + static_cast<std::ptrdiff_t>(static_cast<size_t>(n) * nch));
    got += n;
    if (got >= info.frames) break;
  }
  sf_close(f);
  if (got <= 0) throw InputError(path, 0, "frames", "could not read any samples");
  if (got < info.frames)
    throw InputError(path, 0, "frames",
                     fmt::format("truncated: the header announces {} frames, the file holds {}", info.frames, got));
  a.channels.assign(static_cast<size_t>(info.channels), std::vector<double>(static_cast<size_t>(got)));
  for (sf_count_t i = 0; i < got; ++i)
    for (int c = 0; c < info.channels; ++c)
      a.channels[static_cast<size_t>(c)][static_cast<size_t>(i)] =
          inter[static_cast<size_t>(i) * static_cast<size_t>(info.channels) + static_cast<size_t>(c)];
  return a;
}

std::string encode_wav(const std::vector<std::vector<double>>& channels, double fs, SampleFormat format) {
  if (channels.empty() || channels.front().empty()) throw std::runtime_error("encode_wav: no samples");
  const size_t frames = channels.front().size();
  for (const auto& c : channels)
    if (c.size() != frames) throw std::runtime_error("encode_wav: channels differ in length");
  SF_INFO info;
  std::memset(&info, 0, sizeof(info));
  info.samplerate = static_cast<int>(std::lround(fs));
  info.channels = static_cast<int>(channels.size());
  int sub = SF_FORMAT_PCM_24;
  switch (format) {
    case SampleFormat::Pcm16:
      sub = SF_FORMAT_PCM_16;
      break;
    case SampleFormat::Pcm24:
      sub = SF_FORMAT_PCM_24;
      break;
    case SampleFormat::Pcm32:
      sub = SF_FORMAT_PCM_32;
      break;
    case SampleFormat::Float:
      sub = SF_FORMAT_FLOAT;
      break;
    case SampleFormat::Double:
      sub = SF_FORMAT_DOUBLE;
      break;
  }
  const double bytes = static_cast<double>(frames) * static_cast<double>(channels.size()) * 8.0;
  info.format = (bytes > 4.0e9 ? SF_FORMAT_RF64 : SF_FORMAT_WAV) | sub;
  MemoryFile mem;
  SF_VIRTUAL_IO vio{vio_len, vio_seek, vio_read, vio_write, vio_tell};
  SNDFILE* f = sf_open_virtual(&vio, SFM_WRITE, &info, &mem);
  if (!f) throw std::runtime_error(std::string("libsndfile cannot encode WAV: ") + sf_strerror(nullptr));
  sf_count_t put = 0;
  const size_t nch = channels.size();
  if (format == SampleFormat::Float || format == SampleFormat::Double) {
    std::vector<double> inter(frames * nch);
    for (size_t i = 0; i < frames; ++i)
      for (size_t c = 0; c < nch; ++c) inter[i * nch + c] = channels[c][i];
    put = sf_writef_double(f, inter.data(), static_cast<sf_count_t>(frames));
  } else {
    // Quantise here with the same scale libsndfile reads with (2^(bits-1)),
    // so that write and read are exact inverses on the grid; clip at full scale.
    const int bits = format == SampleFormat::Pcm16 ? 16 : format == SampleFormat::Pcm24 ? 24 : 32;
    const double scale = std::ldexp(1.0, bits - 1);
    const double qmax = scale - 1, qmin = -scale;
    std::vector<int> inter(frames * nch);
    for (size_t i = 0; i < frames; ++i)
      for (size_t c = 0; c < nch; ++c) {
        const double v = channels[c][i];
        const double q = std::isfinite(v) ? std::clamp(std::round(v * scale), qmin, qmax) : 0.0;
        // sf_writef_int takes 32-bit full scale: the top `bits` bits reach the file.
        inter[i * nch + c] = static_cast<int>(static_cast<long long>(q) * (1LL << (32 - bits)));
      }
    put = sf_writef_int(f, inter.data(), static_cast<sf_count_t>(frames));
  }
  sf_close(f);
  if (put != static_cast<sf_count_t>(frames)) throw std::runtime_error("libsndfile: short write while encoding WAV");
  return mem.data;
}

void write_wav(const std::string& path, const std::vector<std::vector<double>>& channels, double fs,
               SampleFormat format) {
  write_file_atomic(path, encode_wav(channels, fs, format));
}

void check_recording(const std::vector<double>& x, const std::string& path, int channel, const RecordingChecks& c) {
  if (x.empty()) throw InputError(path, 0, "samples", fmt::format("channel {} is empty", channel));
  double peak = 0;
  int run = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double v = x[i];
    if (!std::isfinite(v))
      throw InputError(path, 0, "samples", "not a finite number (NaN or infinity)",
                       fmt::format("{} at frame {} of channel {}", v, i, channel));
    const double a = std::abs(v);
    peak = std::max(peak, a);
    run = a >= c.clip_level ? run + 1 : 0;
    if (run >= c.clip_run)
      throw InputError(
          path, 0, "samples",
          fmt::format("clipped: {} consecutive samples at or above {} full scale", c.clip_run, c.clip_level),
          fmt::format("frame {} of channel {}", i + 1 - static_cast<size_t>(c.clip_run), channel));
  }
  if (peak < c.silence_level)
    throw InputError(path, 0, "samples",
                     fmt::format("channel {} is silent (peak below {} full scale)", channel, c.silence_level),
                     fmt::format("{}", peak));
}

}  // namespace metrobot::signal
