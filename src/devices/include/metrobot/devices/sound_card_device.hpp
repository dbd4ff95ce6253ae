#pragma once
// The sound-card microphone of acoustic campaigns (device type `soundcard`,
// issue 13.3): at each waypoint it plays the sweep through the sound card
// and records the microphone and the loop-back reference (sound_card.hpp),
// then writes what the simulated microphone writes, so every reader of an
// acoustic campaign reads it:
//   device:
//     type: soundcard
//     host_api: jack          # default, alsa, jack, oss
//     device: ""              # part of the PortAudio device name; "" = the host API's default
//     sample_rate: 48000
//     output_channel: 1       # 1-based: the loudspeaker (and the loop-back)
//     microphone_channel: 1
//     reference_channel: 2
//     calibration: 1.0        # Pa per full scale of the microphone channel
//     reference_calibration: 1.0   # FS of the reference per FS of the drive
//     frequencies: "100:100:10000" # Hz, inside the sweep's band
//     sweep: {f1: 50, f2: 20000, duration: 2.0, amplitude: 0.5}
//     preroll_s: 0.25  tail_s: 1.0  stream_timeout_s: 5
//     settle_time_s: 0.5     # after the arm stops (s)
//     save_recordings: true  # data/wp_NNNNN.wav too (microphone, reference; float)
//     jack_client_name: metrobot
// data/wp_NNNNN.csv: rows x,y,z,frequency,re,im at the pose the robot
// reached, P = calibration / reference_calibration * H (Pa per unit drive,
// p(t) = Re{P e^{+i w t}}). A measurement that cannot be trusted (clipping,
// no loop-back, a silent microphone, dropouts, a card that stops) is Failed
// with the reason: the runner retries it and the journal never holds it.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/devices/sound_card.hpp"
#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

struct SoundCardDeviceOptions {
  SoundCardOptions card;
  signal::SweepParams sweep{.f1_hz = 50, .f2_hz = 20000, .duration_s = 2.0};
  signal::DeconvolutionOptions farina;
  std::vector<double> frequencies_hz;
  double calibration = 1.0, reference_calibration = 1.0;
  double settle_time_s = 0.5;
  bool save_recordings = true;

  template <class A>
  void serialize(A& a);
  /// From the raw `device:` section; InputError naming device.<key>
  /// (frequencies outside the sweep's band, a sweep above Nyquist).
  static SoundCardDeviceOptions from_json(const nlohmann::json& section, const std::string& config_path);
  nlohmann::json to_json() const;
};

/// Opens the sound card (InputError when it is not there, see SoundCard).
std::unique_ptr<exec::MeasurementDevice> make_sound_card_device(const SoundCardDeviceOptions& options,
                                                                const std::string& config_path);

}  // namespace metrobot::dev
