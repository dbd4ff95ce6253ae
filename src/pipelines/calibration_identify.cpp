#include "metrobot/pipelines/calibration_identify.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace metrobot::pipelines {

using nlohmann::json;

json identifiability_json(const calib::Identifiability& i) {
  return {{"O1", i.O1},
          {"O2", i.O2},
          {"O3", i.O3},
          {"O4", i.O4},
          {"O5", i.O5},
          {"condition", i.condition},
          {"configurations", i.configurations}};
}

json verification_json(const calib::Verification& v) {
  json per = json::array();
  for (const auto& s : v.per_marker)
    per.push_back({{"mean_mm", s.mean_mm}, {"rms_mm", s.rms_mm}, {"max_mm", s.max_mm}, {"count", s.count}});
  return {{"mean_mm", v.overall.mean_mm},
          {"rms_mm", v.overall.rms_mm},
          {"max_mm", v.overall.max_mm},
          {"count", v.overall.count},
          {"per_marker", per}};
}

namespace {
/// An inadequate model: the first-order uncertainty assumes the residual is
/// the stated noise; it is ratio times larger (covariance ratio^2), and the
/// part of it the noise does not explain is model error that new
/// configurations will show too.
void scale_for_inadequacy(IdentifySummary& s) {
  const double r2 = s.adequacy.ratio * s.adequacy.ratio;
  calib::scale_uncertainty(s.result, r2);
  const double u = s.predicted_rms_unscaled_mm, f = std::sqrt(3.0) * s.adequacy.sigma_mm;
  if (s.has_validation) s.predicted_rms_mm = std::sqrt(r2 * u * u + (r2 - 1.0) * f * f);
}

/// The residual against the stated noise, whether compliance explains it,
/// and the covariance that noise implies (the identification's own uses the
/// fitted residual sigma).
void test_model(IdentifySummary& s, const IdentifyInputs& in) {
  s.adequacy = calib::assess_adequacy(s.result, in.noise_m, in.adequacy);
  s.compliance_check = calib::check_compliance(s.model, s.result, in.data, in.masses, s.adequacy);
  s.compliance_note = !s.adequacy.tested  ? "not tested: no tracker noise stated"
                      : in.masses.empty() ? "not tested: " + in.masses_note
                                          : "";
  if (s.adequacy.tested && s.result.sigma_m > 0)
    calib::scale_uncertainty(s.result, (in.noise_m / s.result.sigma_m) * (in.noise_m / s.result.sigma_m));
}
}  // namespace

IdentifySummary identify_calibration(const KinematicChain& chain, const std::vector<Vec3>& markers,
                                     const IdentifyInputs& in) {
  IdentifySummary s;
  s.joints = chain.active_joint_names();
  s.model = calib::CalibrationModel::build(chain, markers, calib::MeasurementKind::Points, in.model);
  s.result = calib::identify(s.model, in.data, in.identify);
  test_model(s, in);
  s.identify = in.identify;
  s.parallel_tolerance = in.model.parallel_tolerance;
  s.n_configurations = static_cast<int>(in.data.size());
  s.n_validation = static_cast<int>(in.validation.size());
  s.max_independent_equations = calib::max_independent_equations(s.model, in.data);
  const calib::CalibrationModel& model = s.model;
  const calib::IdentificationResult& res = s.result;
  const Iso3 T_fit = res.T_tracker_base_fit;
  if (!in.validation.empty()) {
    s.has_validation = true;
    s.before = calib::verify(model, T_fit, model.nominal_values(), in.validation);
    s.after = calib::verify(model, T_fit, res.values, in.validation);
    std::vector<Eigen::VectorXd> qs;
    for (const auto& o : in.validation) qs.push_back(o.q);
    s.predicted_rms_unscaled_mm = 1e3 * calib::predicted_rms_error(model, res, qs);
    s.predicted_rms_mm = s.predicted_rms_unscaled_mm;
    if (!in.validation_truth.empty()) {
      s.has_truth = true;
      s.truth_before = calib::verify(model, T_fit, model.nominal_values(), in.validation_truth);
      s.truth_after = calib::verify(model, T_fit, res.values, in.validation_truth);
    }
  }
  // Errors against tracker measurements cannot go below the tracker's own
  // noise: state that floor (from the stated noise, else the fitted residual).
  s.noise_m = in.noise_m;
  s.noise_sigma_mm = 1e3 * (in.noise_m > 0 ? in.noise_m : res.sigma_m);
  s.noise_source = in.noise_m > 0 ? in.noise_source : "fitted residual sigma";
  if (s.adequacy.tested && !s.adequacy.adequate) scale_for_inadequacy(s);
  calib::ReliabilityOptions ro;
  ro.noise_m = in.noise_m;
  ro.adequacy = s.adequacy;
  s.max_condition = ro.max_condition;
  s.reliability = calib::assess_reliability(model, res, s.has_validation ? &s.before : nullptr,
                                            s.has_validation ? &s.after : nullptr, 1e-3 * s.predicted_rms_mm, ro);
  const std::string why = compliance_sentence(s.compliance_check, s.compliance_note);
  for (auto& issue : s.reliability.issues)  // the inadequacy issue says whether compliance would explain it
    if (issue.rfind("the model does not explain the data", 0) == 0 && !why.empty()) issue += ". " + why;
  return s;
}

