// The sound card through PortAudio (sound_card.hpp). The only translation
// unit that sees PortAudio, ALSA and JACK headers.
#include "metrobot/devices/sound_card.hpp"

#include <alsa/asoundlib.h>
#include <jack/jack.h>
#include <pa_jack.h>
#include <portaudio.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/core/error.hpp"

namespace metrobot::dev {

using json = nlohmann::json;

namespace {

// ALSA and JACK print to stderr while PortAudio probes them (absent cards, no
// server); those lines are for the debug log, not for a user's terminal.
void alsa_quiet(const char* file, int line, const char* function, int err, const char* fmt_text, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt_text);
  std::vsnprintf(buf, sizeof buf, fmt_text, ap);
  va_end(ap);
  spdlog::debug("ALSA {}:{} {}: {} ({})", file, line, function, buf, err);
}
void jack_quiet(const char* msg) { spdlog::debug("JACK: {}", msg); }

/// PortAudio is initialised once per process (its own count is not thread-safe).
std::mutex& pa_mutex() {
  static std::mutex m;
  return m;
}
int& pa_users() {
  static int n = 0;
  return n;
}

/// Set once a stream could not be stopped: Pa_Terminate would wait on it.
bool& pa_abandoned() {
  static bool b = false;
  return b;
}

void pa_acquire(const std::string& jack_name) {
  std::lock_guard<std::mutex> lock(pa_mutex());
  // Once a stream is stuck (close_stream), PortAudio stays as it is.
  if (pa_users()++ > 0 || pa_abandoned()) return;
  snd_lib_error_set_handler(&alsa_quiet);
  jack_set_error_function(&jack_quiet);
  jack_set_info_function(&jack_quiet);
  PaJack_SetClientName(jack_name.c_str());
  const PaError e = Pa_Initialize();
  if (e != paNoError) {
    --pa_users();
    throw InputError("", 0, "device", fmt::format("PortAudio does not start: {}", Pa_GetErrorText(e)));
  }
}

void pa_release() {
  std::lock_guard<std::mutex> lock(pa_mutex());
  if (--pa_users() == 0 && !pa_abandoned()) Pa_Terminate();
}

void pa_abandon() {
  std::lock_guard<std::mutex> lock(pa_mutex());
  pa_abandoned() = true;
}

PaHostApiTypeId host_type(const std::string& name) {
  if (name == "alsa") return paALSA;
  if (name == "jack") return paJACK;
  if (name == "oss") return paOSS;
  return paInDevelopment;  // "default"
}

/// Every device PortAudio sees, "api: name (in N, out M)" (PortAudio initialised).
std::vector<std::string> device_names() {
  std::vector<std::string> out;
  for (int i = 0; i < Pa_GetDeviceCount(); ++i) {
    const PaDeviceInfo* d = Pa_GetDeviceInfo(i);
    out.push_back(fmt::format("{}: {} (in {}, out {})", Pa_GetHostApiInfo(d->hostApi)->name, d->name,
                              d->maxInputChannels, d->maxOutputChannels));
  }
  return out;
}

/// The same in one string, for messages.
std::string device_list() {
  std::string s;
  for (const auto& d : device_names()) s += (s.empty() ? "" : "; ") + d;
  return s.empty() ? "none" : s;
}

int find_device(const SoundCardOptions& o, const std::string& src) {
  PaHostApiIndex api = Pa_GetDefaultHostApi();
  if (o.host_api != "default") {
    api = Pa_HostApiTypeIdToHostApiIndex(host_type(o.host_api));
    if (api < 0)
      throw InputError(src, 0, "device.host_api",
                       fmt::format("PortAudio has no {} host API here (devices: {}); for JACK, start jackd first",
                                   o.host_api, device_list()),
                       o.host_api);
  }
  const PaHostApiInfo* info = Pa_GetHostApiInfo(api);
  if (!info) throw InputError(src, 0, "device.host_api", "PortAudio has no host API", o.host_api);
  if (o.device.empty()) {
    if (info->defaultOutputDevice >= 0) return info->defaultOutputDevice;
  } else {
    for (int k = 0; k < info->deviceCount; ++k) {
      const int d = Pa_HostApiDeviceIndexToDeviceIndex(api, k);
      if (std::string(Pa_GetDeviceInfo(d)->name).find(o.device) != std::string::npos) return d;
    }
  }
  throw InputError(src, 0, o.device.empty() ? "device.host_api" : "device.device",
                   fmt::format("no {} sound card on {} (devices: {})", o.device.empty() ? "default" : o.device,
                               info->name, device_list()),
                   o.device);
}

}  // namespace

