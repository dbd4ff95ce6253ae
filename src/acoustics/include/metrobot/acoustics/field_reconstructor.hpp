#pragma once
// One interface for sound-field reconstruction from pressures measured around
// the source: fit at one frequency from points and complex pressures, predict
// at targets, report the regularisation. Implementations: the outgoing
// spherical-wave expansion and equivalent sources (reconstruction.hpp) and the
// indirect BEM (bem.hpp); make_field_reconstructor() picks one from the
// options. A new method is one class here and one case of the factory: the
// jobs call only this interface.
//
// Lifecycle: make -> prepare(every measurement row, once) -> check_targets ->
// per frequency fit() then predict(). prepare() fixes what the data decide
// (the expansion centre when it is not given; the BEM surface and the match of
// rows to collocation points) and refuses data the method cannot use, naming
// the file and line of the row. fit() alone (without prepare) also works.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/reconstruction.hpp"

namespace metrobot::acoustics {

/// True for methods whose unknowns live on the measurement surface and so need
/// a measurement at every collocation point of the closed mesh (the BEM).
bool needs_complete_surface(ReconstructionMethod m);

/// What a fit reports about its regularisation: the figures the results carry.
struct RegularisationReport {
  std::string criterion;  ///< to_string(Regularisation) (expansion, equivalent sources); BEM: the solver "lu" | "gmres"
                          ///< | "tikhonov"
  double lambda = 0;      ///< chosen lambda, relative to the largest singular value (BEM: the Tikhonov lambda, else 0)
  double gcv = 0;         ///< GCV at lambda (infinite when undefined; BEM: NaN, not computed)
  double effective_dof = 0;  ///< sum of the filter factors (BEM: NaN)
  double residual_rel = 0;   ///< |A x - b| / |b|
  double condition = 0;      ///< s_1 / s_min (column-scaled); BEM: the solver's estimate (LU 1/rcond, GMRES Hessenberg)
  bool at_upper_border = false;  ///< lambda chosen at the top of its search range (a failure)
  int iterations = 0;            ///< iterative solver (GMRES) iterations
  bool converged = true;
};

/// One fit at one frequency.
struct FitReport {
  ReconstructionMethod method = ReconstructionMethod::Expansion;
  double frequency_hz = 0;
  double wavenumber = 0;  ///< rad/m
  int measurements = 0;
  int unknowns = 0;
  int order = 0;                 ///< expansion order (0 for the other methods)
  double validity_radius_m = 0;  ///< expansion and equivalent sources: validity_radius(); BEM: 0 (the surface decides)
  RegularisationReport regularisation;
  bool reliable = true;
  std::vector<std::string> reliability_issues;
};

/// Where measurement rows come from, for error messages.
struct MeasurementOrigin {
  std::string file;        ///< names the data (may be empty)
  std::vector<int> lines;  ///< line of each row in `file` (empty: row numbers are not known)
};

class FieldReconstructor {
 public:
  virtual ~FieldReconstructor() = default;
  virtual ReconstructionMethod method() const = 0;
  /// Once, with every measurement row (all frequencies, file order). Returns
  /// notes for the user (e.g. a geometry chosen from where the data lie).
  virtual std::vector<std::string> prepare(const std::vector<Vec3>& positions_m,
                                           const std::vector<double>& frequencies_hz,
                                           const MeasurementOrigin& origin) = 0;
  /// InputError (naming `file`) for targets the method cannot evaluate at all.
  virtual void check_targets(const std::vector<Vec3>& targets_m, const std::string& file) const = 0;
  /// Fits the model at one frequency (replaces the previous fit).
  virtual const FitReport& fit(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa,
                               double frequency_hz) = 0;
  /// Pressure (Pa) of the last fit at the targets.
  virtual std::vector<cd> predict(const std::vector<Vec3>& targets_m) const = 0;
  /// The last fit's report.
  virtual const FitReport& report() const = 0;
  /// Per target: 1 where the last fit is the field, 0 where the method is not
  /// valid (inside the source sphere, the equivalent-source surface, the BEM surface).
  virtual std::vector<char> valid_targets(const std::vector<Vec3>& targets_m) const = 0;
  /// Where the method is valid, in words, over every fit so far (for the warning about invalid targets).
  virtual std::string validity_region() const = 0;
  /// Per-frequency record of the last fit for the prediction sidecar (the
  /// figures above and the method's own), given the prediction targets.
  virtual nlohmann::json fit_json(const std::vector<Vec3>& targets_m) const = 0;
  /// Sidecar fields of the method and its set-up (all frequencies).
  virtual nlohmann::json setup_json() const = 0;
};

/// The BEM's own options (bem-cl, bem-sl).
struct BemReconstructionOptions {
  std::string mesh_path;                ///< measurement mesh = BEM surface (.msh, .ply; read by the factory); required
  std::optional<TriMesh> mesh;          ///< or the mesh itself (then mesh_path only names it)
  std::optional<ElementKind> elements;  ///< empty: what the mesh file declares, else P0
  BemGeometry geometry = BemGeometry::Auto;
  double match_tolerance_m = 1e-4;  ///< measurement position to collocation point
  BemSolveOptions solve;            ///< formulation and medium are set from the method and ReconstructionOptions
  /// InputError naming the field (mesh_path, match_tolerance_m, the BemSolveOptions fields).
  void validate() const;
};

struct FieldReconstructorOptions {
  ReconstructionOptions reconstruction;  ///< method, centre, order, source radius, retraction, regularisation, medium
  bool estimate_center = false;          ///< expansion / equivalent sources: centre from the data in prepare()
  BemReconstructionOptions bem;
};

/// The reconstructor for options.reconstruction.method. Validates the options
/// (InputError naming the field) and, for the BEM, reads the mesh and builds
/// the problem.
std::unique_ptr<FieldReconstructor> make_field_reconstructor(const FieldReconstructorOptions& options);

}  // namespace metrobot::acoustics
