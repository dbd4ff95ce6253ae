#pragma once
// Analytic sound sources in a homogeneous medium.
//
// Convention (docs/ARCHITECTURE.md): p(t) = Re{P e^{+i w t}}, k = w / c. With this
// sign an outgoing wave is e^{-ikr}, and the free-field Green's function is
// g(r) = e^{-ikr} / (4 pi r).
//
//  - monopole at s, amplitude A (Pa m):      P = A g(|x - s|)
//  - dipole (two monopoles): +A at s + d n/2, -A at s - d n/2
//  - point dipole, moment A (Pa m^2), axis n: the limit of the above as
//    d -> 0 with A d fixed,  P = A n.grad_s g = A (n.r^) (1 + ikr) e^{-ikr} / (4 pi r^2),
//    r^ = (x - s)/r  (so it points +n like the two-monopole dipole)
//  - pulsating sphere, radius a, normal surface velocity amplitude u (m/s,
//    positive outward): from the linearised Euler equation i w rho V = -dP/dr
//    and P = B e^{-ikr}/r one gets V(a) = B e^{-ika} (1 + ika)/(i w rho a^2), so
//      P(r) = i rho c k a^2 u / (1 + ika) * e^{-ik(r - a)} / r      (r >= a)
//    and at the surface P(a) = z u with the specific acoustic impedance
//    z = rho c ika / (1 + ika) (pressure leads velocity, mass-like at small ka).
//    (Kinsler et al., Fundamentals of Acoustics, 4th ed., sec. 7.5, which uses
//    the same e^{+j w t} convention.)
// Units: metres, Pa, Hz, m/s, kg/m^3. Positions in the robot base frame.
#include <complex>
#include <string>
#include <vector>

#include "metrobot/core/geometry.hpp"

namespace metrobot::acoustics {

using cd = std::complex<double>;

/// Homogeneous fluid. Defaults: air at about 20 C.
struct Medium {
  double sound_speed_m_s = 343.0;
  double density_kg_m3 = 1.2;
  void validate() const;  ///< InputError naming sound_speed_m_s / density_kg_m3
  double wavenumber(double frequency_hz) const { return 2.0 * M_PI * frequency_hz / sound_speed_m_s; }
};

enum class SourceKind { Monopole, Dipole, PointDipole, PulsatingSphere };

struct Source {
  SourceKind kind = SourceKind::Monopole;
  Vec3 position_m = Vec3::Zero();
  Vec3 axis = Vec3::UnitZ();  ///< unit (dipoles)
  double separation_m = 0;    ///< dipole
  cd amplitude = 1.0;         ///< monopole, dipole: Pa m; point dipole: Pa m^2
  double radius_m = 0;        ///< pulsating sphere
  double velocity_m_s = 0;    ///< pulsating sphere
};

/// Free-field Green's function e^{-ikr}/(4 pi r).
cd green(double k, double r);

/// Complex pressure (Pa) of one source at x (base frame). A point inside a
/// pulsating sphere (r < a) or on a singular point gives NaN (kernels do not throw).
cd pressure(const Source& s, const Vec3& x_m, double frequency_hz, const Medium& medium);
/// Sum over sources.
cd pressure(const std::vector<Source>& sources, const Vec3& x_m, double frequency_hz, const Medium& medium);

using Vec3c = Eigen::Matrix<cd, 3, 1>;
/// Gradient of the complex pressure (Pa/m) at x, analytic for every kind
/// (NaN where pressure() is NaN).
Vec3c pressure_gradient(const Source& s, const Vec3& x_m, double frequency_hz, const Medium& medium);
Vec3c pressure_gradient(const std::vector<Source>& sources, const Vec3& x_m, double frequency_hz, const Medium& medium);
/// Particle velocity (m/s) from the linearised Euler equation
/// i w rho V = -grad P:  V = i grad P / (w rho).
Vec3c particle_velocity(const std::vector<Source>& sources, const Vec3& x_m, double frequency_hz, const Medium& medium);

/// Distance from x to where the source is singular or undefined (r for a
/// monopole or point dipole, the nearer pole of a dipole, r - a for a sphere).
double clearance(const Source& s, const Vec3& x_m);

/// Parses a CLI source spec: tokens joined with '+':
///   monopole:x,y,z[,amp]   dipole:x,y,z,nx,ny,nz,d[,amp]
///   pointdipole:x,y,z,nx,ny,nz[,amp]   sphere:x,y,z,a,u
/// (amp real, default 1; axes are normalised). InputError naming `field` and the token.
std::vector<Source> parse_source_spec(const std::string& spec, const std::string& field = "source");
/// Canonical spec text of a source list (parse_source_spec round-trips it).
std::string format_source_spec(const std::vector<Source>& sources);

}  // namespace metrobot::acoustics
