// metrobot command-line interface: parses flags into job structs and calls
// one library function per command. Exit statuses: core/exit_codes.hpp
// (0 ok, 1 internal, 2 bad input, 3 paused, 4 partial, 5 unreliable).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "cmd_acoustic.hpp"
#include "commands.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/suggest.hpp"
#include "metrobot/jobs/calibrate_jobs.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/run_job.hpp"

using namespace metrobot;
using namespace metrobot::jobs;

namespace {

void print_selection(const nlohmann::json& j) {
  const auto& s = j["selected_index"];
  const auto& r = j["random_subset_index"];
  std::printf("selected %d of %d candidates (%s sampler, seed %lu), %d parameters\n", j["selected"].get<int>(),
              j["candidates"].get<int>(), j["sampler"].get<std::string>().c_str(), j["seed"].get<unsigned long>(),
              j["n_parameters"].get<int>());
  std::printf("  %-16s %12s %12s %12s %12s %12s %12s\n", "", "O1", "O2", "O3", "O4", "O5", "condition");
  for (auto [name, x] : {std::pair{"selected", &s}, std::pair{"random subset", &r}})
    std::printf("  %-16s %12.5g %12.5g %12.5g %12.5g %12.5g %12.5g\n", name, (*x)["O1"].get<double>(),
                (*x)["O2"].get<double>(), (*x)["O3"].get<double>(), (*x)["O4"].get<double>(), (*x)["O5"].get<double>(),
                (*x)["condition"].get<double>());
}

void print_identify(const nlohmann::json& j, const std::string& out) {
  const auto& id = j["identification"];
  std::printf("identified %d of %d parameters from %d configurations in %.3f s (%d LM iterations, %s)\n",
              j["n_estimated"].get<int>(), j["n_parameters"].get<int>(), id["n_configurations"].get<int>(),
              id["time_s"].get<double>(), id["iterations"].get<int>(),
              id["converged"].get<bool>() ? "converged" : "NOT converged");
  for (const auto& u : j["unidentifiable"])
    std::printf("  held at nominal: %s (%s)\n", u["name"].get<std::string>().c_str(),
                u["reason"].get<std::string>().c_str());
  std::printf("  condition number of the scaled identification Jacobian: %.3g\n",
              id["condition"].is_number() ? id["condition"].get<double>() : INFINITY);
  if (j.contains("validation")) {
    const auto& v = j["validation"];
    std::printf("validation (%d configurations), marker error mean / RMS / max:\n", v["n_configurations"].get<int>());
    auto line = [](const char* name, const nlohmann::json& s) {
      std::printf("  %-36s %8.4f / %8.4f / %8.4f mm\n", name, s["mean_mm"].get<double>(), s["rms_mm"].get<double>(),
                  s["max_mm"].get<double>());
    };
    line("before (nominal), vs measurements", v["before"]);
    line("after (calibrated), vs measurements", v["after"]);
    const auto& nf = v["noise_floor"];
    std::printf("  %-36s %8.4f / %8.4f mm   (sigma %.4f mm per axis, %s)\n", "tracker noise alone (floor)",
                nf["mean_mm"].get<double>(), nf["rms_mm"].get<double>(), nf["sigma_mm"].get<double>(),
                nf["source"].get<std::string>().c_str());
    std::printf("  'vs measurements' includes the tracker noise; the calibrated model's own error is about %.4f mm "
                "RMS (after with the floor removed)\n",
                v["model_error_rms_mm"].get<double>());
    if (v.contains("truth_after")) {
      line("before, vs noise-free truth", v["truth_before"]);
      line("after, vs noise-free truth", v["truth_after"]);
    }
    std::printf("  predicted RMS error from the covariance: %.4f mm (noise excluded)\n", v["predicted_rms_mm"].get<double>());
  }
  std::printf("wrote %s/{calibrated.urdf, calibration.json, report.md, report.html}\n", out.c_str());
}

// After a parse error: "did you mean ...?" for the first word that is not a
// subcommand or flag of the command it follows.
void print_suggestion(CLI::App& app, int argc, char** argv) {
  CLI::App* cur = &app;
  for (int i = 1; i < argc; ++i) {
    std::string word = argv[i];
    if (word == "--") return;
    if (word.rfind("--", 0) == 0) {
      word = word.substr(0, word.find('='));
      std::vector<std::string> flags;
      for (CLI::App* a = cur; a != nullptr; a = a->get_parent())
        for (const CLI::Option* o : a->get_options())
          for (const auto& n : o->get_lnames()) flags.push_back("--" + n);
      if (std::find(flags.begin(), flags.end(), word) != flags.end()) continue;
      const std::string hint = did_you_mean(word, flags);
      if (!hint.empty()) std::fprintf(stderr, "metrobot: unknown flag '%s'%s\n", word.c_str(), hint.c_str());
      return;
    }
    if (word[0] == '-') continue;
    std::vector<std::string> names;
    CLI::App* next = nullptr;
    for (CLI::App* sub : cur->get_subcommands({})) {
      names.push_back(sub->get_name());
      if (sub->get_name() == word) next = sub;
    }
    if (next) {
      cur = next;
      continue;
    }
    if (names.empty()) continue;  // a positional argument or a flag's value
    // The value of the flag before it (not of a switch such as -q)?
    bool is_value = false;
    if (i > 1 && argv[i - 1][0] == '-') {
      const std::string prev = argv[i - 1];
      for (CLI::App* a = cur; a != nullptr && !is_value; a = a->get_parent())
        for (const CLI::Option* o : a->get_options())
          if (o->check_name(prev.substr(0, prev.find('=')))) is_value = o->get_expected_min() > 0 && prev.find('=') == std::string::npos;
    }
    if (is_value) continue;
    const std::string hint = did_you_mean(word, names);
    if (!hint.empty()) std::fprintf(stderr, "metrobot: unknown command '%s'%s\n", word.c_str(), hint.c_str());
    return;
  }
}

}  // namespace

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("metrobot");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%H:%M:%S] %v");

  CLI::App app{"metrobot: robotized metrology: kinematic calibration, robot cells and durable campaigns, hand-eye "
               "calibration and 3D scans, acoustic field reconstruction.\n"
               "Units: m, rad, s, Hz, Pa unless a flag says otherwise; a pose flag takes x,y,z,roll,pitch,yaw or "
               "x,y,z,qx,qy,qz,qw (scalar last).\n"
               "Exit status: 0 ok, 1 internal error, 2 bad input (nothing written), 3 paused (resume), 4 partial "
               "(some waypoints/targets failed), 5 written but unreliable (see the JSON's reliability_issues)."};
  app.require_subcommand(1);
  app.fallthrough();  // -q/--quiet also after the subcommand (inherited by every subcommand added below)
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress messages");
  app.set_version_flag("--version", version_string());

  // metrobot run
  auto* run = app.add_subcommand("run", "the main job on the embedded simulated default: calibrate, (scan, acoustics), report");
  std::string run_config, run_output = "out/run";
  unsigned long run_seed = 0;
  run->add_option("config", run_config, "YAML configuration (optional; defaults are built in)")->check(CLI::ExistingFile);
  run->add_option("-o,--output", run_output, "output directory")->capture_default_str();
  run->add_option("--seed", run_seed, "override the configuration's seed");

  // metrobot calibrate ...
  auto* cal = app.add_subcommand("calibrate", "kinematic calibration (joints in rad, lengths in m unless a flag says mm)");
  cal->require_subcommand(1);

  // Sampling of reachable configurations (select, simulate): a table plane
  // below the robot and, for --sampler scan, the sphere the tool looks from.
  auto add_sampling = [](CLI::App* c, calib::SamplingOptions& so, std::string& center) {
    c->add_option("--sampler", so.sampler,
                  "random: uniform in the joint limits; scan: tool pointing at --scan-center from a half-sphere of "
                  "radius --scan-radius, as a 3D scan would")
        ->capture_default_str();
    c->add_option("--table-height", so.table_height_m, "z of the table plane in the robot base frame, m")
        ->capture_default_str();
    c->add_option("--clearance", so.clearance_m,
                  "markers and distal link origins stay this far above the table plane, m")
        ->capture_default_str();
    c->add_option("--scan-center", center, "scan sampler: point looked at, x,y,z in the robot base frame, m")
        ->default_str("0.5,0,0.15");
    c->add_option("--scan-radius", so.scan_radius_m, "scan sampler: distance of the tool-link origin from --scan-center, m")
        ->capture_default_str();
  };
  auto parse_center = [](const std::string& s, calib::SamplingOptions& so) {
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
  };

  SelectJob sj;
  std::string sel_center;
  auto* sel = cal->add_subcommand("select", "pick the K most informative of N reachable candidate configurations");
  sel->add_option("--robot", sj.robot, "URDF file (or shipped name: panda, ur10e)")->required();
  sel->add_option("--tool-link", sj.tool_link, "link carrying the markers")->required();
  sel->add_option("--markers", sj.markers, "markers YAML (key markers: list of [x,y,z] m, tool-link frame)")->required();
  sel->add_option("--candidates", sj.candidates, "number of reachable candidates sampled")->capture_default_str();
  sel->add_option("--select", sj.select,
                  "number of configurations to keep (at least the minimum the parameters need: Panda 6, UR10e 5 with 7 "
                  "markers; refused below)")
      ->capture_default_str();
  add_sampling(sel, sj.sampling, sel_center);
  sel->add_option("--seed", sj.seed, "random seed (sampling), echoed in OUTPUT.json")->capture_default_str();
  sel->add_option("--output", sj.output, "output CSV (q1..qN, rad); the summary goes to OUTPUT.json")->required();

  SimulateJob mj;
  double noise_mm = 0.2;
  std::string sim_center;
  auto* sim = cal->add_subcommand("simulate", "measure a simulated robot with a simulated tracker");
  sim->add_option("--robot", mj.robot, "URDF file (or shipped name)")->required();
  sim->add_option("--tool-link", mj.tool_link, "link carrying the markers (default: the longest chain's leaf)");
  sim->add_option("--markers", mj.markers, "markers YAML (list of [x,y,z] m, tool-link frame)")->required();
  auto* oc = sim->add_option("--configs", mj.configs, "number of random reachable configurations");
  auto* of = sim->add_option("--configs-file", mj.configs_file, "configurations to measure (CSV q1..qN, rad)");
  oc->excludes(of);
  sim->add_option("--validation-configs", mj.validation_configs, "fresh validation configurations")->capture_default_str();
  sim->add_option("--noise-mm", noise_mm, "tracker noise per axis, mm (Gaussian, tracker frame)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  sim->add_option("--occlusion", mj.simulation.occlusion_probability,
                  "probability that a marker is not seen, per marker and configuration, in [0, 1)")
      ->capture_default_str();
  sim->add_option("--outliers", mj.simulation.outlier_probability,
                  "probability of an outlier measurement (5 mm off), per marker and configuration, in [0, 1)")
      ->capture_default_str();
  add_sampling(sim, mj.sampling, sim_center);
  sim->add_option("--seed", mj.seed, "random seed (configurations, true robot, noise), echoed in truth.json")
      ->capture_default_str();
  sim->add_option("--output", mj.output, "output directory")->required();

  IdentifyJob ij;
  double robust_scale_mm = 1.0, id_noise_mm = 0;
  auto* idf = cal->add_subcommand("identify", "identify the kinematic parameters from tracker measurements");
  idf->add_option("--robot", ij.robot, "URDF file (or shipped name)")->required();
  idf->add_option("--tool-link", ij.tool_link, "link carrying the markers")->required();
  idf->add_option("--markers", ij.markers, "markers YAML (nominal marker positions, m, tool-link frame)")->required();
  idf->add_option("--measurements", ij.measurements,
                  "measurement CSV (q1..qN in rad, m1_x..mM_z in m, tracker frame; nan = not seen)")
      ->required();
  idf->add_option("--validation", ij.validation, "validation measurement CSV (fresh configurations, same format)");
  idf->add_option("--validation-truth", ij.validation_truth,
                  "noise-free validation positions, same format (simulation only; used to score, never to estimate)");
  idf->add_option("--noise-mm", id_noise_mm,
                  "stated tracker noise per axis, mm (optional; default: unknown, the noise floor then comes from the "
                  "fitted residual); a residual above 3x it marks the result unreliable")
      ->check(CLI::Range(0.0, 10.0));
  idf->add_option("--robust-loss", ij.identify.robust_loss, "none | huber | cauchy (per marker observation)")
      ->capture_default_str();
  idf->add_option("--robust-scale-mm", robust_scale_mm, "robust loss scale, mm")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 999.0));
  idf->add_option("--seed", ij.seed, "seed of the model's numeric checks")->capture_default_str();
  idf->add_option("--output", ij.output, "output directory")->required();
  idf->footer(
      "Exit status: 0 reliable; 2 refused, nothing written (bad input, or fewer independent equations than "
      "parameters: 6 per configuration plus 3M-6 for the marker body); 5 written but NOT reliable "
      "(calibration.json: reliable false, reliability_issues): parameters held at nominal, condition number of the "
      "column-scaled identification Jacobian above 1e4, residual above 3x --noise-mm, or on --validation a "
      "calibrated error not below the nominal one, above 2x what the noise floor and the covariance predict, or a "
      "predicted error as large as the nominal one.");

  CompensateJob cj;
  auto* cmp = cal->add_subcommand("compensate", "joint commands that bring the calibrated robot to target poses");
  cmp->add_option("--calibration", cj.calibration_dir, "directory written by calibrate identify")->required();
  cmp->add_option("--targets", cj.targets,
                  "CSV x,y,z (m),qx,qy,qz,qw (tool-link pose in the calibrated base frame, scalar-last quaternion; "
                  "optional q1..qN seeds, rad) or q1..qN (nominal commands, rad)")
      ->required();
  cmp->add_option("--max-joint-change", cj.max_joint_change_rad,
                  "largest joint change from the seed / nominal command, rad; targets needing more (another IK "
                  "branch) are refused")
      ->capture_default_str();
  cmp->add_option("--seed", cj.seed, "random seed (IK restarts of targets without a seed command)")->capture_default_str();
  cmp->add_option("--output", cj.output,
                  "output CSV q1..qN (rad; nan when refused),position_error_mm,rotation_error_mrad,"
                  "max_joint_change_rad,ok; reasons in OUTPUT.json")
      ->required();
  cmp->footer("Exit status: 0 every target reached; 4 some targets refused or not reached (ok = 0, reason in "
              "OUTPUT.json); 2 bad input.");

  std::vector<CommandHook> hooks;
  for (auto* add : {&add_plan_commands, &add_tool_commands, &add_campaign_commands, &add_acoustic_commands,
                    &add_acoustic_campaign_commands, &add_transfer_commands, &add_handeye_commands, &add_scan_commands,
                    &add_scan_run_commands})
    for (auto& h : (*add)(app)) hooks.push_back(h);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    if (code != 0) print_suggestion(app, argc, argv);
    return code == 0 ? 0 : exit_code::kBadInput;
  }
  set_progress_enabled(!quiet);
  if (quiet) spdlog::set_level(spdlog::level::warn);

  try {
    for (auto& h : hooks)
      if (h.command->parsed()) return h.run();
    if (run->parsed()) {
      RunConfig cfg = run_config.empty() ? RunConfig{} : RunConfig::from_yaml(run_config);
      if (run->count("--seed")) cfg.seed = run_seed;
      auto s = run_main(cfg, run_output);
      std::printf("metrobot run (seed %lu): %s, %d parameters, %d configurations\n", s["seed"].get<unsigned long>(),
                  s["robot"].get<std::string>().c_str(), s["n_parameters"].get<int>(), s["configurations"].get<int>());
      std::printf("  calibration accuracy on %d fresh configurations (mean marker error vs truth): %.3f mm -> %.4f mm "
                  "(RMS %.3f -> %.4f mm), identification %.3f s\n",
                  s["validation_configurations"].get<int>(), s["before_mean_mm"].get<double>(),
                  s["after_mean_mm"].get<double>(), s["before_rms_mm"].get<double>(), s["after_rms_mm"].get<double>(),
                  s["identification_time_s"].get<double>());
      for (const auto& c : s["curve"])
        std::printf("  %3d configurations: selected %.4f mm, random %.4f ± %.4f mm (validation RMS vs truth)\n",
                    c["configurations"].get<int>(), c["selected_rms_mm"].get<double>(), c["random_rms_mm"].get<double>(),
                    c["random_std_mm"].get<double>());
      if (!s["cell"].is_null())
        std::printf("  cell: %d of %d waypoints of the spherical campaign reachable with the calibrated robot "
                    "(median IK %.1f ms per pose, planning %.1f ms per waypoint)\n",
                    s["cell"]["reachable"].get<int>(), s["cell"]["total"].get<int>(),
                    1e3 * s["cell"]["median_ik_time_s"].get<double>(), 1e3 * s["cell"]["median_planning_time_s"].get<double>());
      if (!s["campaign"].is_null())
        std::printf("  campaign: %d of %d waypoints measured, %d skipped, %d failed (journal %s)\n",
                    s["campaign"]["measured"].get<int>(), s["campaign"]["total"].get<int>(),
                    s["campaign"]["skipped"].get<int>(), s["campaign"]["failed"].get<int>(),
                    s["campaign"]["journal"].get<std::string>().c_str());
      if (!s["scan"].is_null()) {
        const auto& sc = s["scan"];
        std::printf("  scan: %s, hand-eye error %.2f mm / %.2f mrad after calibration (%.1f mm / %.1f mrad before); "
                    "mesh in the robot frame: Chamfer %.3f mm, F@0.5mm %.3f, F@1mm %.3f\n",
                    sc["what"].get<std::string>().c_str(), 1e3 * sc["handeye_after_m"].get<double>(),
                    1e3 * sc["handeye_after_rad"].get<double>(), 1e3 * sc["handeye_before_m"].get<double>(),
                    1e3 * sc["handeye_before_rad"].get<double>(), 1e3 * sc["chamfer_m"].get<double>(),
                    sc["fscore_0_5mm"].get<double>(), sc["fscore_1mm"].get<double>());
        if (sc.contains("nominal"))
          std::printf("  scan believing the nominal URDF instead (same true robot, same seed): Chamfer %.3f mm, "
                      "F@0.5mm %.3f (camera placed %.3f mm RMS off by the kinematics vs %.3f mm calibrated)\n",
                      1e3 * sc["nominal"]["chamfer_m"].get<double>(), sc["nominal"]["fscore_0_5mm"].get<double>(),
                      1e3 * sc["nominal"]["camera_position_rms_error_kinematic_m"].get<double>(),
                      1e3 * sc["calibrated"]["camera_position_rms_error_kinematic_m"].get<double>());
      }
      if (!s["acoustics"].is_null()) {
        const auto& a = s["acoustics"];
        std::printf("  acoustics: %d of %zu microphone points measured with the calibrated robot; %s prediction on the "
                    "circle:",
                    a["measured"].get<int>(), a["points"].get<size_t>(), a["method"].get<std::string>().c_str());
        for (const auto& f : a["frequencies"])
          std::printf(" %g Hz %.2e;", f["frequency_hz"].get<double>(), f["relative_l2_error"].get<double>());
        std::printf("\n");
        if (a.contains("noise_study"))
          std::printf("  acoustics noise study (5 %%): error %.3g -> %.3g from %d to %d points; reference setup's biased model "
                      "amplitude gain %.4f (expected %.4f)\n",
                      a["noise_study"]["error_unbiased"].front().get<double>(),
                      a["noise_study"]["error_unbiased"].back().get<double>(),
                      a["noise_study"]["points"].front().get<int>(), a["noise_study"]["points"].back().get<int>(),
                      a["noise_study"]["gain_biased"].back().get<double>(),
                      a["noise_study"]["expected_biased_gain"].get<double>());
      }
      if (s["acoustics"].is_object() && s["acoustics"].contains("nominal")) {
        std::printf("  acoustics believing the nominal URDF instead (same true robot, same seed):");
        for (const auto& f : s["acoustics"]["nominal"]["frequencies"])
          std::printf(" %g Hz %.2e;", f["frequency_hz"].get<double>(), f["relative_l2_error"].get<double>());
        std::printf("\n");
      }
      std::printf("report: %s\n", s["report"].get<std::string>().c_str());
      if (!s["reliable"].get<bool>()) {
        for (const auto& why : s["reliability_issues"])
          std::printf("NOT RELIABLE: %s\n", why.get<std::string>().c_str());
        return exit_code::kUnreliable;
      }
    } else if (sel->parsed()) {
      parse_center(sel_center, sj.sampling);
      const auto j = run_select(sj);
      print_selection(j);
      std::printf("wrote %s\n", sj.output.c_str());
      if (!j["reliable"].get<bool>()) {
        for (const auto& i : j["reliability_issues"])
          std::fprintf(stderr, "metrobot: WARNING: selection NOT reliable: %s\n", i.get<std::string>().c_str());
        return exit_code::kUnreliable;
      }
    } else if (sim->parsed()) {
      parse_center(sim_center, mj.sampling);
      mj.simulation.tracker_noise_m = noise_mm * 1e-3;
      auto j = run_simulate(mj);
      std::printf("simulated %zu calibration and %zu validation configurations (seed %lu); wrote %s/{calibration.csv, "
                  "validation.csv, calibration_truth.csv, validation_truth.csv, truth.json}\n",
                  j["calibration_configs"].get<size_t>(), j["validation_configs"].get<size_t>(), mj.seed,
                  mj.output.c_str());
    } else if (idf->parsed()) {
      ij.identify.robust_scale_m = robust_scale_mm * 1e-3;
      ij.noise_m = id_noise_mm * 1e-3;
      const auto j = run_identify(ij);
      print_identify(j, ij.output);
      if (!j["reliable"].get<bool>()) {
        std::fprintf(stderr, "metrobot: WARNING: the calibration is NOT reliable (calibration.json: reliable false):\n");
        for (const auto& i : j["reliability_issues"])
          std::fprintf(stderr, "  - %s\n", i.get<std::string>().c_str());
        return exit_code::kUnreliable;
      }
    } else if (cmp->parsed()) {
      auto j = run_compensate(cj);
      std::printf("compensated %d targets: %d reached (worst position error %.2e mm, largest joint change %.4f rad); "
                  "wrote %s\n",
                  j["targets"].get<int>(), j["reached"].get<int>(), j["worst_position_error_mm"].get<double>(),
                  j["worst_joint_change_rad"].get<double>(), cj.output.c_str());
      for (const auto& f : j["failed"])
        std::fprintf(stderr, "metrobot: target %d (%s line %d) refused: %s\n", f["row"].get<int>(), cj.targets.c_str(),
                     f["line"].get<int>(), f["reason"].get<std::string>().c_str());
      if (j["reached"].get<int>() != j["targets"].get<int>()) return exit_code::kPartial;
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "metrobot: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "metrobot: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
