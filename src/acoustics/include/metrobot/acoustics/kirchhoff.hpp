#pragma once
// The radiated field from pressure and normal particle velocity measured on
// a closed surface around the sources (a pressure-velocity probe such as a
// Microflown PU): the Kirchhoff-Helmholtz integral, with no inverse problem.
//
// For x outside the closed surface S (outward unit normal n, sources inside),
//   P(x) = int_S [ P(y) dG/dn_y(x, y) - G(x, y) dP/dn(y) ] dS_y,
//   G = e^{-ikR} / (4 pi R), R = |x - y|,
//   dG/dn_y = (1 + ikR) G (x - y).n / R^2,
//   dP/dn = -i w rho V_n   (linearised Euler, p(t) = Re{P e^{+iwt}}),
// and for x inside S the same integral is 0 (the extinction theorem: a check
// of the data). Discretisation and quadrature are the BEM's (bem.hpp): P and
// V_n constant per element (P0, values at its collocation point) or linear
// in the element parameters (P1, values at the vertices), on the exact
// sphere or curved PN elements, with bem_element_integrals' adaptive rules
// (relative tolerance BemSolveOptions' default).
// Units: m, Pa, m/s, Hz; frame: the mesh's.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/sources.hpp"

namespace metrobot::acoustics {

struct SurfaceField {
  ElementKind kind = ElementKind::P0;
  std::vector<cd> pressure;         ///< Pa, one per triangle (P0) or vertex (P1)
  std::vector<cd> normal_velocity;  ///< m/s along the outward normal, same layout
};

/// P at `targets_m` from the surface data at `frequency_hz`. InputError
/// (naming `source`) when the mesh is not closed and outward or the data's
/// sizes do not match the mesh.
std::vector<cd> kirchhoff_helmholtz(const TriMesh& surface, const SurfaceField& data, double frequency_hz,
                                    const Medium& medium, const std::vector<Vec3>& targets_m,
                                    const std::string& source = "measurement surface");

/// The integral as a linear map of the data: P(targets) = from_pressure *
/// pressure + from_velocity * normal_velocity (for uncertainty propagation
/// and many data sets on one surface). Same checks as kirchhoff_helmholtz.
struct KirchhoffOperator {
  ElementKind kind = ElementKind::P0;
  Eigen::MatrixXcd from_pressure;  ///< targets x data points: int dG/dn_y phi
  Eigen::MatrixXcd from_velocity;  ///< targets x data points: i w rho int G phi
  std::vector<cd> apply(const SurfaceField& data) const;
};
KirchhoffOperator kirchhoff_operator(const TriMesh& surface, ElementKind kind, double frequency_hz,
                                     const Medium& medium, const std::vector<Vec3>& targets_m,
                                     const std::string& source = "measurement surface");

/// PU readings at measurement_points(surface, kind) (given in that order,
/// each point's `element` says where it goes) as surface data: P as read and
/// the outward normal velocity V_n = -u, u the velocity along the probe's
/// axis (the inward normal). InputError (naming `source`) on mismatched sizes.
SurfaceField pu_surface_field(const std::vector<MeasurementPoint>& points, ElementKind kind,
                              const std::vector<cd>& pressure_pa, const std::vector<cd>& axial_velocity_m_s,
                              const std::string& source = "PU data");

}  // namespace metrobot::acoustics
