#pragma once
// Sound-field reconstruction from pressures measured on a closed surface
// around the source: outgoing spherical-wave expansion and equivalent
// sources, each a regularised linear least-squares fit.
//
// Convention (docs/ARCHITECTURE.md): p(t) = Re{P e^{+i w t}}, k = w / c, outgoing waves
// e^{-ikr}. Units m, Hz, Pa; positions in the robot base frame.
//
// Spherical-wave expansion about a centre c, r = |x - c|, (theta, phi) the
// polar / azimuth angles of x - c (z axis polar):
//   P(x) = sum_{n=0..N} sum_{m=-n..n} c_nm h_n^(2)(k r) Y_n^m(theta, phi)
//   h_n^(2) = j_n - i y_n   (outgoing for e^{+i w t}; std::sph_bessel / sph_neumann)
//   Y_n^m(theta, phi) = sqrt((2n+1)/(4 pi) (n-m)!/(n+m)!) P_n^m(cos theta) e^{i m phi}, m >= 0
//     (std::sph_legendre: orthonormal, Condon-Shortley phase included)
//   Y_n^{-m} = (-1)^m conj(Y_n^m).
// h_0^(2)(x) = i e^{-ix} / x and Y_0^0 = 1/sqrt(4 pi), so a monopole
// A e^{-ikr}/(4 pi r) at the centre is exactly the n = 0 term with
// c_00 = -i A k / sqrt(4 pi) (tested). Williams, Fourier Acoustics, ch. 6.
//
// Equivalent sources: monopoles g(|x - y_j|) = e^{-ik|x-y_j|}/(4 pi |x-y_j|),
// one per distinct measurement point x_j, at y_j = c + alpha (x_j - c) when a
// retraction alpha is given, else (default) in the directions of the x_j on
// two shells about the source region, radii r_e = max(N/k, a) (N the order the
// source region of radius a calls for, see below; at most 0.6 times the
// smallest measurement radius) and 0.8 r_e alternately (two radii, so that no
// degree n is lost where j_n(k r_e) = 0).
//
// Order and source region. The number of unknowns must come from the source
// region, never from the measurement radius: a field radiated from inside a
// sphere of radius a has negligible degrees above about k a + 3, and a
// measurement sphere of 1.4 m at 4 kHz (order k R + 3 = 105) would ask for
// 11,000 unknowns. Order N = ceil(k a) + 3 when a (source_radius_m) is given;
// otherwise select_expansion_order() picks, among N(r) = ceil(k r) + 3 for
// r up to the smallest measurement radius and with (N + 1)^2 <= M / 2, the
// smallest order within 5 % of the minimum of the least-squares GCV
// G(N) = M |r_N|^2 / (M - (N + 1)^2)^2, and the source radius is estimated as
// (N - 3) / k (the largest radius whose rule gives N).
//
// Validity: the expansion converges outside the source sphere (radius a),
// equivalent sources represent the field outside their surface; targets
// inside (validity_radius()) are reported by invalid_targets().
//
// Reliability: a lambda chosen at the top of its search range (GCV or
// L-curve: the data are "explained" by filtering everything out), a
// residual above half the data, or an underdetermined fit (more unknowns
// than data) that is unregularised or interpolates the data (effective
// degrees of freedom above 0.9 M) mark the model unreliable
// (FieldModel::reliable, reliability_issues).
//
// Regularised solve: the columns of the transfer matrix A (M x n) are scaled
// to unit Euclidean norm (A_s = A D^-1); with the SVD A_s = U S V^H and
// beta = U^H b, the Tikhonov solution of min |A_s y - b|^2 + (lambda s_1)^2 |y|^2 is
//   y = sum_i f_i beta_i / s_i v_i,  f_i = s_i^2 / (s_i^2 + (lambda s_1)^2),
// so lambda is dimensionless, relative to the largest singular value s_1;
// the physical coefficients are D^-1 y. lambda is chosen by
//  - GCV (Golub, Heath, Wahba 1979): minimise G = M |A_s y - b|^2 / (M - sum f_i)^2,
//  - L-curve (Hansen 1992): maximum curvature of (log |r|, log |y|),
// over 20 values per decade in [1e-14, 10], or is given (fixed) or 0 (none:
// pseudo-inverse, singular values below 1e-14 s_1 dropped).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "metrobot/acoustics/sources.hpp"

