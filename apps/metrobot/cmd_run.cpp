// `metrobot run`: the main job (calibration, cell, campaign, scan, acoustics,
// report) on the embedded simulated default or a YAML configuration.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/jobs/run_job.hpp"

using namespace metrobot;

namespace {

struct RunArgs {
  std::string config, output = "out/run";
  unsigned long seed = 0;
};

/// The figures of the main job's summary, one paragraph per stage. (Not
/// const: a stage that did not run reads as null.)
void print_run_summary(nlohmann::json& s) {
  std::printf("metrobot run (seed %lu): %s, %d parameters, %d configurations\n", s["seed"].get<unsigned long>(),
              s["robot"].get<std::string>().c_str(), s["n_parameters"].get<int>(), s["configurations"].get<int>());
  if (s["calibration_measure"].is_object()) {
    const auto& m = s["calibration_measure"];
    std::printf(
        "  calibration measured as a lab measures (calibrate measure: simulated driver, simulated tracker): %d of %d "
        "configurations, %d marker observations, %d occluded (journal %s)\n",
        m["rows"].get<int>(), m["configurations"].get<int>(), m["observations"].get<int>(), m["missing"].get<int>(),
        m["journal"].get<std::string>().c_str());
  }
  std::printf(
      "  calibration accuracy on %d fresh configurations (mean marker error vs truth): %.3f mm -> %.4f mm "
      "(RMS %.3f -> %.4f mm), identification %.3f s\n",
      s["validation_configurations"].get<int>(), s["before_mean_mm"].get<double>(), s["after_mean_mm"].get<double>(),
      s["before_rms_mm"].get<double>(), s["after_rms_mm"].get<double>(), s["identification_time_s"].get<double>());
  for (const auto& c : s["curve"])
    std::printf("  %3d configurations: selected %.4f mm, random %.4f ± %.4f mm (validation RMS vs truth)\n",
                c["configurations"].get<int>(), c["selected_rms_mm"].get<double>(), c["random_rms_mm"].get<double>(),
                c["random_std_mm"].get<double>());
  if (!s["cell"].is_null())
    std::printf(
        "  cell: %d of %d waypoints of the spherical campaign reachable with the calibrated robot "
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
    std::printf(
        "  scan: %s, hand-eye error %.2f mm / %.2f mrad after calibration (%.1f mm / %.1f mrad before); "
        "mesh in the robot frame: Chamfer %.3f mm, F@0.5mm %.3f, F@1mm %.3f\n",
        sc["what"].get<std::string>().c_str(), 1e3 * sc["handeye_after_m"].get<double>(),
        1e3 * sc["handeye_after_rad"].get<double>(), 1e3 * sc["handeye_before_m"].get<double>(),
        1e3 * sc["handeye_before_rad"].get<double>(), 1e3 * sc["chamfer_m"].get<double>(),
        sc["fscore_0_5mm"].get<double>(), sc["fscore_1mm"].get<double>());
    if (sc.contains("nominal"))
      std::printf(
          "  scan believing the nominal URDF instead (same true robot, same seed): Chamfer %.3f mm, "
          "F@0.5mm %.3f (camera placed %.3f mm RMS off by the kinematics vs %.3f mm calibrated)\n",
          1e3 * sc["nominal"]["chamfer_m"].get<double>(), sc["nominal"]["fscore_0_5mm"].get<double>(),
          1e3 * sc["nominal"]["camera_position_rms_error_kinematic_m"].get<double>(),
          1e3 * sc["calibrated"]["camera_position_rms_error_kinematic_m"].get<double>());
  }
  if (s["characterize"].is_object() && s["characterize"]["acoustics"].is_object()) {
    const auto& c = s["characterize"];
    const auto& ms = c["acoustics"]["measurement_surface"];
    std::printf(
        "  characterize: the cabinet on a turntable, %zu set-ups, scanned with the calibrated arm (Chamfer %.3f mm); "
        "%d of %d points of the %.0f mm measurement surface measured (%.1f %%)\n",
        c["setups"].size(),
        c["geometry_truth"].is_object() ? 1e3 * c["geometry_truth"].value("chamfer_decimated_m", NAN) : NAN,
        ms["measured"].get<int>(), ms["points"].get<int>(), 1e3 * ms["distance_m"].get<double>(),
        100 * c["coverage"].get<double>());
    std::printf("  characterize: holography on the scanned surface, against the simulated truth:");
    const auto& tg = c["acoustics"]["targets"];
    for (const auto& f : c["acoustics"]["frequencies"]) {
      const auto& e = f["errors"]["holography"];
      std::printf(" %g Hz far (%g m) %.2e, near (%g cm) %.2e, velocity %.3f;", f["frequency_hz"].get<double>(),
                  tg["far_radius_m"].get<double>(), e.value("far", NAN), 100 * tg["near_distance_m"].get<double>(),
                  e.value("near", NAN), e.value("velocity", NAN));
    }
    std::printf("\n");
    if (c["angle0_only"].contains("frequencies")) {
      std::printf("  characterize: the angle-0 set-up alone: %.1f %% measured, far:",
                  100 * c["angle0_only"].value("coverage", NAN));
      for (const auto& f : c["angle0_only"]["frequencies"])
        std::printf(" %g Hz %.2e;", f["frequency_hz"].get<double>(), f.value("far", NAN));
      std::printf("\n");
    }
  }
  if (!s["acoustics"].is_null()) {
    const auto& a = s["acoustics"];
    std::printf(
        "  acoustics: %d of %zu microphone points measured with the calibrated robot; %s prediction on the "
        "circle:",
        a["measured"].get<int>(), a["points"].get<size_t>(), a["method"].get<std::string>().c_str());
    for (const auto& f : a["frequencies"])
      std::printf(" %g Hz %.2e;", f["frequency_hz"].get<double>(), f["relative_l2_error"].get<double>());
    std::printf("\n");
    if (a.contains("noise_study"))
      std::printf(
          "  acoustics noise study (5 %%): error %.3g -> %.3g from %d to %d points; reference setup's biased model "
          "amplitude gain %.4f (expected %.4f)\n",
          a["noise_study"]["error_unbiased"].front().get<double>(),
          a["noise_study"]["error_unbiased"].back().get<double>(), a["noise_study"]["points"].front().get<int>(),
          a["noise_study"]["points"].back().get<int>(), a["noise_study"]["gain_biased"].back().get<double>(),
          a["noise_study"]["expected_biased_gain"].get<double>());
  }
  if (s["acoustics"].is_object() && s["acoustics"].contains("nominal")) {
    std::printf("  acoustics believing the nominal URDF instead (same true robot, same seed):");
    for (const auto& f : s["acoustics"]["nominal"]["frequencies"])
      std::printf(" %g Hz %.2e;", f["frequency_hz"].get<double>(), f["relative_l2_error"].get<double>());
    std::printf("\n");
  }
  std::printf("report: %s\n", s["report"].get<std::string>().c_str());
}

}  // namespace

void add_run_verb(CLI::App& app, Commands& commands) {
  auto args = std::make_shared<RunArgs>();
  auto* run =
      app.add_subcommand("run", "the main job on the embedded simulated default: calibrate, (scan, acoustics), report");
  run->add_option("config", args->config, "YAML configuration (optional; defaults are built in)")
      ->check(CLI::ExistingFile);
  run->add_option("-o,--output", args->output, "output directory")->capture_default_str();
  run->add_option("--seed", args->seed,
                  "override the configuration's seed (default: the configuration's; 42 built in)");
  commands.on(run, [args, run]() {
    jobs::RunConfig cfg = args->config.empty() ? jobs::RunConfig{} : jobs::RunConfig::from_yaml(args->config);
    if (run->count("--seed")) cfg.seed = args->seed;
    auto s = jobs::run_main(cfg, args->output);
    print_run_summary(s);
    if (!s["reliable"].get<bool>()) {
      for (const auto& why : s["reliability_issues"]) std::printf("NOT RELIABLE: %s\n", why.get<std::string>().c_str());
      return exit_code::kUnreliable;
    }
    return exit_code::kOk;
  });
}
