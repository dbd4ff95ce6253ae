// The indirect BEM (bem.hpp) behind the FieldReconstructor interface: the
// measurement mesh is the BEM surface, every measurement row is matched to a
// collocation point, and every collocation point needs one row per frequency.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "field_reconstructor_impl.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {

void BemReconstructionOptions::validate() const {
  if (!(std::isfinite(match_tolerance_m) && match_tolerance_m > 0))
    throw InputError("", 0, "match_tolerance_m", "must be positive (m)", fmt::format("{}", match_tolerance_m));
  solve.validate();
}

namespace detail {
namespace {

bool all_matched(const std::vector<int>& m) {
  return std::all_of(m.begin(), m.end(), [](int c) { return c >= 0; });
}

class BemReconstructor final : public FieldReconstructor {
 public:
  explicit BemReconstructor(const FieldReconstructorOptions& o) : method_(o.reconstruction.method), options_(o.bem) {
    options_.solve.formulation =
        method_ == ReconstructionMethod::BemSingle ? BemFormulation::Single : BemFormulation::Combined;
    options_.solve.medium = o.reconstruction.medium;
    if (options_.mesh_path.empty() && !options_.mesh)
      throw InputError("", 0, "mesh_path",
                       std::string("method ") + to_string(method_) + " needs the measurement mesh (the BEM surface)");
    options_.validate();
    std::optional<ElementKind> declared;
    if (!options_.mesh) options_.mesh = read_mesh(options_.mesh_path, &declared);
    BemProblemOptions po;
    po.elements = options_.elements.value_or(declared.value_or(ElementKind::P0));  // what the mesh was made for
    po.geometry = options_.geometry;
    problem_ = bem_problem(*options_.mesh, po, options_.mesh_path);
    geometry_rule_ = po.geometry == BemGeometry::Auto ? "auto" : "given (geometry)";
    report_.method = method_;
  }

  ReconstructionMethod method() const override { return method_; }

  std::vector<std::string> prepare(const std::vector<Vec3>& positions_m, const std::vector<double>& frequencies_hz,
                                   const MeasurementOrigin& origin) override;

  void check_targets(const std::vector<Vec3>&, const std::string&) const override {}

  const FitReport& fit(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa,
                       double frequency_hz) override {
    MB_DEMAND(points_m.size() == pressures_pa.size(), "BemReconstructor::fit(): one pressure per point");
    const std::vector<int> match = match_collocation_points(problem_, points_m, options_.match_tolerance_m);
    const std::vector<int> none;
    check_rows(match, none, MeasurementOrigin{}, frequency_hz);
    std::vector<cd> p(problem_.unknowns(), cd(0));
    for (size_t i = 0; i < match.size(); ++i) p[match[i]] = pressures_pa[i];
    solution_ = bem_solve(problem_, p, frequency_hz, options_.solve);
    predict_s_ = 0;
    FitReport& r = report_;
    r = FitReport{};
    r.method = method_;
    r.frequency_hz = frequency_hz;
    r.wavenumber = solution_.wavenumber;
    r.measurements = static_cast<int>(points_m.size());
    r.unknowns = problem_.unknowns();
    r.regularisation.criterion = to_string(solution_.solver);
    r.regularisation.lambda = solution_.solver == BemSolver::Tikhonov ? options_.solve.tikhonov_lambda : 0.0;
    r.regularisation.gcv = std::numeric_limits<double>::quiet_NaN();
    r.regularisation.effective_dof = std::numeric_limits<double>::quiet_NaN();
    r.regularisation.residual_rel = solution_.residual_rel;
    r.regularisation.condition = solution_.condition_estimate;
    r.regularisation.iterations = solution_.iterations;
    r.regularisation.converged = solution_.converged;
    if (!solution_.converged) {
      r.reliable = false;
      r.reliability_issues.push_back(
          fmt::format("{:g} Hz: the solver did not converge (residual {:.3e})", frequency_hz, solution_.residual_rel));
    }
    return r;
  }

  std::vector<cd> predict(const std::vector<Vec3>& targets_m) const override {
    const auto t0 = std::chrono::steady_clock::now();
    auto q = bem_predict(problem_, solution_, targets_m, options_.solve);
    predict_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return q;
  }
  const FitReport& report() const override { return report_; }

