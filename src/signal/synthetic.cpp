#include "metrobot/signal/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <fmt/format.h>

#include "metrobot/core/files.hpp"

namespace metrobot::signal {

cd Biquad::response(double f_hz, double fs_hz) const {
  const cd z1 = std::polar(1.0, -2.0 * M_PI * f_hz / fs_hz);  // z^{-1}
  return (b0 + z1 * (b1 + z1 * b2)) / (1.0 + z1 * (a1 + z1 * a2));
}

namespace {
Biquad normalised(double b0, double b1, double b2, double a0, double a1, double a2) {
  return Biquad{b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0};
}
}  // namespace

Biquad biquad_highpass(double f0, double q, double fs) {
  const double w = 2 * M_PI * f0 / fs, c = std::cos(w), al = std::sin(w) / (2 * q);
  return normalised((1 + c) / 2, -(1 + c), (1 + c) / 2, 1 + al, -2 * c, 1 - al);
}
Biquad biquad_lowpass(double f0, double q, double fs) {
  const double w = 2 * M_PI * f0 / fs, c = std::cos(w), al = std::sin(w) / (2 * q);
  return normalised((1 - c) / 2, 1 - c, (1 - c) / 2, 1 + al, -2 * c, 1 - al);
}
Biquad biquad_peaking(double f0, double q, double gain_db, double fs) {
  const double A = std::pow(10.0, gain_db / 40.0);
  const double w = 2 * M_PI * f0 / fs, c = std::cos(w), al = std::sin(w) / (2 * q);
  return normalised(1 + al * A, -2 * c, 1 - al * A, 1 + al / A, -2 * c, 1 - al / A);
}

cd LinearSystem::response(double f_hz, double fs_hz) const {
  cd h = gain * std::polar(1.0, -2.0 * M_PI * f_hz * delay_s);
  for (const auto& s : sections) h *= s.response(f_hz, fs_hz);
  return h;
}

LinearSystem LinearSystem::loudspeaker_at(double r_m, double fs, double amplitude, double c) {
  LinearSystem s;
  s.sections = {biquad_highpass(60.0, 0.7, fs), biquad_peaking(2000.0, 1.2, 4.0, fs), biquad_lowpass(16000.0, 0.7, fs)};
  s.gain = amplitude / (4.0 * M_PI * r_m);
  s.delay_s = r_m / c;
  return s;
}

namespace {

// u + a2 u^2 + a3 u^3 + ... evaluated at an oversampled rate (band-limited
// interpolation by FFT), then ideally low-passed back to fs.
std::vector<double> polynomial_oversampled(const std::vector<double>& v, const std::vector<double>& poly) {
  if (poly.empty()) return v;
  const int order = static_cast<int>(poly.size()) + 1;
  const int m = std::max(2, (order + 2) / 2);  // m >= (order + 1) / 2: no alias lands below fs / 2
  const int n = next_fft_size(static_cast<int>(v.size()) + 64);
  const std::vector<cd> V = rfft(v, n);
  const int nb = n / 2 + 1;
  std::vector<cd> Vo(static_cast<size_t>(m * n / 2 + 1), cd(0.0));
  for (int k = 0; k < nb - 1; ++k) Vo[static_cast<size_t>(k)] = V[static_cast<size_t>(k)] * static_cast<double>(m);
  std::vector<double> uo = irfft(Vo, m * n);
  for (double& u : uo) {
    double p = 0, uk = u;
    for (double a : poly) {
      uk *= u;  // u^2, u^3, ...
      p += a * uk;
    }
    u += p;
  }
  const std::vector<cd> Uo = rfft(uo, m * n);
  std::vector<cd> U(static_cast<size_t>(nb), cd(0.0));
  for (int k = 0; k < nb - 1; ++k) U[static_cast<size_t>(k)] = Uo[static_cast<size_t>(k)] / static_cast<double>(m);
  std::vector<double> out = irfft(U, n);
  out.resize(v.size());
  return out;
}

double rms(const std::vector<double>& x, size_t n) {
  n = std::min(n, x.size());
  if (n == 0) return 0.0;
  double s = 0;
  for (size_t i = 0; i < n; ++i) s += x[i] * x[i];
  return std::sqrt(s / static_cast<double>(n));
}

}  // namespace

std::vector<double> white_noise(size_t n, double level, Rng& rng) {
  std::normal_distribution<double> g(0.0, level);
  std::vector<double> x(n);
  for (double& v : x) v = g(rng);
  return x;
}

SyntheticRecording synthesize_recording(const std::vector<double>& e, double fs, const SyntheticOptions& o) {
  SyntheticRecording out;
  out.seed = o.seed;
  const size_t ne = e.size();
  const size_t nrec = ne + static_cast<size_t>(std::lround(std::max(0.0, o.tail_s) * fs));
  std::vector<double> u(nrec, 0.0);
  std::copy(e.begin(), e.end(), u.begin());
  out.reference = u;
  if (!o.nonlinearity_at_output) u = polynomial_oversampled(u, o.polynomial);
  // Biquad cascade, causal, in the time domain.
  for (const auto& s : o.system.sections) {
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    for (double& v : u) {
      const double y = s.b0 * v + s.b1 * x1 + s.b2 * x2 - s.a1 * y1 - s.a2 * y2;
      x2 = x1;
      x1 = v;
      y2 = y1;
      y1 = y;
      v = y;
    }
  }
  // Gain and exact (band-limited) fractional delay in the frequency domain.
  const double dly = std::max(0.0, o.system.delay_s);
  const int n = next_fft_size(static_cast<int>(nrec) + static_cast<int>(std::ceil(dly * fs)) + 1024);
  std::vector<cd> Y = rfft(u, n);
  for (size_t k = 0; k < Y.size(); ++k)
    Y[k] *= o.system.gain * std::polar(1.0, -2.0 * M_PI * static_cast<double>(k) / n * dly * fs);
  Y.back() = cd(0.0);  // the Nyquist bin of a fractional delay is not real
  std::vector<double> y = irfft(Y, n);
  y.resize(nrec);
  if (o.nonlinearity_at_output) y = polynomial_oversampled(y, o.polynomial);

  Rng rng(o.seed);
  out.signal_rms = rms(y, ne);
  if (o.snr_db < 1e9) {
    out.noise_rms = out.signal_rms * std::pow(10.0, -o.snr_db / 20.0);
    const auto nz = white_noise(nrec, out.noise_rms, rng);
    for (size_t i = 0; i < nrec; ++i) y[i] += nz[i];
  }
  if (o.reference_snr_db < 1e9) {
    const auto nz = white_noise(nrec, rms(out.reference, ne) * std::pow(10.0, -o.reference_snr_db / 20.0), rng);
    for (size_t i = 0; i < nrec; ++i) out.reference[i] += nz[i];
  }
  out.recording = std::move(y);
  return out;
}

std::vector<std::string> write_synthetic_recordings(const std::string& dir, const std::vector<SyntheticPoint>& points,
                                                    const SyntheticCampaignOptions& o) {
  const double fs = o.sweep.sample_rate_hz;
  const std::vector<double> x = generate_sweep(o.sweep);
  std::vector<std::string> names;
  std::string manifest = "x,y,z,file,channel,reference,reference_channel\n";
  for (size_t i = 0; i < points.size(); ++i) {
    SyntheticOptions so = o.recording;
    so.system = points[i].system;
    so.system.gain /= o.calibration_pa_per_fs;
    so.seed = o.recording.seed + i;
    const SyntheticRecording r = synthesize_recording(x, fs, so);
    const std::string name = fmt::format("point{:04d}.wav", i + 1);
    write_wav((std::filesystem::path(dir) / name).string(), {r.recording, r.reference}, fs, o.format);
    const Vec3& p = points[i].x_m;
    manifest += fmt::format("{},{},{},{},1,{},2\n", p.x(), p.y(), p.z(), name, name);
    names.push_back(name);
  }
  const SweepParams& s = o.sweep;
  const std::string yaml = fmt::format(
      "# synthetic recordings (metrobot signal::write_synthetic_recordings), noise seed {} (+ point index)\n"
      "sample_rate: {}\n"
      "calibration: {}\n"
      "sweep:\n  f1: {}\n  f2: {}\n  duration: {}\n  fade_in: {}\n  fade_out: {}\n  amplitude: {}\n"
      "  synchronized: {}\n",
      o.recording.seed, fs, o.calibration_pa_per_fs, s.f1_hz, s.f2_hz, s.duration_s, s.fade_in_s, s.fade_out_s,
      s.amplitude, s.synchronized ? "true" : "false");
  write_file_atomic((std::filesystem::path(dir) / "recordings.csv").string(), manifest);
  write_file_atomic((std::filesystem::path(dir) / "recordings.yaml").string(), yaml);
  return names;
}

}  // namespace metrobot::signal
