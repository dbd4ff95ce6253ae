#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/acoustics/measurement_io.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/calibration/integration.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/calibration_report.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/report/html.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

json index_json(const calib::Identifiability& i) {
  return {{"O1", i.O1}, {"O2", i.O2}, {"O3", i.O3}, {"O4", i.O4}, {"O5", i.O5}, {"condition", i.condition},
          {"configurations", i.configurations}};
}

json stats_json(const calib::Verification& v) {
  json per = json::array();
  for (const auto& s : v.per_marker)
    per.push_back({{"mean_mm", s.mean_mm}, {"rms_mm", s.rms_mm}, {"max_mm", s.max_mm}, {"count", s.count}});
  return {{"mean_mm", v.overall.mean_mm}, {"rms_mm", v.overall.rms_mm}, {"max_mm", v.overall.max_mm},
          {"count", v.overall.count},     {"per_marker", per}};
}

// The library validators name their option fields; a user of these commands
// typed flags, so errors are re-issued under the flag's name.
template <class F>
void with_flag_names(F&& f, std::initializer_list<std::pair<const char*, const char*>> names) {
  try {
    f();
  } catch (const InputError& e) {
    for (const auto& [field, flag] : names)
      if (e.field() == field) throw InputError(e.file(), e.line(), flag, e.message(), e.value());
    throw;
  }
}

void require_markers(const RobotInputs& in) {
  if (in.markers.empty()) throw InputError("", 0, "--markers", "a markers YAML file is required");
}

}  // namespace

