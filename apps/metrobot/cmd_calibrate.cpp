// `metrobot calibrate select|simulate|identify|compensate`: kinematic
// calibration with a tracker measuring markers on the tool.
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/jobs/calibrate_measure.hpp"

using namespace metrobot;

namespace {

/// Sampling of reachable configurations (select, simulate): a table plane
/// below the robot and, for --sampler scan, the sphere the tool looks from.
void add_sampling(CLI::App* c, calib::SamplingOptions& so, std::string& center, std::string& sampler) {
  c->add_option("--sampler", sampler,
                "random: uniform in the joint limits; scan: tool pointing at --scan-center from a half-sphere of "
                "radius --scan-radius, as a 3D scan would")
      ->capture_default_str();
  c->add_option("--table-height", so.table_height_m, "z of the table plane in the robot base frame, m")
      ->capture_default_str();
  c->add_option("--clearance", so.clearance_m, "markers and distal link origins stay this far above the table plane, m")
      ->capture_default_str();
  c->add_option("--scan-center", center, "scan sampler: point looked at, x,y,z in the robot base frame, m")
      ->default_str("0.5,0,0.15");
  c->add_option("--scan-radius", so.scan_radius_m,
                "scan sampler: distance of the tool-link origin from --scan-center, m")
      ->capture_default_str();
}

void parse_sampling(const std::string& s, const std::string& sampler, calib::SamplingOptions& so) {
  so.sampler = calib::sampler_from_string(sampler, "--sampler");
  if (s.empty()) return;
  std::vector<double> v;
  std::stringstream ss(s);
  for (std::string tok; std::getline(ss, tok, ',');) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      throw InputError("", 0, "--scan-center", "expected x,y,z in metres (base frame)", s);
    }
  }
  if (v.size() != 3) throw InputError("", 0, "--scan-center", "expected three values x,y,z in metres", s);
  so.scan_center_m = Vec3(v[0], v[1], v[2]);
}

struct SelectArgs {
  jobs::SelectJob job;
  std::string center, sampler = "random";
};
struct SimulateArgs {
  jobs::SimulateJob job;
  double noise_mm = 0.2;
  std::string center, sampler = "random";
};
struct IdentifyArgs {
  jobs::IdentifyJob job;
  double robust_scale_mm = 1.0, noise_mm = 0;
  double tracker_noise_m = jobs::IdentifyJob{}.noise_m;
  std::string robust_loss = "none";
};
struct CompensateArgs {
  jobs::CompensateJob job;
};

void add_select(CLI::App& cal, Commands& commands) {
  auto a = std::make_shared<SelectArgs>();
  auto* sel = cal.add_subcommand("select", "pick the K most informative of N reachable candidate configurations");
  sel->add_option("--robot", a->job.robot, "URDF file (or shipped name: panda, ur10e)")->required();
  sel->add_option("--tool-link", a->job.tool_link, "link carrying the markers")->required();
  sel->add_option("--markers", a->job.markers, "markers YAML (key markers: list of [x,y,z] m, tool-link frame)")
      ->required();
  sel->add_option("--candidates", a->job.candidates, "number of reachable candidates sampled")->capture_default_str();
  sel->add_option("--select", a->job.select,
                  "number of configurations to keep (at least the minimum the parameters need: Panda 6, UR10e 5 with 7 "
                  "markers; refused below)")
      ->capture_default_str();
  add_sampling(sel, a->job.sampling, a->center, a->sampler);
  sel->add_option("--seed", a->job.seed, "random seed (sampling), echoed in OUTPUT.json")->capture_default_str();
  sel->add_option("--output", a->job.output, "output CSV (q1..qN, rad); the summary goes to OUTPUT.json")->required();

  commands.on(sel, [a]() {
    parse_sampling(a->center, a->sampler, a->job.sampling);
    const auto s = jobs::run_select(a->job);
    std::printf("%s", s.brief_report().c_str());
    std::printf("wrote %s\n", a->job.output.c_str());
    if (!s.reliable()) {
      for (const auto& i : s.reliability_issues)
        std::fprintf(stderr, "metrobot: WARNING: selection NOT reliable: %s\n", i.c_str());
      return exit_code::kUnreliable;
    }
    return exit_code::kOk;
  });
}