/// The running stream's shared state. The stream runs from the card's
/// opening to its end (idle: silence out, nothing kept), so its ports and
/// routing stay and the converters are settled; play_record arms one pass.
struct SoundCard::Pass {
  enum State : int { Idle = 0, Armed = 1, Done = 2 };
  std::atomic<int> state{Idle};
  const std::vector<double>* drive = nullptr;
  int out_channels = 0, out_index = 0, in_channels = 0;
  std::vector<std::vector<double>> inputs;
  std::atomic<long> pos{0};
  std::atomic<long> callbacks{0};
  std::atomic<int> overflows{0}, underflows{0};
};

namespace {

int pass_callback(const void* in, void* out, unsigned long frames, const PaStreamCallbackTimeInfo*,
                  PaStreamCallbackFlags flags, void* user) {
  auto& p = *static_cast<SoundCard::Pass*>(user);
  ++p.callbacks;
  auto* dst = static_cast<float*>(out);
  std::fill(dst, dst + frames * static_cast<unsigned long>(p.out_channels), 0.0f);
  if (p.state.load(std::memory_order_acquire) != SoundCard::Pass::Armed) return paContinue;
  if (flags & (paInputOverflow | paInputUnderflow)) ++p.overflows;
  if (flags & (paOutputUnderflow | paOutputOverflow)) ++p.underflows;
  const long total = static_cast<long>(p.drive->size());
  const long pos = p.pos.load();
  const auto* src = static_cast<const float*>(in);
  const long n = std::min(static_cast<long>(frames), total - pos);
  for (long i = 0; i < n; ++i) {
    dst[i * p.out_channels + p.out_index] = static_cast<float>((*p.drive)[pos + i]);
    for (int c = 0; c < p.in_channels; ++c) p.inputs[c][pos + i] = src ? src[i * p.in_channels + c] : 0.0;
  }
  p.pos = pos + n;
  if (pos + n >= total) p.state.store(SoundCard::Pass::Done, std::memory_order_release);
  return paContinue;
}

}  // namespace

void SoundCardOptions::validate(const std::string& file, const std::string& prefix) const {
  auto bad = [&](const char* key, const std::string& why, const std::string& value = {}) {
    throw InputError(file, 0, prefix + key, why, value);
  };
  if (host_type(host_api) == paInDevelopment && host_api != "default")
    bad("host_api", "unknown host API (known: default, alsa, jack, oss)", host_api);
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz >= 8000 && sample_rate_hz <= 384000))
    bad("sample_rate", "must be in [8000, 384000] Hz", fmt::format("{}", sample_rate_hz));
  for (auto [key, c] :
       {std::pair{"output_channel", output_channel}, std::pair{"microphone_channel", microphone_channel},
        std::pair{"reference_channel", reference_channel}})
    if (c < 1 || c > 64) bad(key, "a 1-based channel number in [1, 64]", std::to_string(c));
  if (microphone_channel == reference_channel)
    bad("reference_channel", "the reference is the microphone's own channel", std::to_string(reference_channel));
  if (!(std::isfinite(preroll_s) && preroll_s >= 0.02 && preroll_s <= 10))
    bad("preroll_s", "must be in [0.02, 10] s (its second half is the noise floor)", fmt::format("{}", preroll_s));
  if (!(std::isfinite(tail_s) && tail_s >= 0.1 && tail_s <= 30))
    bad("tail_s", "must be in [0.1, 30] s (room for the response and the latency)", fmt::format("{}", tail_s));
  if (!(std::isfinite(stream_timeout_s) && stream_timeout_s > 0))
    bad("stream_timeout_s", "must be > 0 s", fmt::format("{}", stream_timeout_s));
  if (jack_client_name.empty() || jack_client_name.size() > 60)
    bad("jack_client_name", "1 to 60 characters", jack_client_name);
}

