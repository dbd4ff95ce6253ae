#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/acoustics/measurement_io.hpp"

#include <cmath>
#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "metrobot/calibration/compliance.hpp"
#include "metrobot/calibration/integration.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/pipelines/calibration_report.hpp"
#include "metrobot/report/html.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace metrobot::jobs {
namespace {

// The calibration library names its fields; the user typed these flags.
const FlagNames kFlags = {{"candidates", "--candidates"},         {"K", "--select"},
                          {"table_height_m", "--table-height"},   {"clearance_m", "--clearance"},
                          {"scan_center_m", "--scan-center"},     {"scan_radius_m", "--scan-radius"},
                          {"measurements", "--measurements"},     {"max_joint_change_rad", "--max-joint-change"},
                          {"tracker_noise_m", "--noise-mm"},      {"occlusion_probability", "--occlusion"},
                          {"outlier_probability", "--outliers"},  {"robust_loss", "--robust-loss"},
                          {"robust_scale_m", "--robust-scale-mm"}};

void require_markers(const RobotInputs& in) {
  if (in.markers.empty()) throw InputError("", 0, "--markers", "a markers YAML file is required");
}

/// The simulated arm's compliance from the flags, the URDF and the markers YAML.
calib::JointCompliance simulated_compliance(const SimulateJob& job, const RobotInputs& in) {
  calib::JointCompliance c;
  if (!job.compliance && job.joint_stiffness_Nm_per_rad.empty()) return c;
  const int n = in.chain.dof();
  c.stiffness =
      job.joint_stiffness_Nm_per_rad.empty()
          ? calib::default_joint_stiffness(n)
          : Eigen::Map<const Eigen::VectorXd>(job.joint_stiffness_Nm_per_rad.data(),
                                              static_cast<Eigen::Index>(job.joint_stiffness_Nm_per_rad.size()));
  calib::check_joint_stiffness(c.stiffness, n, "", 0, "--joint-stiffness");
  c.tool = calib::read_tool_load(job.markers);
  c.masses = calib::chain_masses(in.robot, in.chain, c.tool);
  return c;
}

}  // namespace

pipelines::SelectSummary run_select(const SelectJob& job) {
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  RobotInputs in = load_robot(job.robot, job.tool_link, job.markers);
  require_markers(in);
  if (job.candidates < 1) throw InputError("", 0, "--candidates", "must be at least 1", std::to_string(job.candidates));
  if (job.select < 1 || job.select > job.candidates)
    throw InputError("", 0, "--select", fmt::format("must be between 1 and --candidates ({})", job.candidates),
                     std::to_string(job.select));
  with_flag_names([&] { job.sampling.validate(); }, kFlags);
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
  pipelines::SelectSummary s = with_flag_names(
      [&] {
        return pipelines::select_calibration_configurations(model, in.robot, in.chain, in.markers, job.candidates,
                                                            job.select, job.sampling, job.selection, rng);
      },
      kFlags);
  spdlog::info("{}", s.sampling);
  if (!std::isfinite(s.selected_index.condition))
    throw InputError("", 0, "--select",
                     fmt::format("the best {} of the {} candidates leave some parameter unidentified (condition "
                                 "inf): give more configurations (at least {}) or a more varied pool (--candidates, "
                                 "--sampler random)",
                                 job.select, job.candidates, kmin),
                     std::to_string(job.select));
  const double max_cond = calib::ReliabilityOptions{}.max_condition;
  if (!(s.condition_own_scaling <= max_cond))
    s.reliability_issues.push_back(fmt::format(
        "the selected configurations are ill-conditioned (condition number {:.3g} of the column-scaled "
        "identification Jacobian, limit {:.0e}): calibrate identify would mark the result unreliable; use more "
        "configurations or a more varied pool (--sampler random)",
        s.condition_own_scaling, max_cond));
  s.metrobot = version_string();
  s.seed = job.seed;
  s.comment = fmt::format(
      "{}: {} of {} {} candidates selected by O1 for {} (tool link {}), seed {}\nO1 {:.6g} (random subset {:.6g}), "
      "condition {:.4g} (random {:.4g})",
      version_string(), job.select, job.candidates, calib::to_string(job.sampling.sampler), in.robot.name(),
      in.tool_link, job.seed, s.selected_index.O1, s.random_subset_index.O1, s.selected_index.condition,
      s.random_subset_index.condition);
  write_file_atomic(job.output, calib::format_configurations(s.configurations));
  write_file_atomic(acoustics::sidecar_path(job.output), s.to_json().dump(2) + "\n");  // OUTPUT.json beside OUTPUT.csv
  return s;
}

pipelines::SimulateSummary run_simulate(const SimulateJob& job) {
  RobotInputs in = load_robot(job.robot, job.tool_link, job.markers);
  require_markers(in);
  OutputSet out(job.output);
  if ((job.configs > 0) == !job.configs_file.empty())
    throw InputError("", 0, "--configs", "give exactly one of --configs N or --configs-file CSV");
  if (job.validation_configs < 0) throw InputError("", 0, "--validation-configs", "must be >= 0");
  with_flag_names(
      [&] {
        job.simulation.validate();
        job.sampling.validate();
      },
      kFlags);
  const calib::JointCompliance compliance = simulated_compliance(job, in);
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
  pipelines::SimulateSummary s =
      pipelines::simulate_tracker(in.chain, in.markers, qcal, qval, job.simulation, rng, compliance);
  s.seed = job.seed;
  s.output = job.output;
  const int M = static_cast<int>(in.markers.size());
  const std::string c =
      fmt::format("{}: simulated tracker measurements of {} (tool link {}), seed {}, noise {} mm/axis",
                  version_string(), in.robot.name(), in.tool_link, job.seed, 1e3 * job.simulation.tracker_noise_m);
  for (auto [name, obs] : {std::pair{"calibration.csv", &s.calibration},
                           {"validation.csv", &s.validation},
                           {"calibration_truth.csv", &s.calibration_truth},
                           {"validation_truth.csv", &s.validation_truth}})
    out.add(name, calib::format_measurements(*obs, in.chain.dof(), M));
  json t = json::parse(calib::true_robot_json(s.truth, in.chain, job.seed, job.simulation));
  t["metrobot"] = version_string();
  t["comment"] = c;
  out.add("truth.json", t.dump(2) + "\n");
  // The true robot as a URDF (every joint origin, offsets folded in): what a
  // simulated scan or acoustic campaign moves while the software believes another model.
  out.add("true.urdf", calib::urdf_with_chain_origins(in.robot, s.truth.chain, c + ": the simulated TRUE robot", true));
  out.commit();
  return s;
}

