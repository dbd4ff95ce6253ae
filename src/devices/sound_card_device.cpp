// The sound-card microphone (device type `soundcard`, sound_card_device.hpp).
#include "metrobot/devices/sound_card_device.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "device_options.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/signal/audio_io.hpp"

namespace metrobot::dev {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

class SoundCardDevice final : public exec::MeasurementDevice {
 public:
  SoundCardDevice(SoundCardDeviceOptions o, const std::string& src)
      : o_(std::move(o)), card_(o_.card, src), drive_(loopback_drive(o_.sweep, o_.card.preroll_s, o_.card.tail_s)) {}
  std::string name() const override {
    return fmt::format("soundcard {} ({})", card_.info().device, card_.info().host_api);
  }
  double settle_time_s() const override { return o_.settle_time_s; }

  /// Before the arm moves: one sweep through the loop (no motion, but sound):
  /// a missing loop-back, a deaf microphone or clipping would fail every point.
  bool check_ready(std::string* why) override {
    const Sweep s = sweep_once();
    if (s.why.empty()) return true;
    if (why) *why = "a test sweep before the first move: " + s.why;
    return false;
  }

  exec::MeasurementReply measure(const exec::MeasurementRequest& req) override {
    exec::MeasurementReply r;
    r.status = exec::MeasureStatus::Failed;
    const Sweep s = sweep_once();
    if (!s.why.empty()) {
      if (s.recording.lost) r.status = exec::MeasureStatus::Lost;  // the card stopped: the campaign pauses
      r.message = s.why;
      return r;
    }
    const auto& mic = microphone(s.recording);
    const auto& ref = reference(s.recording);
    const LoopbackAnalysis& a = s.analysis;
    const double scale = o_.calibration / o_.reference_calibration;
    std::vector<acoustics::PressureSample> rows;
    double min_coherence = 1;
    for (size_t k = 0; k < o_.frequencies_hz.size(); ++k) {
      rows.push_back({req.T_base_tool.translation(), o_.frequencies_hz[k], scale * a.response[k]});
      if (std::isfinite(a.coherence[k])) min_coherence = std::min(min_coherence, a.coherence[k]);
    }
    const std::string csv_name = fmt::format("wp_{:05d}.csv", req.waypoint_id);
    const std::string wav_name = fmt::format("wp_{:05d}.wav", req.waypoint_id);
    const std::string csv = acoustics::format_measurements_csv(rows);
    try {
      if (o_.save_recordings) {
        const std::string wav = signal::encode_wav({mic, ref}, o_.card.sample_rate_hz, signal::SampleFormat::Float);
        write_file_atomic((fs::path(req.data_dir) / wav_name).string(), wav);
        r.files.push_back({wav_name, sha256_hex(wav)});
      }
      write_file_atomic((fs::path(req.data_dir) / csv_name).string(), csv);
    } catch (const std::exception& e) {
      r.files.clear();
      r.message = e.what();
      return r;
    }
    r.files.insert(r.files.begin(), {csv_name, sha256_hex(csv)});
    r.status = exec::MeasureStatus::Ok;
    r.metadata = {{"frequencies", rows.size()},
                  {"latency_s", a.latency_s},
                  {"microphone_peak_fs", a.microphone_peak_fs},
                  {"reference_peak_fs", a.reference_peak_fs},
                  {"min_coherence", min_coherence},
                  {"stream_input_latency_s", s.recording.stream_input_latency_s},
                  {"stream_output_latency_s", s.recording.stream_output_latency_s}};
    return r;
  }

 private:
  /// One sweep played and analysed; `why` is empty when both worked.
  struct Sweep {
    PlayRecordResult recording;
    LoopbackAnalysis analysis;
    std::string why;
  };
  Sweep sweep_once() {
    Sweep s{card_.play_record(drive_), {}, {}};
    if (!s.recording.ok) {
      s.why = s.recording.message;
      return s;
    }
    s.analysis = analyse_loopback_sweep(microphone(s.recording), reference(s.recording), o_.sweep, o_.card.preroll_s,
                                        o_.card.tail_s, o_.farina, o_.frequencies_hz);
    if (!s.analysis.ok) s.why = fmt::format("{}: {}", name(), s.analysis.message);
    return s;
  }
  const std::vector<double>& microphone(const PlayRecordResult& p) const {
    return p.inputs[static_cast<size_t>(o_.card.microphone_channel - 1)];
  }
  const std::vector<double>& reference(const PlayRecordResult& p) const {
    return p.inputs[static_cast<size_t>(o_.card.reference_channel - 1)];
  }

