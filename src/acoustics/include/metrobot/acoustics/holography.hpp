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
// W is n x n: above `compress_above` unknowns the combined layer's W is an
// H-matrix (hmatrix.hpp, ACA+ on the same entries; bench/holography_scale:
// 5,780 unknowns, W 174 MB instead of 535, the model in 0.72 of the dense
// one's time, the same velocity). T stays dense: it has one row per
// measurement point, and its SVD is the regularisation's.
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
  /// Combined layer: W (the velocity operator, n x n) is an H-matrix
  /// (hmatrix.hpp) above this many unknowns (< 0: always dense). T (points x
  /// n) stays dense: its SVD is the regularisation's, and the points are
  /// bounded by the campaign.
  int compress_above = 6000;
  double compression_tolerance = 1e-4;  ///< W's ACA tolerance (relative, per block)
  int threads = 2;
  Medium medium;
  void validate() const;  ///< InputError naming the field
};

class HMatrix;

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
  /// W: outward normal velocity at the collocation points from the density;
  /// dense, or empty and `velocity_compressed` (velocity_times() applies either).
  Eigen::MatrixXcd velocity;
  std::shared_ptr<const HMatrix> velocity_compressed;
  double velocity_bytes = 0;  ///< W's storage
  /// W's rows `velocity_check_rows` (dense in both cases).
  Eigen::MatrixXcd velocity_rows;
  /// The check: W's stencil with a 1.5 times wider spacing, at the rows
  /// `velocity_check_rows` of W (up to 400): the stencil error's estimate.
  Eigen::MatrixXcd velocity_check;
  std::vector<int> velocity_check_rows;
  TikhonovSvd svd;  ///< of T (column-scaled), for the solves and the band
  double time_s = 0;
};

/// W X (X: n x c), dense or compressed.
Eigen::MatrixXcd velocity_times(const HolographyModel& model, const Eigen::MatrixXcd& X);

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

/// A rigid error shared by a group of points: the turntable's angle error of
/// one set-up (the points measured with the table at a commanded angle are
/// mapped back by that angle; the true one differs by a N(0, sigma) draw),
/// a rotation about the axis through `axis_point` along `axis_dir`.
struct RigidTurnError {
  Vec3 axis_point = Vec3::Zero(), axis_dir = Vec3::UnitZ();
  double sigma_rad = 0;
  std::vector<int> points;  ///< indices into the model's measurement points
};

/// Measurement noise as the user states it (not the truth): relative complex
/// noise on the pressure, an isotropic position error per axis, and the
/// set-ups' turntable-angle errors.
struct MeasurementNoise {
  double relative = 0.01;
  double position_m = 0.0002;
  std::vector<RigidTurnError> turns;
  /// Planned points of the measurement surface left unmeasured (a hole):
  /// the band's prior is that of the whole surface, so that the hole's
  /// share of the field is as uncertain as the rest (without it, the prior
  /// fitted to the holed data says the hole holds little).
  std::vector<Vec3> unmeasured_m;
};

/// Uncertainty of a reconstruction: the distribution of its error under the
/// Bayesian reading of the Tikhonov solve. The density (column-scaled,
/// y = D sigma) has a prior of variance tau^2 (s_i / s_1)^(2 alpha) along
/// the i-th right singular vector of T (a smoothness prior; alpha = 0 is
/// white, and only then does the null space of T get variance), (tau, alpha)
/// the data's empirical-Bayes estimate (the marginal likelihood of the data's
/// SVD coefficients). Below the filter's break (s_i^2 < mu, the modes the
/// solve damps) the data cannot tell the exponent (the likelihood is flat in
/// it) although the near field and the velocity rest on those modes, and an
/// object with edges has a rougher density there than a sphere: the draws
/// integrate over the tail's exponent from alpha down to 0 (white). With unmeasured points (a hole) the prior is drawn
/// in the modes of the whole surface's transfer (measured and unmeasured points), and its variance is scaled by a
/// leave-patch-out calibration: patches of measured points of the hole's size are left out in turn and predicted from
/// the rest, and the factor (>= 1, `prior_calibration`) makes the predicted mean square error there match the observed
/// one. The data noise is the stated one (diag(relative^2 |p_i|^2 + position^2 |grad p_i|^2) from the fitted field,
/// plus each stated turn's shared rotation). The error of the estimate at its chosen lambda is then
///   (R T - I) y + R delta_b,
/// the first term the regularisation's (the damped modes: a hole in the
/// measurement surface, the fine detail of the velocity); `draws` Gaussian
/// draws of it give the distribution of the relative L2 error of each
/// quantity. When the residual exceeds what the stated noise explains, the
/// noise is scaled up by their ratio (`noise_scale` > 1). The velocity
/// stencil's own error on the estimate, Richardson's estimate from a
/// stencil 1.5 times wider (`velocity_stencil_rel`), joins the draws'
/// velocity errors in quadrature. Measured over 20 seeds (tests): on the
/// 25 cm box (combined layer, 2 kHz, a hole) 20 of 20 below p90 for the far
/// field, the near field and the velocity; on a sphere (single layer)
/// 17 / 19 of 20 below p90 for the far field / velocity; the single layer's
/// velocity on the box, which reads the P0 density through the jump
/// sigma / 2, 20 of 20 (2 of 20 with the head's exponent in the tail too);
/// on the scanned cabinet at 2 kHz (bench/characterize_band) the far field
/// and the velocity hold (18 and 20 of 20 below p90) but the near field is
/// short: 10 of 20 below p90, its errors' median 1.07 times the band's. Not in
/// it: the geometry's error (small
/// for the pressure: on the box, a believed mesh 0.43 mm RMS off gave
/// far-field errors of 1.18e-3 / 1.75e-3 / 2.88e-3 against 1.19e-3 / 1.71e-3
/// / 3.16e-3 with the true mesh, tests/pipelines/test_characterize_acoustics).
struct HolographyUncertainty {
  std::vector<double> pressure_std_pa;                   ///< per target, |delta p| RMS
  double pressure_rel_median = 0, pressure_rel_p90 = 0;  ///< relative L2 error over the targets
  std::vector<double> velocity_std_m_s;                  ///< per collocation point
  double velocity_rel_median = 0, velocity_rel_p90 = 0;
  /// The velocity stencil's own error (relative L2, Richardson's estimate
  /// from a stencil 1.5 times wider), in the velocity figures above in
  /// quadrature with each draw's.
  double velocity_stencil_rel = 0;
  double noise_scale = 1;
  double prior_scale = 0;        ///< tau (scaled density units)
  double prior_alpha = 0;        ///< the prior's smoothness exponent
  double prior_calibration = 1;  ///< the hole's leave-patch-out factor on the prior's variance (1: no hole)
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
