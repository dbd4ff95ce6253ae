#pragma once
// Synthetic recordings of a known system, for tests and simulated campaigns.
//
// Model (a Hammerstein chain: loudspeaker nonlinearity, then linear acoustics):
//   u  = e + a2 e^2 + a3 e^3 + ...                 memoryless polynomial on the excitation e
//   y  = gain * (biquad cascade) * u, delayed by delay_s (exact fractional delay)
//   r  = y + n,  n white Gaussian, RMS = RMS(y over the excitation) 10^(-snr_db/20)
// With nonlinearity_at_output the polynomial acts on y instead (Wiener chain).
// The polynomial is evaluated on a signal oversampled by FFT so that its
// harmonics do not alias; everything above fs/2 is removed afterwards, as an
// ideal anti-aliasing filter would.
//
// Frequency response of the linear part (exact, for the tests' truth):
//   H(f) = gain prod_i B_i(e^{i 2 pi f / fs}) exp(-i 2 pi f delay_s),
// convention p(t) = Re{P e^{+i omega t}}; a loudspeaker at distance r is
// gain = A / (4 pi r), delay = r / c: the outgoing monopole e^{-ikr}/(4 pi r).
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"
#include "metrobot/signal/audio_io.hpp"
#include "metrobot/signal/fft.hpp"
#include "metrobot/signal/sweep.hpp"

namespace metrobot::signal {

/// y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2].
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  /// B(e^{i w}), w = 2 pi f / fs.
  cd response(double f_hz, double fs_hz) const;
};
/// RBJ Audio-EQ-Cookbook designs (R. Bristow-Johnson).
Biquad biquad_highpass(double f0_hz, double q, double fs_hz);
Biquad biquad_lowpass(double f0_hz, double q, double fs_hz);
Biquad biquad_peaking(double f0_hz, double q, double gain_db, double fs_hz);

struct LinearSystem {
  std::vector<Biquad> sections;
  double gain = 1.0;
  double delay_s = 0.0;  ///< >= 0
  cd response(double f_hz, double fs_hz) const;
  /// A loudspeaker (high-pass 60 Hz Q 0.7, +4 dB peak at 2 kHz Q 1.2, low-pass
  /// 16 kHz Q 0.7) at distance r: gain amplitude / (4 pi r), delay r / c.
  static LinearSystem loudspeaker_at(double r_m, double fs_hz, double amplitude = 1.0, double c_m_s = 343.0);
};

struct SyntheticOptions {
  LinearSystem system;
  std::vector<double> polynomial;       ///< a2, a3, ...: u = e + a2 e^2 + a3 e^3 + ... (empty: linear)
  bool nonlinearity_at_output = false;  ///< Wiener instead of Hammerstein
  double snr_db = 1e9;                  ///< >= 1e9: no noise
  double reference_snr_db = 1e9;        ///< noise on the loop-back reference (same definition)
  double tail_s = 0.5;                  ///< recording continues this long after the excitation
  unsigned long seed = 1;               ///< noise seed (echo it in outputs)
};

struct SyntheticRecording {
  std::vector<double> recording;  ///< r, length len(e) + tail
  std::vector<double> reference;  ///< loop-back: e (+ its noise), same length
  double signal_rms = 0.0;        ///< RMS of y over the excitation
  double noise_rms = 0.0;
  unsigned long seed = 0;
};

/// Never throws (assumes a finite excitation and delay_s >= 0).
SyntheticRecording synthesize_recording(const std::vector<double>& excitation, double fs_hz,
                                        const SyntheticOptions& options);

/// White Gaussian noise of the given RMS (seeded), e.g. a Welch excitation.
std::vector<double> white_noise(size_t n, double rms, Rng& rng);

/// One point of a synthetic campaign: the microphone position (written to the
/// manifest) and the system from the drive signal to the pressure there, Pa
/// per full scale (e.g. LinearSystem::loudspeaker_at(|x - source|, fs, A)).
struct SyntheticPoint {
  Vec3 x_m = Vec3::Zero();
  LinearSystem system;
};

struct SyntheticCampaignOptions {
  SweepParams sweep;           ///< played at every point (sweep.sample_rate_hz is the files' rate)
  SyntheticOptions recording;  ///< nonlinearity, SNR, tail; `system` is ignored; point i uses seed + i
  SampleFormat format = SampleFormat::Pcm24;
  double calibration_pa_per_fs = 1.0;  ///< microphone sensitivity: the WAVs hold pressure / calibration
};

/// Writes a recordings directory in the format of docs/RECORDINGS.md, ready
/// for `metrobot acoustic transfer`: DIR/point0001.wav ... (2 channels:
/// microphone, loop-back of the drive), DIR/recordings.csv (x,y,z,file,
/// channel,reference,reference_channel) and DIR/recordings.yaml (sample
/// rate, calibration, sweep, and the seed under a comment). Every file is
/// written atomically; creates DIR. std::runtime_error on I/O failure.
/// Returns the WAV file names in point order.
std::vector<std::string> write_synthetic_recordings(const std::string& dir, const std::vector<SyntheticPoint>& points,
                                                    const SyntheticCampaignOptions& options);

}  // namespace metrobot::signal