  std::vector<char> valid_targets(const std::vector<Vec3>& targets_m) const override {
    // The representation is the exterior field: targets inside (or on) the
    // closed surface get the interior field of the layer potentials, not the field.
    std::vector<char> valid(targets_m.size(), 1);
    for (size_t t = 0; t < targets_m.size(); ++t)
      valid[t] = problem_.geometry == BemGeometry::Sphere
                     ? (targets_m[t] - problem_.sphere_center_m).norm() > problem_.sphere_radius_m * (1 + 1e-9)
                     : !inside_closed_mesh(problem_.mesh, targets_m[t]);
    return valid;
  }

  std::string validity_region() const override {
    return problem_.geometry == BemGeometry::Sphere
               ? fmt::format(
                     "the BEM predicts the exterior field only, outside the measurement sphere of radius "
                     "{:.4f} m",
                     problem_.sphere_radius_m)
               : "the BEM predicts the exterior field only, outside the mesh " + options_.mesh_path;
  }

  nlohmann::json fit_json(const std::vector<Vec3>&) const override {
    const BemSolution& sol = solution_;
    nlohmann::json e;
    e["frequency_hz"] = report_.frequency_hz;
    e["method"] = to_string(method_);
    e["measurements"] = report_.measurements;
    e["unknowns"] = problem_.unknowns();
    e["wavenumber_rad_m"] = sol.wavenumber;
    if (options_.solve.formulation == BemFormulation::Combined) e["eta_1_m"] = sol.eta;
    e["solver"] = to_string(sol.solver);
    e["iterations"] = sol.iterations;
    e["converged"] = sol.converged;
    e["residual_relative"] = sol.residual_rel;
    e["condition_number"] =
        std::isfinite(sol.condition_estimate) ? nlohmann::json(sol.condition_estimate) : nlohmann::json(nullptr);
    e["assembly_s"] = sol.assembly_s;
    e["solve_s"] = sol.solve_s;
    e["predict_s"] = predict_s_;
    e["kernel_evaluations"] = sol.kernel_evaluations;
    e["matrix_bytes"] = sol.matrix_bytes;
    if (problem_.geometry == BemGeometry::Sphere) e["ka"] = sol.wavenumber * problem_.sphere_radius_m;
    return e;
  }

  nlohmann::json setup_json() const override {
    const BemSolveOptions& so = options_.solve;
    nlohmann::json j;
    j["representation"] =
        so.formulation == BemFormulation::Single
            ? "u = S sigma, collocation S sigma = p (first kind)"
            : "u = D sigma + i eta S sigma, collocation (1/2 I + K + i eta S) sigma = p (Brakhage-Werner)";
    j["mesh"] = options_.mesh_path;
    j["elements"] = to_string(problem_.elements);
    j["geometry"] = to_string(problem_.geometry);
    j["geometry_rule"] = geometry_rule_;
    if (problem_.geometry == BemGeometry::Sphere) {
      j["sphere_center_m"] = {problem_.sphere_center_m.x(), problem_.sphere_center_m.y(), problem_.sphere_center_m.z()};
      j["sphere_radius_m"] = problem_.sphere_radius_m;
    }
    j["unknowns"] = problem_.unknowns();
    j["match_tolerance_m"] = options_.match_tolerance_m;
    j["quadrature_tolerance"] = so.quadrature_tolerance;
    j["gmres_tolerance"] = so.gmres_tolerance;
    j["lu_max_unknowns"] = so.lu_max_unknowns;
    j["tikhonov_lambda"] = so.tikhonov_lambda;
    j["threads"] = so.threads;
    return j;
  }

 private:
  /// Collocation points where the measurements sit, in words (for errors).
  std::string where() const {
    return problem_.elements == ElementKind::P0
               ? fmt::format("element centroids on the {} surface", to_string(problem_.geometry))
               : std::string("mesh vertices");
  }
  /// The rows of one frequency (`match`: their collocation points; `rows`:
  /// their indices into origin.lines, empty: none) cover every collocation
  /// point exactly once, else InputError naming the file and line.
  void check_rows(const std::vector<int>& match, const std::vector<int>& rows, const MeasurementOrigin& origin,
                  double f) const;

