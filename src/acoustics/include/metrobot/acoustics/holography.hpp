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
//     along the normal (a cubic through the four values), assembled once as
//     a matrix W so that V_n = W sigma.
// The single layer's interior resonances (k^2 an interior Dirichlet
// eigenvalue of Gamma) make T rank-deficient there; the regularisation
// handles it like any other small singular value, but the velocity the
// density gives is then wrong by an interior mode. The combined layer
// (Brakhage-Werner, `layer: combined`: u = (D + i eta S) sigma, eta = k in
// our e^{+iwt} convention, bem.hpp's combined kernel) has no interior
// resonance: every exterior field is one density's, uniquely, at every k.
// Units m, Hz, Pa, m/s; frame: the mesh's (normally the robot base frame).
#include <memory>
#include <string>
#include <vector>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/reconstruction.hpp"

namespace metrobot::acoustics {

/// The density's potential: single layer S sigma, or the combined layer
/// (D + i eta S) sigma, eta = k (no interior resonance).
enum class HolographyLayer { Single, Combined };
HolographyLayer holography_layer_from_string(const std::string& text, const std::string& field = "layer");
const char* to_string(HolographyLayer layer);

struct HolographyOptions {
  BemProblemOptions surface;  ///< elements (P0/P1) and geometry (Auto: exact sphere or curved PN)
  HolographyLayer layer = HolographyLayer::Single;
  /// Combined layer: eta = eta_factor * k. Larger weighs the single layer
  /// but brings its resonances back: on the 25 cm rounded box
  /// (tests/pipelines/test_characterize_acoustics, with an on-surface
  /// velocity stencil) the velocity error at 500 / 1000 / 2000 Hz was 0.61 /
  /// 0.34 / 0.18 with 1, 0.26 / 0.15 / 0.16 with 4, 0.16 / 0.11 / 0.52 with 16.
  double eta_factor = 4.0;
  Regularisation regularisation;  ///< default GCV
  double quadrature_tolerance = 1e-3;
  int threads = 2;
  Medium medium;
  void validate() const;  ///< InputError naming the field
};

/// What does not depend on the pressures: the surface model, the transfer
/// matrix to the measurement points and the operator from the density to the
/// normal velocity (build once per frequency, solve for many data sets).
struct HolographyModel {
  BemProblem problem;  ///< the object's surface model
  double frequency_hz = 0, wavenumber = 0;
  HolographyLayer layer = HolographyLayer::Single;
  double eta = 0;              ///< combined layer's coupling (1/m); 0 for the single layer
  std::vector<Vec3> points_m;  ///< measurement points
  Eigen::MatrixXcd transfer;   ///< T: pressures at the points from the density
  Eigen::MatrixXcd velocity;   ///< W: outward normal velocity at the collocation points from the density
  TikhonovSvd svd;             ///< of T (column-scaled), for the solves and the band
  double time_s = 0;
};

struct HolographyResult {
  std::shared_ptr<const HolographyModel> model;  ///< the model solved
  Eigen::VectorXcd density;                      ///< single-layer sigma at the unknowns
  TikhonovResult fit;                            ///< lambda, GCV, residual, condition
  std::vector<cd> normal_velocity;               ///< m/s at problem.collocation_m, outward normal
  std::vector<cd> fitted_pa;                     ///< the model's pressures at the measurement points
  std::vector<cd> measured_pa;                   ///< the data fitted
};

/// The model of `object_surface` (closed, outward) for data at `points_m`
/// (outside the object). InputError (naming `source`) for a bad mesh, a
/// measurement point inside the object or a bad frequency.
HolographyModel holography_model(const TriMesh& object_surface, const std::vector<Vec3>& points_m, double frequency_hz,
                                 const HolographyOptions& options, const std::string& source = "object surface");

/// Fits the density to `pressures_pa` (one per measurement point).
HolographyResult holography_solve(std::shared_ptr<const HolographyModel> model, const std::vector<cd>& pressures_pa,
                                  const HolographyOptions& options, const std::string& source = "object surface");

/// Measurement noise as the user states it (not the truth): relative complex
/// noise on the pressure and an isotropic position error per axis.
struct MeasurementNoise {
  double relative = 0.01;
  double position_m = 0.0002;
};

/// Uncertainty of a reconstruction, by linear propagation of the stated
/// noise through the regularised solve at its chosen lambda (the data's
/// covariance diag(relative^2 |p_i|^2 + position^2 |grad p_i|^2) from the
/// fitted field), with `draws` Gaussian draws for the distribution of the
/// relative L2 deviation, plus the regularisation's bias ((R T - I) sigma at
/// the estimate, its noise part's mean square subtracted). When the residual
/// exceeds what the stated noise explains, the covariance is scaled up by
/// their ratio (`noise_scale` > 1). Not in it: the elements' discretisation
/// error (the velocity band is optimistic by about that, 2e-2 at 3 cm
/// elements and 2 kHz) and the geometry's error.
struct HolographyUncertainty {
  std::vector<double> pressure_std_pa;                   ///< per target, |delta p| RMS
  double pressure_rel_median = 0, pressure_rel_p90 = 0;  ///< relative L2 deviation over the targets
  std::vector<double> velocity_std_m_s;                  ///< per collocation point
  double velocity_rel_median = 0, velocity_rel_p90 = 0;
  double noise_scale = 1;
};
HolographyUncertainty holography_uncertainty(const HolographyResult& result, const std::vector<Vec3>& targets_m,
                                             const MeasurementNoise& noise, const HolographyOptions& options, int draws,
                                             Rng& rng);
/// The same for several target sets at once (the resolvent, the data's
/// covariance and the draws shared): one result per set, whose velocity
/// figures are the same in all.
std::vector<HolographyUncertainty> holography_uncertainty_sets(const HolographyResult& result,
                                                               const std::vector<std::vector<Vec3>>& target_sets,
                                                               const MeasurementNoise& noise,
                                                               const HolographyOptions& options, int draws, Rng& rng);

/// Model and solve in one call.
HolographyResult holography_fit(const TriMesh& object_surface, const std::vector<Vec3>& points_m,
                                const std::vector<cd>& pressures_pa, double frequency_hz,
                                const HolographyOptions& options, const std::string& source = "object surface");

/// The reconstructed pressure at targets outside the object.
std::vector<cd> holography_predict(const HolographyResult& result, const std::vector<Vec3>& targets_m,
                                   const HolographyOptions& options);

}  // namespace metrobot::acoustics