pipelines::IdentifySummary run_identify(const IdentifyJob& job, std::string* html_section) {
  // Read and check every input before computing or writing anything.
  RobotInputs in = load_robot(job.robot, job.tool_link, job.markers);
  require_markers(in);
  OutputSet out(job.output);
  if (job.measurements.empty()) throw InputError("", 0, "--measurements", "a measurement CSV is required");
  with_flag_names([&] { job.identify.validate(); }, kFlags);
  if (!(job.noise_m >= 0 && job.noise_m <= 0.01))
    throw InputError("", 0, "--tracker-noise", "must be in [0, 0.01] m per axis", fmt::format("{:g}", job.noise_m));
  const int M = static_cast<int>(in.markers.size());
  pipelines::IdentifyInputs ii;
  ii.data = calib::read_measurements(job.measurements, in.chain, M);
  if (!job.validation.empty()) ii.validation = calib::read_measurements(job.validation, in.chain, M);
  if (!job.validation_truth.empty()) {
    if (job.validation.empty()) throw InputError("", 0, "--validation-truth", "needs --validation");
    ii.validation_truth = calib::read_measurements(job.validation_truth, in.chain, M);
    if (ii.validation_truth.size() != ii.validation.size())
      throw InputError(job.validation_truth, 0, "rows", "must have as many rows as the validation file");
  }
  ii.identify = job.identify;
  ii.model = job.model;
  ii.model.check_seed = static_cast<unsigned>(job.seed);
  ii.noise_m = job.noise_m;
  ii.noise_source = "--tracker-noise";
  // The masses the user's files state, for the compliance check: a bad tool
  // load is an error; a URDF without inertials only skips the check.
  const calib::ToolLoad tool = calib::read_tool_load(job.markers);
  try {
    ii.masses = calib::chain_masses(in.robot, in.chain, tool);
  } catch (const InputError& e) {
    // Only a link without an <inertial> skips the check; a bad mass or
    // centre of mass is bad input like any other.
    if (!e.field().ends_with(".inertial")) throw;
    ii.masses_note = std::string("the URDF's masses are incomplete (") + e.what() + ")";
  }
  pipelines::IdentifySummary s =
      with_flag_names([&] { return pipelines::identify_calibration(in.chain, in.markers, ii); }, kFlags);
  spdlog::info("identified {} parameters in {:.3f} s", s.result.estimated.size(), s.result.time_s);
  for (const auto& i : s.reliability.issues) spdlog::warn("calibration NOT reliable: {}", i);
  s.metrobot = version_string();
  s.robot_path = fs::absolute(in.robot_path).string();
  s.robot_name = in.robot.name();
  s.tool_link = in.tool_link;
  s.files = {job.robot, job.markers, job.measurements, job.validation, job.validation_truth};
  s.seed = job.seed;

  const std::string note = fmt::format(
      "calibrated by {} from {} ({} configurations); joint origins corrected, "
      "joint offsets folded in; base_in_tracker in calibration.json",
      version_string(), job.measurements, ii.data.size());
  out.add("calibrated.urdf", calib::calibrated_urdf(in.robot, s.model, s.result.values, note));
  out.add("calibration.json", s.to_json().dump(2) + "\n");
  out.add("report.md", pipelines::calibration_markdown(s));
  report::HtmlReport html("metrobot: kinematic calibration");
  const std::string section = pipelines::calibration_html_section(s);
  if (html_section) *html_section = section;
  html.raw(section);
  out.add("report.html", html.str());
  out.commit();
  return s;
}

pipelines::CompensateSummary run_compensate(const CompensateJob& job) {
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
  KinematicChain cal = cal_robot.chain(cj["tool_link"].get<std::string>(), "", "tool_link");
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const CsvTable t = read_csv(job.targets);
  std::optional<KinematicChain> nominal;
  if (!pipelines::compensation_pose_mode(t, job.targets, cal.dof()))
    nominal = RobotModel::from_urdf_file(cj["robot"].get<std::string>())
                  .chain(cj["tool_link"].get<std::string>(), "", "tool_link");
  const pipelines::CompensationTargets targets =
      pipelines::read_compensation_targets(t, job.targets, cal, nominal ? &*nominal : nullptr);
  calib::CompensationOptions co;
  co.max_joint_change_rad = job.max_joint_change_rad;
  with_flag_names([&] { co.validate(); }, kFlags);
  Rng rng(job.seed);
  pipelines::CompensateSummary s = pipelines::compensate_targets(cal, targets, co, rng);
  s.metrobot = version_string();
  s.calibration = job.calibration_dir;
  s.targets_file = job.targets;
  s.seed = job.seed;
  write_file_atomic(job.output, s.csv());
  write_file_atomic(acoustics::sidecar_path(job.output), s.to_json().dump(2) + "\n");  // OUTPUT.json beside OUTPUT.csv
  return s;
}

}  // namespace metrobot::jobs