void add_simulate(CLI::App& cal, Commands& commands) {
  auto a = std::make_shared<SimulateArgs>();
  auto* sim = cal.add_subcommand("simulate", "measure a simulated robot with a simulated tracker");
  sim->add_option("--robot", a->job.robot, "URDF file (or shipped name)")->required();
  sim->add_option("--tool-link", a->job.tool_link, "link carrying the markers (default: the longest chain's leaf)");
  sim->add_option("--markers", a->job.markers, "markers YAML (list of [x,y,z] m, tool-link frame)")->required();
  auto* oc = sim->add_option("--configs", a->job.configs,
                             "number of random reachable configurations (no default: give this or --configs-file)");
  auto* of = sim->add_option("--configs-file", a->job.configs_file, "configurations to measure (CSV q1..qN, rad)");
  oc->excludes(of);
  sim->add_option("--validation-configs", a->job.validation_configs, "fresh validation configurations")
      ->capture_default_str();
  sim->add_option("--noise-mm", a->noise_mm, "tracker noise per axis, mm (Gaussian, tracker frame)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  sim->add_option("--occlusion", a->job.simulation.occlusion_probability,
                  "probability that a marker is not seen, per marker and configuration, in [0, 1)")
      ->capture_default_str();
  sim->add_option("--outliers", a->job.simulation.outlier_probability,
                  "probability of an outlier measurement (5 mm off), per marker and configuration, in [0, 1)")
      ->capture_default_str();
  sim->add_flag("--compliance", a->job.compliance,
                "the true arm's joints deflect under gravity: links' URDF <inertial> and the tool load of the markers "
                "YAML (mass_kg, com); stiffness --joint-stiffness (default 3e4 N m/rad, the last three joints 1e4)");
  sim->add_option("--joint-stiffness", a->job.joint_stiffness_Nm_per_rad,
                  "joint stiffnesses K1,...,KN, N m/rad (one per joint; inf = rigid); implies --compliance")
      ->delimiter(',')
      ->default_str("none: --compliance's defaults");
  add_sampling(sim, a->job.sampling, a->center, a->sampler);
  sim->add_option("--seed", a->job.seed, "random seed (configurations, true robot, noise), echoed in truth.json")
      ->capture_default_str();
  sim->add_option("--output", a->job.output, "output directory")->required();

  commands.on(sim, [a]() {
    parse_sampling(a->center, a->sampler, a->job.sampling);
    a->job.simulation.tracker_noise_m = a->noise_mm * 1e-3;
    std::printf("%s", jobs::run_simulate(a->job).brief_report().c_str());
    return exit_code::kOk;
  });
}

void add_identify(CLI::App& cal, Commands& commands) {
  auto a = std::make_shared<IdentifyArgs>();
  auto* idf = cal.add_subcommand("identify", "identify the kinematic parameters from tracker measurements");
  idf->add_option("--robot", a->job.robot, "URDF file (or shipped name)")->required();
  idf->add_option("--tool-link", a->job.tool_link, "link carrying the markers")->required();
  idf->add_option("--markers", a->job.markers, "markers YAML (nominal marker positions, m, tool-link frame)")
      ->required();
  idf->add_option("--measurements", a->job.measurements,
                  "measurement CSV (q1..qN in rad, m1_x..mM_z in m, tracker frame; nan = not seen)")
      ->required();
  idf->add_option("--validation", a->job.validation, "validation measurement CSV (fresh configurations, same format)");
  idf->add_option("--validation-truth", a->job.validation_truth,
                  "noise-free validation positions, same format (simulation only; used to score, never to estimate)");
  auto* tn = idf->add_option("--tracker-noise", a->tracker_noise_m,
                             "stated tracker noise per axis, m: the residual is tested against it (chi-square) and "
                             "the validation noise floor comes from it; 0 = unknown (no test, the floor from the "
                             "fitted residual); a model the residual shows inadequate marks the result unreliable")
                 ->capture_default_str()
                 ->check(CLI::Range(0.0, 0.01));
  auto* nm = idf->add_option("--noise-mm", a->noise_mm, "the same as --tracker-noise, in mm")
                 ->default_str("0.2 (--tracker-noise's)")
                 ->check(CLI::Range(0.0, 10.0))
                 ->excludes(tn);
  idf->add_option("--robust-loss", a->robust_loss, "none | huber | cauchy (per marker observation)")
      ->capture_default_str();
  idf->add_option("--robust-scale-mm", a->robust_scale_mm, "robust loss scale, mm")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 999.0));
  idf->add_option("--seed", a->job.seed, "seed of the model's numeric checks")->capture_default_str();
  idf->add_option("--output", a->job.output, "output directory")->required();
  idf->footer(
      "Exit status: 0 reliable; 2 refused, nothing written (bad input, or fewer independent equations than "
      "parameters: 6 per configuration plus 3M-6 for the marker body); 5 written but NOT reliable "
      "(calibration.json: reliable false, reliability_issues): parameters held at nominal, condition number of the "
      "column-scaled identification Jacobian above 1e4, a model the residual shows inadequate (chi-square test "
      "against --tracker-noise: p < 0.001 and residual RMS above 1.1x the expected; the uncertainty is then "
      "scaled), or on --validation a "
      "calibrated error not below the nominal one, above 2x what the noise floor and the covariance predict, or a "
      "predicted error as large as the nominal one.");

  commands.on(idf, [a, nm]() {
    a->job.identify.robust_loss = robust_loss_from_string(a->robust_loss, "--robust-loss");
    a->job.identify.robust_scale_m = a->robust_scale_mm * 1e-3;
    a->job.noise_m = nm->count() > 0 ? a->noise_mm * 1e-3 : a->tracker_noise_m;
    const auto s = jobs::run_identify(a->job);
    std::printf("%swrote %s/{calibrated.urdf, calibration.json, report.md, report.html}\n", s.brief_report().c_str(),
                a->job.output.c_str());
    if (!s.reliable()) {
      std::fprintf(stderr, "metrobot: WARNING: the calibration is NOT reliable (calibration.json: reliable false):\n");
      for (const auto& i : s.reliability.issues) std::fprintf(stderr, "  - %s\n", i.c_str());
      if (s.adequacy.tested && !s.adequacy.adequate)
        std::fprintf(stderr,
                     "metrobot: WARNING: the model is NOT adequate (residual %.2fx the noise): the uncertainty is "
                     "scaled; %s\n",
                     s.adequacy.ratio,
                     s.compliance_check.explains()
                         ? "joint compliance explains most of it (calibration.json: compliance_check)"
                         : "consider joint compliance (a heavy tool bends the joints under gravity)");
      return exit_code::kUnreliable;
    }
    return exit_code::kOk;
  });
}