  SoundCardDeviceOptions o_;
  SoundCard card_;
  std::vector<double> drive_;
};

}  // namespace

template <class A>
void SoundCardDeviceOptions::serialize(A& a) {
  std::string type = "soundcard";
  a("type", type, "device or driver type (registry.hpp)");
  a("host_api", card.host_api, "default, alsa, jack or oss");
  a("device", card.device, "part of the PortAudio device name (empty: the host API's default)");
  a("sample_rate", card.sample_rate_hz, "Hz");
  a("output_channel", card.output_channel, "1-based output driving the loudspeaker and the loop-back");
  a("microphone_channel", card.microphone_channel, "1-based input");
  a("reference_channel", card.reference_channel, "1-based input of the loop-back");
  a("calibration", calibration, "Pa per full scale of the microphone channel");
  a("reference_calibration", reference_calibration, "full scale of the reference per full scale of the drive");
  const std::string given = detail::frequency_text(frequencies_hz);
  std::string text = given;
  a("frequencies", text, "Hz: a list or \"100:100:10000\" (required)");
  if (text != given) frequencies_hz = acoustics::parse_frequency_list(text, "device.frequencies");
  a.section("sweep", [&] { signal::sweep_keys(a, sweep); });
  a.section("farina", [&] {
    a("ir_pre", farina.ir_pre_s, "window before t = 0, s");
    a("ir_length", farina.ir_length_s, "window after t = 0, s (below tail_s / 2)");
    a("ir_fade_out", farina.ir_fade_out_s, "half-Hann fall at the window end, s");
    a("regularisation", farina.regularisation, "in-band regularisation relative to max |X|^2");
    a("harmonics", farina.harmonics, "highest harmonic order separated");
  });
  a("preroll_s", card.preroll_s, "silence before the sweep, s");
  a("tail_s", card.tail_s, "silence after it, s (the latency must stay below half of it)");
  a("stream_timeout_s", card.stream_timeout_s, "s beyond the playback: the card stopped delivering frames");
  a("settle_time_s", settle_time_s, "s after the arm stops");
  a("save_recordings", save_recordings, "data/wp_NNNNN.wav: the microphone and reference channels");
  a("jack_client_name", card.jack_client_name, "the JACK client's name");
}

SoundCardDeviceOptions SoundCardDeviceOptions::from_json(const json& j, const std::string& src) {
  SoundCardDeviceOptions o = detail::read_options<SoundCardDeviceOptions>(j, "device", src, "a sound card");
  o.card.validate(src);
  o.sweep.sample_rate_hz = o.card.sample_rate_hz;
  o.sweep.validate(src, "device.sweep.");
  o.farina.validate(o.sweep, src, "device.farina.");
  if (o.farina.ir_length_s > o.card.tail_s / 2)
    throw InputError(src, 0, "device.tail_s",
                     fmt::format("must be at least twice farina.ir_length ({} s): the response is cut after tail / 2",
                                 o.farina.ir_length_s),
                     config::format_value(o.card.tail_s));
  if (o.frequencies_hz.empty())
    throw InputError(src, 0, "device.frequencies", "a sound-card campaign needs frequencies (Hz)");
  for (double f : o.frequencies_hz)
    if (f < o.sweep.f1_hz || f > o.sweep.f2_hz)
      throw InputError(src, 0, "device.frequencies",
                       fmt::format("{} Hz is outside the sweep's band [{}, {}] Hz", f, o.sweep.f1_hz, o.sweep.f2_hz),
                       config::format_value(f));
  for (auto [key, v] : {std::pair{"device.calibration", o.calibration},
                        std::pair{"device.reference_calibration", o.reference_calibration}})
    if (!(std::isfinite(v) && v > 0)) throw InputError(src, 0, key, "must be > 0", config::format_value(v));
  detail::check_nonnegative(o.settle_time_s, "device.settle_time_s");
  return o;
}

json SoundCardDeviceOptions::to_json() const { return config::write_json_config(*this); }

std::unique_ptr<exec::MeasurementDevice> make_sound_card_device(const SoundCardDeviceOptions& o,
                                                                const std::string& src) {
  return std::make_unique<SoundCardDevice>(o, src);
}

}  // namespace metrobot::dev