calib::ErrorStats IdentifySummary::noise_floor() const { return calib::noise_floor(1e-3 * noise_sigma_mm); }

double IdentifySummary::model_error_rms_mm() const {
  // after^2 ~ model error^2 + noise^2 (independent): the calibrated model's
  // own error, as far as tracker data can tell it.
  const calib::ErrorStats nf = noise_floor();
  return std::sqrt(std::max(0.0, after.overall.rms_mm * after.overall.rms_mm - nf.rms_mm * nf.rms_mm));
}

namespace {

json parameters_json(const calib::CalibrationModel& model, const calib::IdentificationResult& res) {
  std::vector<bool> held(model.n_candidates(), false);
  for (const auto& h : res.unidentifiable) held[h.index] = true;
  json out = json::array();
  for (int i : model.free_indices()) {
    const auto& p = model.parameters()[i];
    out.push_back({{"name", p.name},
                   {"value", res.values[i]},
                   {"nominal", p.nominal},
                   {"std", res.stddev[i]},
                   {"unit", p.unit},
                   {"status", held[i] ? "held" : "estimated"}});
  }
  return out;
}

json validation_json(const IdentifySummary& s) {
  json v = {{"before", verification_json(s.before)},
            {"after", verification_json(s.after)},
            {"predicted_rms_mm", s.predicted_rms_mm},
            {"predicted_rms_unscaled_mm", s.predicted_rms_unscaled_mm},
            {"n_configurations", s.n_validation},
            {"note",
             "before/after are against the validation measurements and include their tracker "
             "noise (noise_floor); truth_* (simulation only) do not"}};
  const calib::ErrorStats nf = s.noise_floor();
  v["noise_floor"] = {
      {"sigma_mm", s.noise_sigma_mm}, {"source", s.noise_source}, {"mean_mm", nf.mean_mm}, {"rms_mm", nf.rms_mm}};
  v["model_error_rms_mm"] = s.model_error_rms_mm();
  if (s.has_truth) {
    v["truth_before"] = verification_json(s.truth_before);
    v["truth_after"] = verification_json(s.truth_after);
  }
  return v;
}

}  // namespace

json adequacy_json(const calib::Adequacy& a) {
  if (!a.tested) return {{"adequate", nullptr}, {"note", "not tested: no tracker noise stated (--tracker-noise 0)"}};
  return {{"residual_rms_mm", a.residual_rms_mm},
          {"expected_rms_mm", a.expected_rms_mm},
          {"ratio", a.ratio},
          {"adequate", a.adequate},
          {"noise_overstated", a.noise_overstated},
          {"sigma_mm", a.sigma_mm},
          {"chi2", a.chi2},
          {"dof", a.dof},
          {"p_value", a.p_value},
          {"alpha", a.options.alpha},
          {"min_ratio", a.options.min_ratio},
          {"uncertainty_scaled", !a.adequate},
          {"note",
           "per-coordinate calibration residual vs the stated noise (chi-square on dof = residuals - parameters); "
           "inadequate when p < alpha and ratio > min_ratio: the covariance is then scaled by ratio^2"}};
}

