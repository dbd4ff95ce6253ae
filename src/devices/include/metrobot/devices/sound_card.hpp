#pragma once
// A sound card measuring transfer functions with a swept sine (issue 13.3):
// full-duplex playback and synchronous recording through PortAudio (ALSA,
// JACK or OSS, whatever Debian's libportaudio2 was built with), one output
// channel driving the loudspeaker, one input channel for the microphone and
// one for a loop-back reference (the drive signal wired back from the output,
// or the amplifier's monitor output), so that the converters' delay and
// response, which differ from one stream start to the next, cancel:
//
//   H(f) = H_microphone(f) / H_reference(f)   (signal/recordings.hpp farina_transfer)
//
// One measurement plays `preroll` of silence, the exponential sweep
// (signal/sweep.hpp) and `tail` of silence, and records the same number of
// frames. analyse_loopback_sweep() finds the loop latency from the
// reference (the peak of its cross-correlation with the sweep, at most
// tail / 2), cuts both channels there, deconvolves them with one inverse
// (signal/deconvolution.hpp) and divides. It refuses a recording with NaN,
// a clipped channel (a run of samples at full scale, checked on both
// channels), a silent reference (no loop-back: the cable or the routing),
// a silent microphone, or a latency beyond tail / 2, each with the channel
// and the figure.
//
// PortAudio's and its back-ends' own console messages (ALSA probing absent
// cards, JACK looking for a server) go to the debug log, not to the user's
// terminal. The JACK back-end names its client `jack_client_name` and
// connects its ports to the physical ones; a loop through other JACK clients
// is made by those clients (tests/support/jack_loopback.cpp).
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/signal/audio_io.hpp"
#include "metrobot/signal/deconvolution.hpp"
#include "metrobot/signal/sweep.hpp"

namespace metrobot::dev {

struct SoundCardOptions {
  std::string host_api = "default";  ///< "default", "alsa", "jack" or "oss"
  std::string device;                ///< part of the PortAudio device name; empty: the host API's default
  double sample_rate_hz = 48000;
  int output_channel = 1;       ///< 1-based, drives the loudspeaker (and the loop-back)
  int microphone_channel = 1;   ///< 1-based input
  int reference_channel = 2;    ///< 1-based input: the loop-back
  double preroll_s = 0.25;      ///< silence before the sweep, s
  double tail_s = 1.0;          ///< silence after it, s: the response, the latency (< tail / 2) and a noise window
  double stream_timeout_s = 5;  ///< beyond the playback's own length: the card stopped delivering frames
  std::string jack_client_name = "metrobot";

  /// InputError(file, 0, prefix + key, ...) naming the first bad key.
  void validate(const std::string& file = {}, const std::string& prefix = "device.") const;
};

/// What the opened device reports.
struct SoundCardInfo {
  std::string host_api, device;
  int max_input_channels = 0, max_output_channels = 0;
  double default_sample_rate_hz = 0;
  double input_latency_s = 0, output_latency_s = 0;  ///< PortAudio's (the stream's once one ran)
  nlohmann::json to_json() const;
};

/// One full-duplex pass: `drive` played on the output channel, every input
/// channel up to the highest one used recorded for as many frames.
struct PlayRecordResult {
  bool ok = false;
  bool lost = false;                               ///< the stream stopped (not a dropout): the card is gone
  std::string message;                             ///< why not ok
  std::vector<std::vector<double>> inputs;         ///< inputs[channel - 1][frame], FS
  long frames = 0;                                 ///< frames recorded (== drive.size() when ok)
  int input_overflows = 0, output_underflows = 0;  ///< PortAudio's status flags over the pass
  double stream_input_latency_s = 0, stream_output_latency_s = 0;
};

class SoundCard {
 public:
  /// Initialises PortAudio, finds the device and starts its full-duplex
  /// stream (silent until play_record): InputError naming `config_path` and
  /// device.host_api / device.device (with the devices there are) when it is
  /// not there, lacks the channels or the rate, or does not start.
  explicit SoundCard(SoundCardOptions options, std::string config_path = {});
  ~SoundCard();
  SoundCard(const SoundCard&) = delete;
  SoundCard& operator=(const SoundCard&) = delete;

  const SoundCardInfo& info() const { return info_; }
  const SoundCardOptions& options() const { return o_; }
  /// Plays and records synchronously on the running stream (the first
  /// frame of `drive` is played in the same period as the first input frame
  /// is recorded); never throws for device-side problems (ok false, message
  /// naming the device: it stopped delivering frames, dropouts).
  PlayRecordResult play_record(const std::vector<double>& drive);
  /// Periods the stream has run so far (it is alive when this grows).
  long periods() const;

  struct Pass;  ///< the stream's state shared with its callback (sound_card.cpp)

 private:
  void open_stream(const std::string& src);
  void close_stream();
  SoundCardOptions o_;
  SoundCardInfo info_;
  int device_index_ = -1;
  void* stream_ = nullptr;  ///< PaStream
  std::unique_ptr<Pass> pass_;
};

/// Every device PortAudio sees, "host API: name (in N, out M)" (opens
/// PortAudio for the call unless a SoundCard holds it open; JACK's client is
/// `jack_client_name`, no server started): InputError naming "device" when
/// PortAudio does not start.
std::vector<std::string> sound_card_devices(const std::string& jack_client_name = "metrobot");

/// The drive of one measurement: preroll zeros, the sweep, tail zeros.
std::vector<double> loopback_drive(const signal::SweepParams& sweep, double preroll_s, double tail_s);

struct LoopbackAnalysis {
  bool ok = false;
  std::string message;                         ///< why not ok (channel and figure)
  std::vector<std::complex<double>> response;  ///< H at the frequencies, FS / FS
  std::vector<double> coherence;               ///< gamma^2 of both channels
  double latency_s = 0;                        ///< loop latency found on the reference
  double microphone_peak_fs = 0, reference_peak_fs = 0;
};

/// The transfer function of one measurement from its two recorded channels
/// (each preroll + sweep + tail frames long). Pure computation: no device.
LoopbackAnalysis analyse_loopback_sweep(const std::vector<double>& microphone, const std::vector<double>& reference,
                                        const signal::SweepParams& sweep, double preroll_s, double tail_s,
                                        const signal::DeconvolutionOptions& farina,
                                        const std::vector<double>& frequencies_hz,
                                        const signal::RecordingChecks& checks = {});

}  // namespace metrobot::dev