  ReconstructionMethod method_;
  BemReconstructionOptions options_;
  BemProblem problem_;
  std::string geometry_rule_;
  BemSolution solution_;
  FitReport report_;
  mutable double predict_s_ = 0;
};

void BemReconstructor::check_rows(const std::vector<int>& match, const std::vector<int>& rows,
                                  const MeasurementOrigin& origin, double f) const {
  const int n = problem_.unknowns();
  // Line of row i (1-based index of the row when the origin has no lines).
  const auto line_of = [&](size_t i) {
    const size_t r = rows.empty() ? i : static_cast<size_t>(rows[i]);
    return r < origin.lines.size() ? origin.lines[r] : static_cast<int>(r) + 1;
  };
  for (size_t i = 0; i < match.size(); ++i)
    if (match[i] < 0)
      throw InputError(
          origin.file, origin.lines.empty() ? 0 : line_of(i), "x,y,z",
          fmt::format("measurement point {} is off the mesh {}: no {} collocation point ({}) within the "
                      "match tolerance {} m",
                      i + 1, options_.mesh_path, to_string(problem_.elements), where(), options_.match_tolerance_m));
  std::vector<int> line(n, 0);
  for (size_t i = 0; i < match.size(); ++i) {
    const int c = match[i];
    if (line[c] != 0)
      throw InputError(origin.file, origin.lines.empty() ? 0 : line_of(i), "x,y,z",
                       fmt::format("second measurement of collocation point {} at {} Hz (the first is on line {})",
                                   c + 1, f, line[c]));
    line[c] = line_of(i);
  }
  for (int c = 0; c < n; ++c)
    if (line[c] == 0) {
      const Vec3& x = problem_.collocation_m[c];
      throw InputError(
          origin.file, origin.lines.empty() || match.empty() ? 0 : line_of(0), "x,y,z",
          fmt::format("no measurement at {} Hz (rows from this line on) for collocation point {} at "
                      "({:.6f}, {:.6f}, {:.6f}) m of {} ({} {}): every point needs one row per "
                      "frequency",
                      f, c + 1, x.x(), x.y(), x.z(), options_.mesh_path, to_string(problem_.elements), where()));
    }
}

std::vector<std::string> BemReconstructor::prepare(const std::vector<Vec3>& pos, const std::vector<double>& freqs,
                                                   const MeasurementOrigin& origin) {
  std::vector<std::string> notes;
  auto match = match_collocation_points(problem_, pos, options_.match_tolerance_m);
  if (options_.geometry == BemGeometry::Auto && problem_.elements == ElementKind::P0 && !all_matched(match)) {
    // A mesh tool (or FreeFEM) puts P0 data at the centroids of the flat
    // triangles, not on the exact / curved surface: collocate there.
    BemProblemOptions flat;
    flat.elements = problem_.elements;
    flat.geometry = BemGeometry::Flat;
    BemProblem pf = bem_problem(*options_.mesh, flat, options_.mesh_path);
    auto mf = match_collocation_points(pf, pos, options_.match_tolerance_m);
    if (all_matched(mf)) {
      notes.push_back(
          fmt::format("`geometry` auto: the measurements lie at the centroids of the flat triangles of {}, "
                      "not on the {} surface: using the flat geometry (`geometry` flat says so explicitly)",
                      options_.mesh_path, to_string(problem_.geometry)));
      geometry_rule_ = fmt::format("auto: measurements at flat centroids (the {} surface's do not match)",
                                   to_string(problem_.geometry));
      problem_ = std::move(pf);
      match = std::move(mf);
    }
  }
  for (size_t i = 0; i < match.size(); ++i)
    if (match[i] < 0) {
      const Vec3& x = pos[i];
      throw InputError(origin.file, i < origin.lines.size() ? origin.lines[i] : 0, "x,y,z",
                       fmt::format("measurement point ({}, {}, {}) m is off the mesh {}: no {} collocation point ({}) "
                                   "within `match_tolerance_m` {} m (`geometry` flat|sphere|curved chooses the surface "
                                   "whose centroids are the collocation points, `elements` P0|P1 centroids or "
                                   "vertices)",
                                   x.x(), x.y(), x.z(), options_.mesh_path, to_string(problem_.elements), where(),
                                   options_.match_tolerance_m));
    }
  std::map<double, std::vector<int>> by_freq;
  for (size_t i = 0; i < pos.size() && i < freqs.size(); ++i) by_freq[freqs[i]].push_back(static_cast<int>(i));
  for (const auto& [f, rows] : by_freq) {
    std::vector<int> m;
    for (int i : rows) m.push_back(match[i]);
    check_rows(m, rows, origin, f);
  }
  return notes;
}

}  // namespace

std::unique_ptr<FieldReconstructor> make_bem_reconstructor(const FieldReconstructorOptions& options) {
  return std::make_unique<BemReconstructor>(options);
}

}  // namespace detail
}  // namespace metrobot::acoustics