json compliance_check_json(const calib::ComplianceCheck& c, const std::string& note) {
  if (!c.tested) return {{"tested", false}, {"note", note}};
  json k = json::array(), sd = json::array(), held = json::array();
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json("inf"); };
  for (int i = 0; i < static_cast<int>(c.joints.size()); ++i) {
    k.push_back(num(c.stiffness(i)));
    sd.push_back(num(c.stiffness_std(i)));
    if (!c.identified[i]) held.push_back({{"joint", c.joints[i]}, {"reason", c.held_reason[i]}});
  }
  return {{"tested", true},
          {"joints", c.joints},
          {"stiffness_Nm_per_rad", k},
          {"std", sd},
          {"identified", c.identified},
          {"held", held},
          {"chi2_drop", c.chi2_drop},
          {"p_value", c.p_value},
          {"excess_explained", c.excess_explained},
          {"residual_rms_after_mm", c.residual_rms_after_mm},
          {"explains", c.explains()},
          {"note",
           "rigid residual regressed on the deflections gravity / stiffness would cause (URDF inertials, tool "
           "mass_kg/com), one Gauss-Newton step from the rigid fit; a diagnostic, not the elastic model"}};
}

std::string compliance_sentence(const calib::ComplianceCheck& c, const std::string& note) {
  if (!c.tested) return note.empty() ? "" : "Joint compliance " + note + ".";
  std::string k;
  for (int i = 0; i < static_cast<int>(c.joints.size()); ++i)
    if (c.identified[i]) k += fmt::format("{}{} {:.3g}", k.empty() ? "" : ", ", c.joints[i], c.stiffness(i));
  if (c.explains())
    return fmt::format(
        "Joint compliance explains {:.0f} % of the residual's excess over the noise (chi-square drop {:.4g} on {} "
        "joints, p {}; residual {:.4f} mm with it; implied stiffness N m/rad: {}): identify the elastic model "
        "(calibrate identify --compliance is not implemented yet).",
        100 * c.excess_explained, c.chi2_drop, c.n_identified, calib::format_p_value(c.p_value),
        c.residual_rms_after_mm, k);
  return fmt::format(
      "Joint compliance (with the URDF's masses and the tool's mass_kg) explains {:.0f} % of the residual's excess "
      "over the noise (chi-square drop {:.4g} on {} joints, p {}): not the cause, or not alone.",
      100 * c.excess_explained, c.chi2_drop, c.n_identified, calib::format_p_value(c.p_value));
}

json IdentifySummary::to_json() const {
  const calib::IdentificationResult& res = result;
  json j;
  j["metrobot"] = metrobot;
  j["robot"] = robot_path;
  j["robot_name"] = robot_name;
  j["tool_link"] = tool_link;
  j["joints"] = joints;
  j["seed"] = seed;
  j["reliable"] = reliability.reliable;
  j["reliability_issues"] = reliability.issues;
  j["adequacy"] = adequacy_json(adequacy);
  j["compliance_check"] = compliance_check_json(compliance_check, compliance_note);
  j["base_in_tracker"] = to_rows(res.T_tracker_base(model));
  j["base_in_tracker_note"] = "maps calibrated-base-frame coordinates to tracker coordinates";
  j["markers"] = json::array();
  for (const auto& mk : model.markers(res.values)) j["markers"].push_back({mk.x(), mk.y(), mk.z()});
  j["n_parameters"] = model.n_free();
  j["n_estimated"] = res.estimated.size();
  j["parameters"] = parameters_json(model, res);
  j["unidentifiable"] = json::array();
  for (const auto& h : res.unidentifiable)
    j["unidentifiable"].push_back({{"name", model.parameters()[h.index].name}, {"reason", h.reason}});
  j["dropped_by_rules"] = json::array();
  for (const auto& p : model.parameters())
    if (!p.free) j["dropped_by_rules"].push_back({{"name", p.name}, {"reason", p.reason}});
  j["identification"] = {{"iterations", res.iterations},
                         {"converged", res.converged},
                         {"termination", res.termination},
                         {"time_s", res.time_s},
                         {"sigma_mm", 1e3 * res.sigma_m},
                         {"n_observations", res.n_observations},
                         {"n_configurations", n_configurations},
                         {"calibration_rms_before_mm", res.initial_rms_mm},
                         {"calibration_rms_after_mm", res.final_rms_mm},
                         {"condition", std::isfinite(res.condition) ? json(res.condition) : json("inf")},
                         {"max_condition", max_condition},
                         {"min_configurations", calib::min_configurations(model)},
                         {"max_independent_equations", max_independent_equations}};
  if (has_validation) j["validation"] = validation_json(*this);
  j["options"] = {{"robot", files.robot},
                  {"tool_link", tool_link},
                  {"markers", files.markers},
                  {"measurements", files.measurements},
                  {"validation", files.validation},
                  {"validation_truth", files.validation_truth},
                  {"robust_loss", to_string(identify.robust_loss)},
                  {"robust_scale_m", identify.robust_scale_m},
                  {"noise_m", noise_m},
                  {"max_iterations", identify.max_iterations},
                  {"rank_tolerance", identify.rank_tolerance},
                  {"parallel_tolerance", parallel_tolerance},
                  {"seed", seed}};
  return j;
}