json SoundCardInfo::to_json() const {
  return {{"host_api", host_api},
          {"device", device},
          {"max_input_channels", max_input_channels},
          {"max_output_channels", max_output_channels},
          {"default_sample_rate_hz", default_sample_rate_hz},
          {"input_latency_s", input_latency_s},
          {"output_latency_s", output_latency_s}};
}

SoundCard::SoundCard(SoundCardOptions options, std::string src)
    : o_(std::move(options)), pass_(std::make_unique<Pass>()) {
  o_.validate(src);
  pa_acquire(o_.jack_client_name);
  try {
    device_index_ = find_device(o_, src);
    const PaDeviceInfo* d = Pa_GetDeviceInfo(device_index_);
    info_.host_api = Pa_GetHostApiInfo(d->hostApi)->name;
    info_.device = d->name;
    info_.max_input_channels = d->maxInputChannels;
    info_.max_output_channels = d->maxOutputChannels;
    info_.default_sample_rate_hz = d->defaultSampleRate;
    const int need_in = std::max(o_.microphone_channel, o_.reference_channel);
    if (d->maxInputChannels < need_in || d->maxOutputChannels < o_.output_channel)
      throw InputError(
          src, 0, d->maxInputChannels < need_in ? "device.reference_channel" : "device.output_channel",
          fmt::format("{} ({}) has {} inputs and {} outputs; the configuration uses input {} and output {}",
                      info_.device, info_.host_api, d->maxInputChannels, d->maxOutputChannels, need_in,
                      o_.output_channel));
    open_stream(src);
  } catch (...) {
    pa_release();
    throw;
  }
  spdlog::info("sound card {} ({}): {} in, {} out, {} Hz, latency in {:.1f} ms, out {:.1f} ms", info_.device,
               info_.host_api, info_.max_input_channels, info_.max_output_channels, o_.sample_rate_hz,
               1e3 * info_.input_latency_s, 1e3 * info_.output_latency_s);
}

SoundCard::~SoundCard() {
  close_stream();
  pa_release();
}

void SoundCard::open_stream(const std::string& src) {
  const PaDeviceInfo* d = Pa_GetDeviceInfo(device_index_);
  Pass& p = *pass_;
  p.out_channels = o_.output_channel;
  p.out_index = o_.output_channel - 1;
  p.in_channels = std::max(o_.microphone_channel, o_.reference_channel);
  PaStreamParameters in{device_index_, p.in_channels, paFloat32, d->defaultLowInputLatency, nullptr};
  PaStreamParameters out{device_index_, p.out_channels, paFloat32, d->defaultLowOutputLatency, nullptr};
  const std::string who = fmt::format("{} ({})", info_.device, info_.host_api);
  PaError e = Pa_IsFormatSupported(&in, &out, o_.sample_rate_hz);
  if (e != paFormatIsSupported)
    throw InputError(src, 0, "device.sample_rate",
                     fmt::format("{} cannot run full duplex at {} Hz: {} (its default rate is {} Hz)", who,
                                 o_.sample_rate_hz, Pa_GetErrorText(e), d->defaultSampleRate),
                     fmt::format("{}", o_.sample_rate_hz));
  PaStream* stream = nullptr;
  e = Pa_OpenStream(&stream, &in, &out, o_.sample_rate_hz, paFramesPerBufferUnspecified, paClipOff | paDitherOff,
                    &pass_callback, &p);
  if (e != paNoError)
    throw InputError(src, 0, "device", fmt::format("{}: the stream does not open: {}", who, Pa_GetErrorText(e)));
  e = Pa_StartStream(stream);
  if (e != paNoError) {
    Pa_CloseStream(stream);
    throw InputError(src, 0, "device", fmt::format("{}: the stream does not start: {}", who, Pa_GetErrorText(e)));
  }
  stream_ = stream;
  if (const PaStreamInfo* si = Pa_GetStreamInfo(stream)) {
    info_.input_latency_s = si->inputLatency;
    info_.output_latency_s = si->outputLatency;
  }
}

