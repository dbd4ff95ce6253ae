// The least-squares reconstructors (spherical-wave expansion, equivalent
// sources) behind the FieldReconstructor interface, and the factory.
#include "metrobot/acoustics/field_reconstructor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "field_reconstructor_impl.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {

bool needs_complete_surface(ReconstructionMethod m) {
  return m == ReconstructionMethod::BemCombined || m == ReconstructionMethod::BemSingle;
}

namespace detail {
namespace {

/// Both least-squares methods: reconstruct() / predict() on a FieldModel.
class ModelReconstructor : public FieldReconstructor {
 public:
  explicit ModelReconstructor(const FieldReconstructorOptions& o)
      : options_(o.reconstruction), estimate_(o.estimate_center) {
    options_.validate();
    report_.method = options_.method;
  }
  ReconstructionMethod method() const override { return options_.method; }

  std::vector<std::string> prepare(const std::vector<Vec3>& positions_m, const std::vector<double>&,
                                   const MeasurementOrigin&) override {
    if (!estimate_ || positions_m.empty()) return {};
    Vec3 c;
    double rad = 0;
    if (positions_m.size() >= 4 && fit_sphere(positions_m, c, rad, 1e-3)) {
      options_.center_m = c;
      center_rule_ = "centre of the sphere through the measurement points";
    } else {
      c = Vec3::Zero();
      for (const auto& p : positions_m) c += p;
      options_.center_m = c / static_cast<double>(positions_m.size());
      center_rule_ = "mean of the measurement points";
    }
    return {};
  }

  void check_targets(const std::vector<Vec3>&, const std::string&) const override {}

  const FitReport& fit(const std::vector<Vec3>& points_m, const std::vector<cd>& pressures_pa,
                       double frequency_hz) override {
    MB_DEMAND(points_m.size() == pressures_pa.size(), "FieldReconstructor::fit(): one pressure per point");
    model_ = reconstruct(points_m, pressures_pa, frequency_hz, options_);
    rmax_ = 0;
    for (const auto& x : points_m) rmax_ = std::max(rmax_, (x - options_.center_m).norm());
    FitReport& r = report_;
    r = FitReport{};
    r.method = options_.method;
    r.frequency_hz = frequency_hz;
    r.wavenumber = model_.wavenumber;
    r.measurements = static_cast<int>(points_m.size());
    r.unknowns = static_cast<int>(model_.coefficients.size());
    r.order = model_.order;
    r.validity_radius_m = validity_radius(model_);
    region_radius_ = std::max(region_radius_, r.validity_radius_m);
    const TikhonovResult& s = model_.solve;
    r.regularisation.criterion = to_string(options_.regularisation);
    r.regularisation.lambda = s.lambda;
    r.regularisation.gcv = s.gcv;
    r.regularisation.effective_dof = s.dof;
    r.regularisation.residual_rel = s.residual_rel;
    r.regularisation.condition = s.condition;
    r.regularisation.at_upper_border = s.at_upper_border;
    r.reliable = model_.reliable;
    r.reliability_issues = model_.reliability_issues;
    return r;
  }

  std::vector<cd> predict(const std::vector<Vec3>& targets_m) const override {
    return acoustics::predict(model_, targets_m);
  }
  const FitReport& report() const override { return report_; }

  std::vector<char> valid_targets(const std::vector<Vec3>& targets_m) const override {
    std::vector<char> v(targets_m.size(), 1);
    for (size_t t : invalid_targets(model_, targets_m)) v[t] = 0;
    return v;
  }

  nlohmann::json fit_json(const std::vector<Vec3>& targets_m) const override {
    nlohmann::json e;
    const TikhonovResult& s = model_.solve;
    e["frequency_hz"] = report_.frequency_hz;
    e["measurements"] = report_.measurements;
    e["unknowns"] = model_.coefficients.size();
    add_order(e);
    e["lambda"] = s.lambda;
    e["gcv"] = std::isfinite(s.gcv) ? nlohmann::json(s.gcv) : nlohmann::json(nullptr);
    e["effective_dof"] = s.dof;
    e["residual_relative"] = s.residual_rel;
    e["condition_number"] = s.condition;
    e["ka_max"] = model_.wavenumber * rmax_;
    e["source_radius_m"] = model_.source_radius_m;
    e["source_radius_rule"] = model_.source_radius_estimated
                                  ? (options_.method == ReconstructionMethod::Expansion && options_.order >= 0
                                         ? "(order - 3) / k from the given order"
                                         : "estimated: smallest order ceil(k r) + 3 within 5 % of the least-squares "
                                           "GCV minimum, r = (order - 3) / k")
                                  : "given (source_radius_m)";
    if (!model_.order_candidates.empty()) {
      e["order_candidates"] = model_.order_candidates;
      e["order_gcv"] = model_.order_gcv;
    }
    add_sources(e);
    e["validity_radius_m"] = report_.validity_radius_m;
    e["invalid_targets"] = invalid_targets(model_, targets_m).size();
    e["lambda_at_search_border"] = s.at_upper_border;
    e["reliable"] = model_.reliable;
    e["reliability_issues"] = model_.reliability_issues;
    return e;
  }