std::string adequacy_line(const calib::Adequacy& a) {
  if (!a.tested) return "  model adequacy: not tested (no tracker noise stated)\n";
  std::string o = fmt::format(
      "  model adequacy: residual {:.4f} mm RMS per coordinate vs {:.4f} mm expected from the noise (ratio {:.2f}, "
      "chi-square p {}): {}\n",
      a.residual_rms_mm, a.expected_rms_mm, a.ratio, calib::format_p_value(a.p_value),
      a.adequate ? "adequate" : "NOT ADEQUATE");
  if (!a.adequate)
    o += fmt::format(
        "  the rigid model does not explain these data; uncertainties are scaled by {:.2f}; a model extension may "
        "help (joint compliance: gravity bends the joints in proportion to the load)\n",
        a.ratio);
  return o;
}

std::string IdentifySummary::brief_report() const {
  const calib::IdentificationResult& r = result;
  std::string o = fmt::format(
      "identified {} of {} parameters from {} configurations in {:.3f} s ({} LM iterations, {})\n", r.estimated.size(),
      model.n_free(), n_configurations, r.time_s, r.iterations, r.converged ? "converged" : "NOT converged");
  for (const auto& u : r.unidentifiable)
    o += fmt::format("  held at nominal: {} ({})\n", model.parameters()[u.index].name, u.reason);
  o += fmt::format("  condition number of the scaled identification Jacobian: {:.3g}\n", r.condition);
  o += adequacy_line(adequacy);
  if (adequacy.tested && !adequacy.adequate) o += "  " + compliance_sentence(compliance_check, compliance_note) + "\n";
  if (!has_validation) return o;
  o += fmt::format("validation ({} configurations), marker error mean / RMS / max:\n", n_validation);
  auto line = [&o](const char* name, const calib::ErrorStats& e) {
    o += fmt::format("  {:<36} {:8.4f} / {:8.4f} / {:8.4f} mm\n", name, e.mean_mm, e.rms_mm, e.max_mm);
  };
  line("before (nominal), vs measurements", before.overall);
  line("after (calibrated), vs measurements", after.overall);
  const calib::ErrorStats nf = noise_floor();
  o += fmt::format("  {:<36} {:8.4f} / {:8.4f} mm   (sigma {:.4f} mm per axis, {})\n", "tracker noise alone (floor)",
                   nf.mean_mm, nf.rms_mm, noise_sigma_mm, noise_source);
  o += fmt::format(
      "  'vs measurements' includes the tracker noise; the calibrated model's own error is about {:.4f} mm "
      "RMS (after with the floor removed)\n",
      model_error_rms_mm());
  if (has_truth) {
    line("before, vs noise-free truth", truth_before.overall);
    line("after, vs noise-free truth", truth_after.overall);
  }
  if (adequacy.tested && !adequacy.adequate)
    o += fmt::format(
        "  predicted RMS error: {:.4f} mm (noise excluded), scaled for the inadequate model; {:.4f} mm from the "
        "covariance alone\n",
        predicted_rms_mm, predicted_rms_unscaled_mm);
  else
    o += fmt::format("  predicted RMS error from the covariance: {:.4f} mm (noise excluded)\n", predicted_rms_mm);
  return o;
}

}  // namespace metrobot::pipelines