void SoundCard::close_stream() {
  if (!stream_) return;
  auto* stream = static_cast<PaStream*>(stream_);
  stream_ = nullptr;
  // PortAudio's stop waits for the stream's callback to acknowledge it, for
  // ever when the audio server died under it (JACK killed): a stream whose
  // callback no longer runs is left to the process's end instead.
  const long before = pass_->callbacks.load();
  for (int i = 0; i < 100 && pass_->callbacks.load() == before; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (pass_->callbacks.load() == before) {
    spdlog::warn("sound card {} ({}): its stream no longer runs; left open until the program ends", info_.device,
                 info_.host_api);
    pa_abandon();
    (void)pass_.release();  // its callback may still run one day: the state it writes must outlive this card
    return;
  }
  Pa_AbortStream(stream);
  Pa_CloseStream(stream);  // after this the callback no longer runs
}

long SoundCard::periods() const { return pass_ ? pass_->callbacks.load() : 0; }

std::vector<std::string> sound_card_devices(const std::string& jack_client_name) {
  pa_acquire(jack_client_name);
  std::vector<std::string> out = device_names();
  pa_release();
  return out;
}

PlayRecordResult SoundCard::play_record(const std::vector<double>& drive) {
  PlayRecordResult r;
  r.stream_input_latency_s = info_.input_latency_s;
  r.stream_output_latency_s = info_.output_latency_s;
  const std::string who = fmt::format("sound card {} ({})", info_.device, info_.host_api);
  if (!stream_ || Pa_IsStreamActive(static_cast<PaStream*>(stream_)) != 1) {
    r.message = who + ": the stream is not running (the card or the audio server went away)";
    r.lost = true;
    return r;
  }
  Pass& p = *pass_;  // there while the stream is
  // The callback touches the pass only while Armed: prepare, then arm.
  p.drive = &drive;
  p.inputs.assign(static_cast<size_t>(p.in_channels), std::vector<double>(drive.size(), 0.0));
  p.pos = 0;
  p.overflows = 0;
  p.underflows = 0;
  p.state.store(Pass::Armed, std::memory_order_release);
  const double length_s = static_cast<double>(drive.size()) / o_.sample_rate_hz;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(length_s + o_.stream_timeout_s);
  while (p.state.load(std::memory_order_acquire) != Pass::Done && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (p.state.load(std::memory_order_acquire) != Pass::Done) {
    // The callback may still run once more: stop the stream before the
    // buffers are reused, and say so; the next pass reopens nothing.
    close_stream();
    r.frames = p.pos.load();
    r.message = fmt::format("{} stopped delivering frames: {} of {} after {:.1f} s; the stream is closed", who,
                            r.frames, drive.size(), length_s + o_.stream_timeout_s);
    r.lost = true;
    p.state = Pass::Idle;
    return r;
  }
  p.state = Pass::Idle;
  r.frames = p.pos.load();
  r.input_overflows = p.overflows.load();
  r.output_underflows = p.underflows.load();
  if (r.input_overflows || r.output_underflows) {
    r.message = fmt::format("{}: {} input overflows and {} output underflows (dropouts) during the sweep", who,
                            r.input_overflows, r.output_underflows);
    return r;
  }
  r.inputs = std::move(p.inputs);
  r.ok = true;
  return r;
}

}  // namespace metrobot::dev