json run_select(const SelectJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  RobotInputs in = load_robot(job.robot, job.tool_link, job.markers);
  require_markers(in);
  if (job.candidates < 1) throw InputError("", 0, "--candidates", "must be at least 1", std::to_string(job.candidates));
  if (job.select < 1 || job.select > job.candidates)
    throw InputError("", 0, "--select", fmt::format("must be between 1 and --candidates ({})", job.candidates),
                     std::to_string(job.select));
  job.sampling.validate();
  job.selection.validate();
  Rng rng(job.seed);
  auto model = calib::CalibrationModel::build(in.chain, in.markers, calib::MeasurementKind::Points);
  // Refuse before sampling: fewer configurations than the parameters need
  // cannot identify them, whichever are chosen.
  const int kmin = calib::min_configurations(model);
  if (job.select < kmin)
    throw InputError("", 0, "--select",
                     fmt::format("{} configurations cannot identify the {} parameters of {} with {} markers: each "
                                 "configuration gives at most 6 independent equations (the pose of the marker body), "
                                 "so at least {} are needed, several times more for a useful calibration (98 in the "
                                 "main job)",
                                 job.select, model.n_free(), in.robot.name(), in.markers.size(), kmin),
                     std::to_string(job.select));
  auto pool = calib::sample_configurations(in.robot, in.chain, in.markers, job.candidates, job.sampling, rng);
  spdlog::info("{}", pool.summary());
  auto sel = calib::select_configurations(model, pool.configurations, job.select, job.selection);
  if (!std::isfinite(sel.index.condition))
    throw InputError("", 0, "--select",
                     fmt::format("the best {} of the {} candidates leave some parameter unidentified (condition "
                                 "inf): give more configurations (at least {}) or a more varied pool (--candidates, "
                                 "--sampler random)",
                                 job.select, job.candidates, kmin),
                     std::to_string(job.select));
  // Reference: a random subset of the same size.
  std::vector<int> idx(pool.configurations.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(job.select);
  auto js = calib::candidate_jacobians(model, pool.configurations);
  auto scale = calib::column_scale(js);
  auto rnd = calib::identifiability(js, idx, scale);
  // The same condition number that identify judges: columns scaled over the
  // selected set itself (the indices above scale over the pool).
  std::vector<Eigen::MatrixXd> js_sel;
  for (int i : sel.selected) js_sel.push_back(js[i]);
  std::vector<int> all_sel(js_sel.size());
  for (size_t i = 0; i < all_sel.size(); ++i) all_sel[i] = static_cast<int>(i);
  const double cond_own = calib::identifiability(js_sel, all_sel, calib::column_scale(js_sel)).condition;
  const double max_cond = calib::ReliabilityOptions{}.max_condition;
  json issues = json::array();
  if (!(cond_own <= max_cond))
    issues.push_back(fmt::format(
        "the selected configurations are ill-conditioned (condition number {:.3g} of the column-scaled "
        "identification Jacobian, limit {:.0e}): calibrate identify would mark the result unreliable; use more "
        "configurations or a more varied pool (--sampler random)",
        cond_own, max_cond));
  std::vector<Eigen::VectorXd> chosen;
  for (int i : sel.selected) chosen.push_back(pool.configurations[i]);
  const std::string comment = fmt::format(
      "{}: {} of {} {} candidates selected by O1 for {} (tool link {}), seed {}\nO1 {:.6g} (random subset {:.6g}), "
      "condition {:.4g} (random {:.4g})",
      version_string(), job.select, job.candidates, job.sampling.sampler, in.robot.name(), in.tool_link, job.seed,
      sel.index.O1, rnd.O1, sel.index.condition, rnd.condition);
  json summary = {{"metrobot", version_string()},
                  {"comment", comment},
                  {"seed", job.seed},
          {"candidates", job.candidates},
          {"selected", job.select},
          {"sampler", job.sampling.sampler},
          {"n_parameters", model.n_free()},
          {"sampling", pool.summary()},
          {"swaps", sel.swaps},
          {"selected_index", index_json(sel.index)},
          {"random_subset_index", index_json(rnd)},
          {"pool_index", index_json(sel.pool_index)},
          {"condition_own_scaling", cond_own},
          {"min_configurations", kmin},
          {"sampling_options",
           {{"table_height_m", job.sampling.table_height_m},
            {"clearance_m", job.sampling.clearance_m},
            {"scan_center_m", {job.sampling.scan_center_m.x(), job.sampling.scan_center_m.y(), job.sampling.scan_center_m.z()}},
            {"scan_radius_m", job.sampling.scan_radius_m}}},
          {"reliable", issues.empty()},
          {"reliability_issues", issues}};
  write_file_atomic(job.output, calib::format_configurations(chosen));
  write_file_atomic(acoustics::sidecar_path(job.output), summary.dump(2) + "\n");  // OUTPUT.json beside OUTPUT.csv
  return summary;
}

json run_simulate(const SimulateJob& job) {
  RobotInputs in = load_robot(job.robot, job.tool_link, job.markers);
  require_markers(in);
  OutputSet out(job.output);
  if ((job.configs > 0) == !job.configs_file.empty())
    throw InputError("", 0, "--configs", "give exactly one of --configs N or --configs-file CSV");
  if (job.validation_configs < 0) throw InputError("", 0, "--validation-configs", "must be >= 0");
  with_flag_names([&] { job.simulation.validate(); },
                  {{"tracker_noise_m", "--noise-mm"},
                   {"occlusion_probability", "--occlusion"},
                   {"outlier_probability", "--outliers"}});
  job.sampling.validate();
  Rng rng(job.seed);
  std::vector<Eigen::VectorXd> qcal;
  if (!job.configs_file.empty())
    qcal = calib::read_configurations(job.configs_file, in.chain);
  else
    qcal = calib::sample_configurations(in.robot, in.chain, in.markers, job.configs, job.sampling, rng, "--configs")
               .configurations;
  std::vector<Eigen::VectorXd> qval;
  if (job.validation_configs > 0)
    qval = calib::sample_configurations(in.robot, in.chain, in.markers, job.validation_configs, job.sampling, rng,
                                        "--validation-configs")
               .configurations;
  calib::TrueRobot truth = calib::make_true_robot(in.chain, in.markers, job.simulation, rng);
  std::vector<calib::Observation> cal_truth, val_truth;
  auto cal = calib::simulate_measurements(truth, qcal, job.simulation, rng, &cal_truth);
  auto val = calib::simulate_measurements(truth, qval, job.simulation, rng, &val_truth);
  const int M = static_cast<int>(in.markers.size());
  const std::string c = fmt::format("{}: simulated tracker measurements of {} (tool link {}), seed {}, noise {} mm/axis",
                                    version_string(), in.robot.name(), in.tool_link, job.seed,
                                    1e3 * job.simulation.tracker_noise_m);
  out.add("calibration.csv", calib::format_measurements(cal, in.chain.dof(), M));
  out.add("validation.csv", calib::format_measurements(val, in.chain.dof(), M));
  out.add("calibration_truth.csv", calib::format_measurements(cal_truth, in.chain.dof(), M));
  out.add("validation_truth.csv", calib::format_measurements(val_truth, in.chain.dof(), M));
  json t = json::parse(calib::true_robot_json(truth, in.chain, job.seed, job.simulation));
  t["metrobot"] = version_string();
  t["comment"] = c;
  out.add("truth.json", t.dump(2) + "\n");
  // The true robot as a URDF (every joint origin, offsets folded in): what a
  // simulated scan or acoustic campaign moves while the software believes another model.
  out.add("true.urdf", calib::urdf_with_chain_origins(in.robot, truth.chain, c + ": the simulated TRUE robot", true));
  out.commit();
  return {{"seed", job.seed}, {"calibration_configs", qcal.size()}, {"validation_configs", qval.size()},
          {"output", job.output}};
}

json run_identify(const IdentifyJob& job, std::string* html_section) {
  // Read and check every input before computing or writing anything.
  RobotInputs in = load_robot(job.robot, job.tool_link, job.markers);
  require_markers(in);
  OutputSet out(job.output);
  if (job.measurements.empty()) throw InputError("", 0, "--measurements", "a measurement CSV is required");
  with_flag_names([&] { job.identify.validate(); },
                  {{"robust_loss", "--robust-loss"}, {"robust_scale_m", "--robust-scale-mm"}});
  if (!(job.noise_m >= 0 && job.noise_m <= 0.01))
    throw InputError("", 0, "--noise-mm", "must be in [0, 10] mm per axis", fmt::format("{:g}", 1e3 * job.noise_m));
  const int M = static_cast<int>(in.markers.size());
  auto data = calib::read_measurements(job.measurements, in.chain, M);
  std::vector<calib::Observation> val, val_truth;
  if (!job.validation.empty()) val = calib::read_measurements(job.validation, in.chain, M);
  if (!job.validation_truth.empty()) {
    if (job.validation.empty()) throw InputError("", 0, "--validation-truth", "needs --validation");
    val_truth = calib::read_measurements(job.validation_truth, in.chain, M);
    if (val_truth.size() != val.size())
      throw InputError(job.validation_truth, 0, "rows", "must have as many rows as the validation file");
  }
  calib::ModelOptions mo = job.model;
  mo.check_seed = static_cast<unsigned>(job.seed);
  auto model = calib::CalibrationModel::build(in.chain, in.markers, calib::MeasurementKind::Points, mo);
  auto res = calib::identify(model, data, job.identify);
  spdlog::info("identified {} parameters in {:.3f} s", res.estimated.size(), res.time_s);

  CalibrationSummary s;
  s.robot_name = in.robot.name();
  s.tool_link = in.tool_link;
  s.model = &model;
  s.result = &res;
  s.n_configurations = static_cast<int>(data.size());
  s.seed = job.seed;
  const Iso3 T_fit = res.T_tracker_base_fit;
  if (!val.empty()) {
    s.has_validation = true;
    s.before = calib::verify(model, T_fit, model.nominal_values(), val);
    s.after = calib::verify(model, T_fit, res.values, val);
    std::vector<Eigen::VectorXd> qs;
    for (auto& o : val) qs.push_back(o.q);
    s.predicted_rms_mm = 1e3 * calib::predicted_rms_error(model, res, qs);
    if (!val_truth.empty()) {
      s.has_truth = true;
      s.truth_before = calib::verify(model, T_fit, model.nominal_values(), val_truth);
      s.truth_after = calib::verify(model, T_fit, res.values, val_truth);
    }
  }
  // Errors against tracker measurements cannot go below the tracker's own
  // noise: state that floor (from the stated noise, else the fitted residual).
  s.noise_sigma_mm = 1e3 * (job.noise_m > 0 ? job.noise_m : res.sigma_m);
  s.noise_source = job.noise_m > 0 ? "--noise-mm" : "fitted residual sigma";
  calib::ReliabilityOptions ro;
  ro.noise_m = job.noise_m;
  const calib::Reliability rel = calib::assess_reliability(model, res, s.has_validation ? &s.before : nullptr,
                                                           s.has_validation ? &s.after : nullptr,
                                                           1e-3 * s.predicted_rms_mm, ro);
  s.reliable = rel.reliable;
  s.reliability_issues = rel.issues;
  for (const auto& i : rel.issues) spdlog::warn("calibration NOT reliable: {}", i);

  json j;
  j["metrobot"] = version_string();
  j["robot"] = fs::absolute(in.robot_path).string();
  j["robot_name"] = in.robot.name();
  j["tool_link"] = in.tool_link;
  j["joints"] = in.chain.active_joint_names();
  j["seed"] = job.seed;
  j["reliable"] = rel.reliable;
  j["reliability_issues"] = rel.issues;
  j["base_in_tracker"] = to_rows(res.T_tracker_base(model));
  j["base_in_tracker_note"] = "maps calibrated-base-frame coordinates to tracker coordinates";
  j["markers"] = json::array();
  for (const auto& mk : model.markers(res.values)) j["markers"].push_back({mk.x(), mk.y(), mk.z()});
  j["n_parameters"] = model.n_free();
  j["n_estimated"] = res.estimated.size();
  std::vector<bool> held(model.n_candidates(), false);
  for (const auto& h : res.unidentifiable) held[h.index] = true;
  j["parameters"] = json::array();
  for (int i : model.free_indices()) {
    const auto& p = model.parameters()[i];
    j["parameters"].push_back({{"name", p.name}, {"value", res.values[i]}, {"nominal", p.nominal},
                               {"std", res.stddev[i]}, {"unit", p.unit}, {"status", held[i] ? "held" : "estimated"}});
  }
  j["unidentifiable"] = json::array();
  for (const auto& h : res.unidentifiable)
    j["unidentifiable"].push_back({{"name", model.parameters()[h.index].name}, {"reason", h.reason}});
  j["dropped_by_rules"] = json::array();
  for (const auto& p : model.parameters())
    if (!p.free) j["dropped_by_rules"].push_back({{"name", p.name}, {"reason", p.reason}});
  j["identification"] = {{"iterations", res.iterations},       {"converged", res.converged},
                         {"termination", res.termination},     {"time_s", res.time_s},
                         {"sigma_mm", 1e3 * res.sigma_m},      {"n_observations", res.n_observations},
                         {"n_configurations", data.size()},    {"calibration_rms_before_mm", res.initial_rms_mm},
                         {"calibration_rms_after_mm", res.final_rms_mm},
                         {"condition", std::isfinite(res.condition) ? json(res.condition) : json("inf")},
                         {"max_condition", ro.max_condition},
                         {"min_configurations", calib::min_configurations(model)},
                         {"max_independent_equations", calib::max_independent_equations(model, data)}};
  if (s.has_validation) {
    j["validation"] = {{"before", stats_json(s.before)},
                       {"after", stats_json(s.after)},
                       {"predicted_rms_mm", s.predicted_rms_mm},
                       {"n_configurations", val.size()},
                       {"note", "before/after are against the validation measurements and include their tracker "
                                "noise (noise_floor); truth_* (simulation only) do not"}};
    const calib::ErrorStats nf = calib::noise_floor(1e-3 * s.noise_sigma_mm);
    j["validation"]["noise_floor"] = {{"sigma_mm", s.noise_sigma_mm},
                                      {"source", s.noise_source},
                                      {"mean_mm", nf.mean_mm},
                                      {"rms_mm", nf.rms_mm}};
    // after^2 ~ model error^2 + noise^2 (independent): the calibrated model's
    // own error, as far as tracker data can tell it.
    j["validation"]["model_error_rms_mm"] =
        std::sqrt(std::max(0.0, s.after.overall.rms_mm * s.after.overall.rms_mm - nf.rms_mm * nf.rms_mm));
    if (s.has_truth) {
      j["validation"]["truth_before"] = stats_json(s.truth_before);
      j["validation"]["truth_after"] = stats_json(s.truth_after);
    }
  }
  j["options"] = {{"robot", job.robot},
                  {"tool_link", in.tool_link},
                  {"markers", job.markers},
                  {"measurements", job.measurements},
                  {"validation", job.validation},
                  {"validation_truth", job.validation_truth},
                  {"robust_loss", job.identify.robust_loss},
                  {"robust_scale_m", job.identify.robust_scale_m},
                  {"noise_m", job.noise_m},
                  {"max_iterations", job.identify.max_iterations},
                  {"rank_tolerance", job.identify.rank_tolerance},
                  {"parallel_tolerance", mo.parallel_tolerance},
                  {"seed", job.seed}};

  const std::string note = fmt::format("calibrated by {} from {} ({} configurations); joint origins corrected, "
                                       "joint offsets folded in; base_in_tracker in calibration.json",
                                       version_string(), job.measurements, data.size());
  out.add("calibrated.urdf", calib::calibrated_urdf(in.robot, model, res.values, note));
  out.add("calibration.json", j.dump(2) + "\n");
  out.add("report.md", calibration_markdown(s));
  report::HtmlReport html("metrobot: kinematic calibration");
  const std::string section = calibration_html_section(s);
  if (html_section) *html_section = section;
  html.raw(section);
  out.add("report.html", html.str());
  out.commit();
  return j;
}

json run_compensate(const CompensateJob& job) {
  const std::string cal_json_path = (fs::path(job.calibration_dir) / "calibration.json").string();
  json cj;
  try {
    cj = json::parse(read_text_file(cal_json_path));
  } catch (const json::exception& e) {
    throw InputError(cal_json_path, 0, "", std::string("not a calibration.json: ") + e.what());
  }
  if (!cj.contains("tool_link") || !cj.contains("robot"))
    throw InputError(cal_json_path, 0, "tool_link", "missing: not a metrobot calibration");
  const std::string urdf = (fs::path(job.calibration_dir) / "calibrated.urdf").string();
  RobotModel cal_robot = RobotModel::from_urdf_file(urdf);
  KinematicChain cal = cal_robot.chain(cj["tool_link"].get<std::string>());
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const CsvTable t = read_csv(job.targets);
  const bool pose_mode = t.column("x") >= 0;
  std::vector<Iso3> targets;
  std::vector<Eigen::VectorXd> seeds;
  const int n = cal.dof();
  std::vector<int> qc;
  for (int i = 0; i < n; ++i) qc.push_back(t.column(fmt::format("q{}", i + 1)));
  const bool have_q = std::all_of(qc.begin(), qc.end(), [](int c) { return c >= 0; });
  if (t.rows.empty()) throw InputError(job.targets, 2, "rows", "no target rows");
  std::optional<KinematicChain> nominal;
  if (!pose_mode) {
    if (!have_q)
      throw InputError(job.targets, 1, "header", fmt::format("expected x,y,z,qx,qy,qz,qw (pose targets) or q1..q{} "
                                                             "(nominal joint commands)", n));
    nominal = RobotModel::from_urdf_file(cj["robot"].get<std::string>()).chain(cj["tool_link"].get<std::string>());
  }
  std::vector<int> pc;
  if (pose_mode)
    for (const char* c : {"x", "y", "z", "qx", "qy", "qz", "qw"}) pc.push_back(t.require_column(c));
  // Joint values are checked against the calibrated chain's limits (the same
  // as the nominal's: calibration changes origins only).
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    Eigen::VectorXd q(n);
    if (have_q)
      for (int i = 0; i < n; ++i) {
        q[i] = row[qc[i]];
        const std::string field = fmt::format("q{}", i + 1);
        if (!std::isfinite(q[i])) throw InputError(job.targets, t.line_of_row[r], field, "missing or NaN");
        const Joint& jt = cal.joints[cal.active[i]];
        if (q[i] < jt.lower - 0.01 || q[i] > jt.upper + 0.01)
          throw InputError(job.targets, t.line_of_row[r], field,
                           fmt::format("outside the limits [{:.4f}, {:.4f}] of joint '{}' ({}joints are in rad; "
                                       "degrees given?)",
                                       jt.lower, jt.upper, jt.name,
                                       std::abs(q[i]) > 2 * M_PI ? "more than 2 pi: " : ""),
                           fmt::format("{:g}", q[i]));
      }
    if (pose_mode) {
      for (int k = 0; k < 7; ++k)
        if (!std::isfinite(row[pc[k]]))
          throw InputError(job.targets, t.line_of_row[r], t.header[pc[k]], "missing or NaN");
      Eigen::Quaterniond qt(row[pc[6]], row[pc[3]], row[pc[4]], row[pc[5]]);
      if (std::abs(qt.norm() - 1.0) > 1e-3)
        throw InputError(job.targets, t.line_of_row[r], "qx,qy,qz,qw", "quaternion is not unit (Hamilton, scalar last)",
                         fmt::format("norm {}", qt.norm()));
      Iso3 T = Iso3::Identity();
      T.translation() = Vec3(row[pc[0]], row[pc[1]], row[pc[2]]);
      T.linear() = qt.normalized().toRotationMatrix();
      targets.push_back(T);
    } else {
      targets.push_back(forward_kinematics(*nominal, q));
    }
    if (have_q) seeds.push_back(q);
  }
  calib::CompensationOptions co;
  co.max_joint_change_rad = job.max_joint_change_rad;
  co.validate();
  Rng rng(job.seed);
  auto res = calib::compensate(cal, targets, seeds, rng, co);
  std::vector<std::vector<double>> rows;
  json failed = json::array();
  int ok = 0;
  double worst = 0, worst_dq = 0;
  for (size_t i = 0; i < res.size(); ++i) {
    const auto& c = res[i];
    // A refused command is not written: NaN joints cannot be sent by mistake.
    std::vector<double> r(n, NAN);
    if (c.ok) r.assign(c.q.data(), c.q.data() + c.q.size());
    r.push_back(1e3 * c.position_error_m);
    r.push_back(1e3 * c.rotation_error_rad);
    r.push_back(c.max_joint_change_rad);
    r.push_back(c.ok ? 1 : 0);
    rows.push_back(r);
    if (c.ok) {
      ++ok;
      worst = std::max(worst, c.position_error_m);
      if (std::isfinite(c.max_joint_change_rad)) worst_dq = std::max(worst_dq, c.max_joint_change_rad);
    } else {
      failed.push_back({{"row", i + 1}, {"line", t.line_of_row[i]}, {"reason", c.reason}});
    }
  }
  auto header = calib::joint_header(n);
  header.insert(header.end(), {"position_error_mm", "rotation_error_mrad", "max_joint_change_rad", "ok"});
  json summary = {{"metrobot", version_string()},
                  {"calibration", job.calibration_dir},
                  {"targets_file", job.targets},
                  {"mode", pose_mode ? "poses" : "nominal joint commands"},
                  {"note", "ok = 1 when FK(calibrated, q) reaches the target within the joint limits and, for "
                           "seeded targets, on the seed command's IK branch (max |q - seed| <= max_joint_change_rad); "
                           "refused rows have NaN joints and their reason under 'failed'"},
                  {"targets", res.size()},
                  {"reached", ok},
                  {"worst_position_error_mm", 1e3 * worst},
                  {"worst_joint_change_rad", worst_dq},
                  {"max_joint_change_rad", job.max_joint_change_rad},
                  {"failed", failed},
                  {"seed", job.seed}};
  write_file_atomic(job.output, format_csv(header, rows));
  write_file_atomic(acoustics::sidecar_path(job.output), summary.dump(2) + "\n");  // OUTPUT.json beside OUTPUT.csv
  return summary;
}

}  // namespace metrobot::jobs
