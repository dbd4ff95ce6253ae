// The transfer function of one loop-back sweep measurement (sound_card.hpp):
// pure computation on the two recorded channels, no device.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/devices/sound_card.hpp"
#include "metrobot/signal/fft.hpp"
#include "metrobot/signal/recordings.hpp"

namespace metrobot::dev {

namespace {

long frames_of(double seconds, double fs) { return std::lround(seconds * fs); }

/// "" when the channel is usable, else why (NaN, clipping: check_recording's words).
std::string channel_problem(const std::vector<double>& x, const char* what, const signal::RecordingChecks& checks) {
  try {
    signal::RecordingChecks c = checks;
    c.silence_level = 0;  // silence is judged against the channel's own noise below
    signal::check_recording(x, what, 0, c);
  } catch (const InputError& e) {
    return fmt::format("{} channel: {} ({})", what, e.message(), e.value());
  }
  return {};
}

double peak_of(const std::vector<double>& x, size_t from, size_t to) {
  double p = 0;
  for (size_t i = from; i < std::min(to, x.size()); ++i) p = std::max(p, std::abs(x[i]));
  return p;
}

double rms_of(const std::vector<double>& x, size_t from, size_t to) {
  double s = 0;
  to = std::min(to, x.size());
  for (size_t i = from; i < to; ++i) s += x[i] * x[i];
  return to > from ? std::sqrt(s / static_cast<double>(to - from)) : 0.0;
}

/// The lag (frames, in [lo, hi]) of the largest cross-correlation of the
/// recording after the preroll with the sweep.
long correlation_lag(const std::vector<double>& rec, long preroll, const std::vector<double>& sweep, long lo, long hi) {
  const std::vector<double> seg(rec.begin() + preroll + lo, rec.end());
  const int n = signal::next_fft_size(static_cast<int>(seg.size() + sweep.size()));
  std::vector<signal::cd> a = signal::rfft(seg, n);
  const std::vector<signal::cd> b = signal::rfft(sweep, n);
  for (size_t k = 0; k < a.size(); ++k) a[k] *= std::conj(b[k]);
  const std::vector<double> c = signal::irfft(a, n);
  long best = 0;
  for (long l = 0; l <= hi - lo && l < n; ++l)
    if (std::abs(c[static_cast<size_t>(l)]) > std::abs(c[static_cast<size_t>(best)])) best = l;
  return best + lo;
}

}  // namespace

std::vector<double> loopback_drive(const signal::SweepParams& sweep, double preroll_s, double tail_s) {
  const std::vector<double> x = signal::generate_sweep(sweep);
  std::vector<double> d(static_cast<size_t>(frames_of(preroll_s, sweep.sample_rate_hz)), 0.0);
  d.insert(d.end(), x.begin(), x.end());
  d.resize(d.size() + static_cast<size_t>(frames_of(tail_s, sweep.sample_rate_hz)), 0.0);
  return d;
}

LoopbackAnalysis analyse_loopback_sweep(const std::vector<double>& mic, const std::vector<double>& ref,
                                        const signal::SweepParams& sweep, double preroll_s, double tail_s,
                                        const signal::DeconvolutionOptions& farina, const std::vector<double>& freqs,
                                        const signal::RecordingChecks& checks) {
  LoopbackAnalysis a;
  const double fs = sweep.sample_rate_hz;
  const long pre = frames_of(preroll_s, fs), tail = frames_of(tail_s, fs), ns = sweep.samples();
  const size_t total = static_cast<size_t>(pre + ns + tail);
  if (mic.size() != total || ref.size() != total) {
    a.message = fmt::format("expected {} recorded frames per channel, got {} (microphone) and {} (reference)", total,
                            mic.size(), ref.size());
    return a;
  }
  for (auto [x, what] : {std::pair{&ref, "reference"}, std::pair{&mic, "microphone"}})
    if (std::string why = channel_problem(*x, what, checks); !why.empty()) {
      a.message = why + ": lower the output level (sweep amplitude) or the input gain";
      return a;
    }
  a.reference_peak_fs = peak_of(ref, 0, total);
  a.microphone_peak_fs = peak_of(mic, 0, total);
  // The preroll's second half is the noise floor (its start may still hold
  // the previous stream's echo on a real card).
  const size_t quiet_from = static_cast<size_t>(pre / 2), quiet_to = static_cast<size_t>(pre);
  const double ref_noise = rms_of(ref, quiet_from, quiet_to), mic_noise = rms_of(mic, quiet_from, quiet_to);
  if (a.reference_peak_fs < 1e-3 || a.reference_peak_fs < 100 * ref_noise) {
    a.message = fmt::format(
        "no loop-back on the reference channel (peak {:.3g} FS, noise before the sweep {:.3g} FS): wire the "
        "output back to the reference input, or route it",
        a.reference_peak_fs, ref_noise);
    return a;
  }
  if (a.microphone_peak_fs < 10 * mic_noise || a.microphone_peak_fs < checks.silence_level) {
    a.message = fmt::format(
        "the microphone channel does not hear the sweep (peak {:.3g} FS, noise before the sweep {:.3g} FS): check "
        "the microphone, its power and the input gain",
        a.microphone_peak_fs, mic_noise);
    return a;
  }
  const long max_lag = tail / 2;
  const std::vector<double> x = signal::generate_sweep(sweep);
  const long lag = correlation_lag(ref, pre, x, -pre / 2, tail);  // searched beyond max_lag, to refuse it
  a.latency_s = static_cast<double>(lag) / fs;
  if (lag >= max_lag) {
    a.message = fmt::format("the loop latency is at least {:.3f} s, beyond tail / 2: raise device.tail_s", a.latency_s);
    return a;
  }
  const size_t keep = static_cast<size_t>(ns + tail - max_lag), start = static_cast<size_t>(pre + lag);
  const std::vector<double> m(mic.begin() + static_cast<long>(start), mic.begin() + static_cast<long>(start + keep));
  const std::vector<double> r(ref.begin() + static_cast<long>(start), ref.begin() + static_cast<long>(start + keep));
  const signal::SweepDeconvolver deconvolver(sweep, farina, keep);
  if (deconvolver.status() != signal::SignalStatus::Ok) {
    a.message = fmt::format("the sweep cannot be deconvolved from {} frames: {}", keep,
                            signal::to_string(deconvolver.status()));
    return a;
  }
  const signal::DeconvolutionResult dm = deconvolver.deconvolve(m), dr = deconvolver.deconvolve(r);
  const signal::PointTransfer t = signal::farina_transfer(dm, &dr, sweep, freqs);
  if (t.status != signal::SignalStatus::Ok) {
    a.message = fmt::format("the {} channel could not be deconvolved: {}",
                            t.reference_failed ? "reference" : "microphone", signal::to_string(t.status));
    return a;
  }
  a.response = t.response;
  a.coherence = t.coherence;
  a.ok = true;
  return a;
}

}  // namespace metrobot::dev