namespace metrobot::acoustics {

enum class RegularisationKind { Gcv, LCurve, None, Fixed };

struct Regularisation {
  RegularisationKind kind = RegularisationKind::Gcv;
  double lambda = 0;  ///< Fixed only: relative to the largest singular value
};
/// "gcv" | "lcurve" | "none" | "fixed:LAMBDA" (LAMBDA >= 0, finite); InputError naming `field`.
Regularisation parse_regularisation(const std::string& text, const std::string& field = "regularisation");
std::string to_string(const Regularisation& r);

/// Outcome of a regularised solve (a numeric kernel: never throws).
struct TikhonovResult {
  Eigen::VectorXcd x;                           ///< solution in the physical (unscaled) unknowns
  double lambda = 0;                            ///< chosen lambda (relative to s_1)
  double gcv = 0;                               ///< GCV function at the chosen lambda (its minimum for Gcv)
  double dof = 0;                               ///< effective degrees of freedom sum f_i
  double residual_rel = 0;                      ///< |A x - b| / |b|
  double condition = 0;                         ///< s_1 / s_min of the column-scaled matrix
  double solution_norm = 0;                     ///< |y| of the scaled unknowns
  std::vector<double> curve_lambda, curve_gcv;  ///< GCV curve over the search grid (Gcv, LCurve)
  bool at_upper_border = false;  ///< Gcv / LCurve: the choice is at the top of the search range (a failure)
  bool underdetermined = false;  ///< more unknowns than data
};
TikhonovResult solve_tikhonov(const Eigen::MatrixXcd& A, const Eigen::VectorXcd& b, const Regularisation& reg);
/// The column-scaled thin SVD the solve works on, A D^-1 = U diag(s) V^H
/// (D = diag(scale), the column norms): it does not depend on the data, so
/// a caller solving for many data sets with one matrix builds it once.
struct TikhonovSvd {
  Eigen::VectorXd scale, s;
  Eigen::MatrixXcd U, V;
};
TikhonovSvd tikhonov_svd(const Eigen::MatrixXcd& A);
/// solve_tikhonov(A, b, reg) with `svd` = tikhonov_svd(A) (the same numbers).
TikhonovResult solve_tikhonov(const TikhonovSvd& svd, const Eigen::MatrixXcd& A, const Eigen::VectorXcd& b,
                              const Regularisation& reg);

/// Spherical Hankel function of the second kind h_n^(2)(x) = j_n(x) - i y_n(x), x > 0.
cd sph_hankel2(int n, double x);
/// Y_n^m(theta, phi), -n <= m <= n, normalisation above.
cd spherical_harmonic(int n, int m, double theta, double phi);

enum class ReconstructionMethod { Expansion, EquivalentSources, BemCombined, BemSingle };
/// "expansion" | "equivalent-sources" | "bem-cl" | "bem-sl" (case-insensitive); otherwise
/// InputError naming `field` and listing the valid names. to_string() is its inverse.
ReconstructionMethod reconstruction_method_from_string(const std::string& text, const std::string& field = "method");
const char* to_string(ReconstructionMethod m);
/// The valid method names, comma separated (help texts, errors).
std::string reconstruction_method_names();

struct ReconstructionOptions {
  ReconstructionMethod method = ReconstructionMethod::Expansion;
  Vec3 center_m = Vec3::Zero();  ///< expansion centre / retraction centre
  int order = -1;                ///< expansion order N; < 0: ceil(k r_src) + 3, r_src given or estimated
  double source_radius_m =
      -1;  ///< radius of the source region about the centre (m); < 0: estimated (select_expansion_order)
  double retraction =
      -1;  ///< equivalent sources: y = c + retraction (x - c), in (0, 1); <= 0: two shells at N/k, 0.8 N/k
  Regularisation regularisation;
  Medium medium;
  /// InputError naming the field (order, retraction, source_radius_m, center_m, medium). bem-* are
  /// valid here but reconstruct() handles only expansion / equivalent sources; every
  /// method, the BEM included, is reached through make_field_reconstructor()
  /// (field_reconstructor.hpp).
  void validate() const;
};

/// Fitted model at one frequency.
struct FieldModel {
  ReconstructionMethod method = ReconstructionMethod::Expansion;
  double wavenumber = 0;  ///< rad/m
  Vec3 center_m = Vec3::Zero();
  int order = 0;                  ///< expansion
  std::vector<Vec3> sources_m;    ///< equivalent sources
  Eigen::VectorXcd coefficients;  ///< c_nm at index n^2 + n + m, or source strengths (Pa m)
  TikhonovResult solve;
  double source_radius_m = 0;  ///< source region radius used (given or estimated)
  bool source_radius_estimated = false;
  std::vector<int> order_candidates;  ///< select_expansion_order(): orders tried
  std::vector<double> order_gcv;      ///< and their least-squares GCV
  bool reliable = true;
  std::vector<std::string> reliability_issues;
};

/// Order selection from the data (see the header comment).
struct OrderSelection {
  int order = 0;
  double source_radius_m = 0;  ///< (order - 3) / k, >= 0
  bool at_data_cap = false;    ///< the order is the largest the data allow ((N + 1)^2 <= M / 2)
  std::vector<int> orders;
  std::vector<double> gcv;
};
OrderSelection select_expansion_order(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa, double k,
                                      const Vec3& center_m);

/// Default expansion order for wavenumber k and source radius r (m).
int default_expansion_order(double k, double source_radius_m);
/// Columns of the transfer matrix at `points_m` (rows) for a model's unknowns.
Eigen::MatrixXcd transfer_matrix(const FieldModel& model, const std::vector<Vec3>& points_m);
/// Fits the model to measured pressures at one frequency. Options must be valid
/// and the method expansion or equivalent-sources (BEM: bem_solve()).
FieldModel reconstruct(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa, double frequency_hz,
                       const ReconstructionOptions& options);
/// Predicted pressure (Pa) at targets.
std::vector<cd> predict(const FieldModel& model, const std::vector<Vec3>& targets_m);

/// Radius about model.center_m inside which the model is not a valid
/// prediction: expansion, the source radius; equivalent sources, the
/// outermost source.
double validity_radius(const FieldModel& model);
/// Indices of the targets at or inside validity_radius() (for warnings and
/// the per-target `valid` flag of a prediction).
std::vector<size_t> invalid_targets(const FieldModel& model, const std::vector<Vec3>& targets_m);

/// sqrt(sum |p - q|^2 / sum |q|^2).
double relative_l2_error(const std::vector<cd>& predicted, const std::vector<cd>& reference);

}  // namespace metrobot::acoustics