void add_compensate(CLI::App& cal, Commands& commands) {
  auto a = std::make_shared<CompensateArgs>();
  auto* cmp = cal.add_subcommand("compensate", "joint commands that bring the calibrated robot to target poses");
  cmp->add_option("--calibration", a->job.calibration_dir, "directory written by calibrate identify")->required();
  cmp->add_option("--targets", a->job.targets,
                  "CSV x,y,z (m),qx,qy,qz,qw (tool-link pose in the calibrated base frame, scalar-last quaternion; "
                  "optional q1..qN seeds, rad) or q1..qN (nominal commands, rad)")
      ->required();
  cmp->add_option("--max-joint-change", a->job.max_joint_change_rad,
                  "largest joint change from the seed / nominal command, rad; targets needing more (another IK "
                  "branch) are refused")
      ->capture_default_str();
  cmp->add_option("--seed", a->job.seed, "random seed (IK restarts of targets without a seed command)")
      ->capture_default_str();
  cmp->add_option("--output", a->job.output,
                  "output CSV q1..qN (rad; nan when refused),position_error_mm,rotation_error_mrad,"
                  "max_joint_change_rad,ok; reasons in OUTPUT.json")
      ->required();
  cmp->footer(
      "Exit status: 0 every target reached; 4 some targets refused or not reached (ok = 0, reason in "
      "OUTPUT.json); 2 bad input.");

  commands.on(cmp, [a]() {
    const auto s = jobs::run_compensate(a->job);
    std::printf("%s; wrote %s\n", s.brief_report().c_str(), a->job.output.c_str());
    for (const auto& f : s.failed)
      std::fprintf(stderr, "metrobot: target %d (%s line %d) refused: %s\n", f.row, a->job.targets.c_str(), f.line,
                   f.reason.c_str());
    if (s.reached != s.targets()) return exit_code::kPartial;
    return exit_code::kOk;
  });
}

void add_measure(CLI::App& cal, Commands& commands) {
  struct Args {
    std::string config, output;
  };
  auto a = std::make_shared<Args>();
  auto* m = cal.add_subcommand("measure",
                               "move the arm through the calibration configurations and measure the tool's markers "
                               "with the tracker (a durable campaign)");
  m->add_option("config", a->config,
                "campaign YAML: robot, cell, driver, device {type: natnet, ...}, trajectory {type: joints, file: "
                "CONFIGS.csv}")
      ->required()
      ->check(CLI::ExistingFile);
  m->add_option("--output", a->output,
                "directory: journal/ (the campaign; the same command again resumes it), measurements.csv "
                "(calibrate identify's input), measure.json")
      ->required();
  m->footer(
      "Exit status: 0 every configuration measured; 4 some failed (left out of measurements.csv); 3 paused "
      "(Ctrl-C / SIGTERM: run the same command again); 2 bad input (nothing moved).");
  commands.on(m, [a]() {
    const auto* stop = exec::install_stop_signal_handlers();
    const auto s = jobs::calibrate_measure(a->config, a->output, stop);
    std::fputs(s.brief_report().c_str(), stdout);
    return s.exit_status();
  });
}

}  // namespace

void add_calibrate_verb(CLI::App& app, Commands& commands) {
  auto* cal =
      app.add_subcommand("calibrate", "kinematic calibration (joints in rad, lengths in m unless a flag says mm)");
  cal->require_subcommand(1);
  add_select(*cal, commands);
  add_simulate(*cal, commands);
  add_identify(*cal, commands);
  add_compensate(*cal, commands);
  add_measure(*cal, commands);
}
