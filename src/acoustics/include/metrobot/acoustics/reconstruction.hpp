#pragma once
// Sound-field reconstruction from pressures measured on a closed surface
// around the source: outgoing spherical-wave expansion and equivalent
// sources, each a regularised linear least-squares fit.
//
// Convention (DESIGN.md): p(t) = Re{P e^{+i w t}}, k = w / c, outgoing waves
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
// Equivalent sources: monopoles g(|x - y_j|) = e^{-ik|x-y_j|}/(4 pi |x-y_j|)
// at y_j = c + alpha (x_j - c), the measurement points retracted towards the
// centre by alpha (default 0.6), one per distinct measurement point.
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
Regularisation parse_regularisation(const std::string& text, const std::string& field = "--regularisation");
std::string to_string(const Regularisation& r);

/// Outcome of a regularised solve (a numeric kernel: never throws).
struct TikhonovResult {
  Eigen::VectorXcd x;          ///< solution in the physical (unscaled) unknowns
  double lambda = 0;           ///< chosen lambda (relative to s_1)
  double gcv = 0;              ///< GCV function at the chosen lambda (its minimum for Gcv)
  double dof = 0;              ///< effective degrees of freedom sum f_i
  double residual_rel = 0;     ///< |A x - b| / |b|
  double condition = 0;        ///< s_1 / s_min of the column-scaled matrix
  double solution_norm = 0;    ///< |y| of the scaled unknowns
  std::vector<double> curve_lambda, curve_gcv;  ///< GCV curve over the search grid (Gcv, LCurve)
};
TikhonovResult solve_tikhonov(const Eigen::MatrixXcd& A, const Eigen::VectorXcd& b, const Regularisation& reg);

/// Spherical Hankel function of the second kind h_n^(2)(x) = j_n(x) - i y_n(x), x > 0.
cd sph_hankel2(int n, double x);
/// Y_n^m(theta, phi), -n <= m <= n, normalisation above.
cd spherical_harmonic(int n, int m, double theta, double phi);

enum class ReconstructionMethod { Expansion, EquivalentSources, BemCombined, BemSingle };
/// "expansion" | "equivalent-sources" | "bem-cl" | "bem-sl"; InputError naming `field` otherwise.
ReconstructionMethod parse_method(const std::string& text, const std::string& field = "--method");
const char* to_string(ReconstructionMethod m);

struct ReconstructionOptions {
  ReconstructionMethod method = ReconstructionMethod::Expansion;
  Vec3 center_m = Vec3::Zero();   ///< expansion centre / retraction centre
  int order = -1;                 ///< expansion order N; < 0: ceil(k r_src) + 3
  double source_radius_m = -1;    ///< r_src for the default order; < 0: the smallest measurement radius
  double retraction = 0.6;        ///< equivalent sources: y = c + retraction (x - c), in (0, 1)
  Regularisation regularisation;
  Medium medium;
  /// InputError naming the field (--order, --retraction, --center, medium). bem-* are
  /// valid here but reconstruct() handles only expansion / equivalent sources; the
  /// BEM lives in bem.hpp (it needs the mesh).
  void validate() const;
};

/// Fitted model at one frequency.
struct FieldModel {
  ReconstructionMethod method = ReconstructionMethod::Expansion;
  double wavenumber = 0;          ///< rad/m
  Vec3 center_m = Vec3::Zero();
  int order = 0;                  ///< expansion
  std::vector<Vec3> sources_m;    ///< equivalent sources
  Eigen::VectorXcd coefficients;  ///< c_nm at index n^2 + n + m, or source strengths (Pa m)
  TikhonovResult solve;
};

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

/// sqrt(sum |p - q|^2 / sum |q|^2).
double relative_l2_error(const std::vector<cd>& predicted, const std::vector<cd>& reference);

}  // namespace metrobot::acoustics