  nlohmann::json setup_json() const override {
    nlohmann::json j;
    j["regularisation"] = to_string(options_.regularisation);
    j["lambda_definition"] = "Tikhonov on unit-norm columns, lambda relative to the largest singular value";
    j["center_m"] = {options_.center_m.x(), options_.center_m.y(), options_.center_m.z()};
    j["center_rule"] = center_rule_;
    add_setup(j);
    j["order_option"] = options_.order;
    j["source_radius_option_m"] = options_.source_radius_m;
    return j;
  }

  std::string validity_region() const override {
    return fmt::format(
        "{} only outside {}, radius {:.4f} m about ({:.4f}, {:.4f}, {:.4f}); give source_radius_m if "
        "the region is known",
        valid_words(), region_words(), region_radius_, options_.center_m.x(), options_.center_m.y(),
        options_.center_m.z());
  }

 protected:
  virtual void add_order(nlohmann::json&) const {}
  virtual void add_sources(nlohmann::json&) const {}
  virtual void add_setup(nlohmann::json&) const {}
  virtual const char* valid_words() const = 0;
  virtual const char* region_words() const = 0;

  ReconstructionOptions options_;
  FieldModel model_;

 private:
  bool estimate_ = false;
  std::string center_rule_ = "given";
  FitReport report_;
  double rmax_ = 0;
  double region_radius_ = 0;
};

class ExpansionReconstructor final : public ModelReconstructor {
 public:
  using ModelReconstructor::ModelReconstructor;
  void check_targets(const std::vector<Vec3>& targets_m, const std::string& file) const override {
    for (const auto& t : targets_m)
      if ((t - options_.center_m).norm() < 1e-9)
        throw InputError(file, 0, "x,y,z",
                         "a target lies at the expansion centre (the outgoing expansion is singular there)");
  }

 protected:
  void add_order(nlohmann::json& e) const override { e["order"] = model_.order; }
  const char* valid_words() const override { return "the expansion is valid"; }
  const char* region_words() const override { return "the source sphere"; }
};

class EquivalentSourceReconstructor final : public ModelReconstructor {
 public:
  using ModelReconstructor::ModelReconstructor;

 protected:
  void add_sources(nlohmann::json& e) const override {
    double rs_min = std::numeric_limits<double>::infinity(), rs_max = 0;
    for (const auto& y : model_.sources_m) {
      rs_min = std::min(rs_min, (y - options_.center_m).norm());
      rs_max = std::max(rs_max, (y - options_.center_m).norm());
    }
    e["source_shell_radii_m"] = {rs_min, rs_max};
  }
  void add_setup(nlohmann::json& j) const override {
    j["retraction"] = options_.retraction > 0 ? nlohmann::json(options_.retraction)
                                              : nlohmann::json("auto: two shells at N/k and 0.8 N/k");
  }
  const char* valid_words() const override { return "equivalent sources represent the field"; }
  const char* region_words() const override { return "their surface"; }
};

}  // namespace

std::unique_ptr<FieldReconstructor> make_expansion_reconstructor(const FieldReconstructorOptions& options) {
  return std::make_unique<ExpansionReconstructor>(options);
}

std::unique_ptr<FieldReconstructor> make_equivalent_source_reconstructor(const FieldReconstructorOptions& options) {
  return std::make_unique<EquivalentSourceReconstructor>(options);
}

}  // namespace detail

std::unique_ptr<FieldReconstructor> make_field_reconstructor(const FieldReconstructorOptions& options) {
  switch (options.reconstruction.method) {
    case ReconstructionMethod::Expansion:
      return detail::make_expansion_reconstructor(options);
    case ReconstructionMethod::EquivalentSources:
      return detail::make_equivalent_source_reconstructor(options);
    case ReconstructionMethod::BemCombined:
    case ReconstructionMethod::BemSingle:
      return detail::make_bem_reconstructor(options);
  }
  MB_DEMAND(false, "make_field_reconstructor(): unknown method");
  return nullptr;
}

}  // namespace metrobot::acoustics
