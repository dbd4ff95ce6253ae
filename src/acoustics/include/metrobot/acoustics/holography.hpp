#pragma once
// Near-field acoustic holography by inverse BEM on the object's own surface
// (issue 12.6): pressures measured on a surface around the object give a
// single-layer density on the object's (scanned) closed surface, from which
// the normal surface velocity of the object and the radiated field anywhere
// outside it follow. Unlike bem.hpp's reconstruction (the layer on the
// measurement surface itself, valid only outside it), the layer sits on the
// structure, so the field between the structure and the measurement surface
// and the surface velocity are reconstructed too; the price is an inverse
// problem (a smoothing operator), solved by Tikhonov regularisation with the
// parameter chosen by GCV or the L-curve (reconstruction.hpp).
//
//   u(x) = (S sigma)(x) = int_Gamma G(x, y) sigma(y) dS_y,   Gamma the object's surface;
//   data: u(x_i) = p_i at the measurement points (off Gamma, outside it);
//   T_ij = (S phi_j)(x_i) by bem_element_integrals (adaptive quadrature);
//   sigma = argmin |T sigma - p|^2 + lambda^2 |sigma|^2 (column-scaled);
//   normal velocity on Gamma (outward, p(t) = Re{P e^{+iwt}}):
//     V_n = i (du/dn) / (w rho),  du/dn from u at the collocation point (the
//     continuous single layer) and at 0.3, 0.6, 0.9 element diameters out
//     along the normal (a cubic through the four values).
// The single layer's interior resonances (k^2 an interior Dirichlet
// eigenvalue of Gamma) make T rank-deficient there; the regularisation
// handles it like any other small singular value.
// Units m, Hz, Pa, m/s; frame: the mesh's (normally the robot base frame).
#include <string>
#include <vector>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/reconstruction.hpp"

namespace metrobot::acoustics {

struct HolographyOptions {
  BemProblemOptions surface;        ///< elements (P0/P1) and geometry (Auto: exact sphere or curved PN)
  Regularisation regularisation;    ///< default GCV
  double quadrature_tolerance = 1e-3;
  int threads = 2;
  Medium medium;
  void validate() const;            ///< InputError naming the field
};

struct HolographyResult {
  BemProblem problem;               ///< the object's surface model
  double frequency_hz = 0, wavenumber = 0;
  Eigen::VectorXcd density;         ///< single-layer sigma at the unknowns
  TikhonovResult fit;               ///< lambda, GCV, residual, condition
  std::vector<cd> normal_velocity;  ///< m/s at problem.collocation_m, outward normal
  double time_s = 0;
};

/// Fits the layer on `object_surface` (closed, outward) to `pressures_pa` at
/// `points_m` (outside the object). InputError (naming `source`) for a bad
/// mesh, mismatched sizes or a measurement point inside the object.
HolographyResult holography_fit(const TriMesh& object_surface, const std::vector<Vec3>& points_m,
                                const std::vector<cd>& pressures_pa, double frequency_hz,
                                const HolographyOptions& options, const std::string& source = "object surface");

/// The reconstructed pressure at targets outside the object.
std::vector<cd> holography_predict(const HolographyResult& result, const std::vector<Vec3>& targets_m,
                                   const HolographyOptions& options);

}  // namespace metrobot::acoustics
