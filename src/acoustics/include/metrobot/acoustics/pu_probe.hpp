#pragma once
// Simulated pressure-velocity probe (a PU probe such as a Microflown: a
// pressure microphone and a particle-velocity sensor at one point), carried
// by the robot with its axis along the measurement surface's inward normal
// (the probe pose's z axis, mesh.hpp's probe_pose()).
//
// At the actual probe position x (commanded + position noise, one draw per
// point shared by every frequency, as the microphone) and unit axis a:
//   pressure  P(x) + noise (microphone.hpp's unbiased or biased model),
//   velocity  u_a = a . V(x),  V = i grad P / (w rho)  (sources.hpp's
//             particle_velocity, p(t) = Re{P e^{+iwt}}), plus unbiased
//             complex noise of relative standard deviation sigma_velocity:
//             u_a + sigma_velocity |u_a| (n1 + i n2) / sqrt(2).
// The outward normal velocity the Kirchhoff-Helmholtz integral takes
// (kirchhoff.hpp) is then V_n = -u_a (the axis points inwards).
//
// File (one per waypoint, like the microphone's): CSV with the header
//   x,y,z,frequency,re,im,ax,ay,az,u_re,u_im
// x, y, z the commanded position (m, base frame), re, im the pressure (Pa),
// ax, ay, az the commanded probe axis (unit, base frame), u_re, u_im the
// velocity along it (m/s). Its first six columns are the measurement CSV's
// (measurement_io.hpp), so every pressure reader reads a PU file as well.
#include <string>
#include <vector>

#include "metrobot/acoustics/microphone.hpp"
#include "metrobot/acoustics/sources.hpp"

namespace metrobot::acoustics {

/// What a measuring device reads: pressure alone (a microphone) or pressure
/// and the particle velocity along its axis (a PU probe).
enum class ProbeKind { Pressure, Pu };
/// "pressure" | "pu" (case-insensitive, spaces trimmed); InputError naming `field` otherwise.
ProbeKind parse_probe_kind(const std::string& text, const std::string& field = "probe");
const char* to_string(ProbeKind kind);

struct PuProbeOptions {
  MicrophoneOptions microphone;  ///< position noise and the pressure's noise
  double sigma_velocity = 0.0;   ///< relative standard deviation of the velocity (0.01 = 1 %), unbiased
  /// InputError naming sigma_velocity or the MicrophoneOptions field.
  void validate() const;
};

struct PuReading {
  cd pressure_pa = 0;
  cd velocity_m_s = 0;  ///< along the probe axis
};

/// One noisy reading at the actual position `x_m` with unit axis `axis`
/// (the position noise is the caller's: perturb_positions). NaN inside or on a source.
PuReading pu_probe_reading(const std::vector<Source>& sources, const Vec3& x_m, const Vec3& axis, double frequency_hz,
                           const Medium& medium, const PuProbeOptions& options, Rng& rng);

struct PuSample {
  Vec3 x_m = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();
  double frequency_hz = 0;
  cd pressure_pa = 0;
  cd velocity_m_s = 0;
};

std::string format_pu_csv(const std::vector<PuSample>& samples);
/// InputError with file:line:column for missing columns, non-finite values,
/// frequency <= 0 or an axis that is not a unit vector (|a| off 1 by > 1e-6).
std::vector<PuSample> parse_pu_csv(const std::string& text, const std::string& source);

}  // namespace metrobot::acoustics
