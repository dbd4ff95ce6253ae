// `metrobot scan reconstruct` and `metrobot scan run` (registration, fusion,
// simulated scan campaigns). Added under the `scan` subcommand that
// cmd_scan.cpp creates (created here if it does not exist yet); main() calls
// add_scan_run_commands after add_scan_commands.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/scan_jobs.hpp"

using namespace metrobot;

std::vector<CommandHook> add_scan_run_commands(CLI::App& app) {
  CLI::App* scan = nullptr;
  try {
    scan = app.get_subcommand("scan");
  } catch (const CLI::OptionNotFound&) {
    scan = nullptr;
  }
  if (!scan) {
    scan = app.add_subcommand("scan", "geometric scans: depth frames, registration, fusion, quality metrics");
    scan->require_subcommand(1);
  }
  std::vector<CommandHook> hooks;
  {
    auto job = std::make_shared<jobs::ScanReconstructJob>();
    auto* rc = scan->add_subcommand("reconstruct", "register and fuse a directory of depth frames into a mesh (robot frame)");
    rc->add_option("--frames", job->frames, "directory of frame_NNNNNN.json + .depth.f32")->required();
    rc->add_option("--output", job->output, "output directory: mesh.ply, cloud.ply, poses.csv, reconstruction.json")
        ->required();
    rc->add_option("--handeye", job->handeye, "hand-eye JSON with T_flange_camera, or 'identity' (default: the handeye.json `scan run` wrote for "
                   "FRAMES = OUT/campaign/data, else FRAMES/handeye.json; none found: exit 2)");
    rc->add_option("--method", job->method, "none | sequential | pose-graph")->capture_default_str();
    rc->add_option("--reference", job->reference, "reference object (bunny, sphere:R, mesh file) for the object pose");
    rc->add_option("--reference-pose", job->reference_pose, std::string("start of the object-pose ICP, ") + jobs::kPoseArgHelp + "; without it the reference is found by "
                   "global registration (FPFH + RANSAC), then ICP");
    CommandHook h;
    h.command = rc;
    h.run = [job]() {
      nlohmann::json j;
      try {
        j = jobs::run_scan_reconstruct(*job, exec::install_stop_signal_handlers());
      } catch (const scan::StopRequested&) {
        std::printf("stopped before the end of the reconstruction: nothing written; run the same command again\n");
        return exit_code::kPaused;
      }
      std::printf("%s\nwrote %s/{mesh.ply, cloud.ply, poses.csv, reconstruction.json}\n",
                  j["brief_report"].get<std::string>().c_str(), job->output.c_str());
      return 0;
    };
    hooks.push_back(h);
  }
  {
    auto config = std::make_shared<std::string>();
    auto output = std::make_shared<std::string>();
    auto* run = scan->add_subcommand("run", "simulated scan campaign: hand-eye, ring of views, reconstruction, metrics");
    run->add_option("config", *config, "scan YAML (see examples/scan-bunny.yaml)")->required();
    run->add_option("--output", *output, "output directory")->required();
    CommandHook h;
    h.command = run;
    h.run = [config, output]() {
      const auto cfg = jobs::ScanRunConfig::from_yaml(*config);
      const auto j = jobs::run_scan_campaign(cfg, *output, exec::install_stop_signal_handlers());
      if (j.value("paused", false)) {
        std::printf("paused after %d of the frames (%d remaining); run the same command again to resume\n",
                    j["campaign"]["measured"].get<int>(), j["campaign"]["remaining"].get<int>());
        return jobs::kCampaignPaused;
      }
      const auto& s = j["summary"];
      std::printf("%s\n", j["reconstruction"]["registration"]["brief_report"].get<std::string>().c_str());
      std::printf("hand-eye used: %.3f mm / %.3f mrad from the truth; seed %lu\n",
                  s["handeye_error_used_translation_m"].get<double>() * 1e3,
                  s["handeye_error_used_rotation_rad"].get<double>() * 1e3, j["seed"].get<unsigned long>());
      if (s.contains("handeye_error_model_equivalent_translation_m"))
        std::printf("  (%.3f mm / %.3f mrad from the truth the believed model can hold; its own error at the views "
                    "%.3f mm RMS)\n",
                    s["handeye_error_model_equivalent_translation_m"].get<double>() * 1e3,
                    s["handeye_error_model_equivalent_rotation_rad"].get<double>() * 1e3,
                    s["kinematic_model_error_rms_m"].get<double>() * 1e3);
      std::printf("robot frame, observed part: Chamfer %.3f mm, F@0.5mm %.3f, F@1mm %.3f, Hausdorff95 %.3f mm\n",
                  s["chamfer_m"].get<double>() * 1e3, s["fscore_0_5mm"].get<double>(), s["fscore_1mm"].get<double>(),
                  s["hausdorff95_m"].get<double>() * 1e3);
      std::printf("wrote %s/{mesh.ply, cloud.ply, poses.csv, report.json, report.html, config.json, campaign/}\n",
                  output->c_str());
      if (!j.value("reliable", true)) {
        for (const auto& issue : j["reliability_issues"])
          std::fprintf(stderr, "metrobot: warning: %s\n", issue.get<std::string>().c_str());
        return exit_code::kUnreliable;
      }
      return 0;
    };
    hooks.push_back(h);
  }
  return hooks;
}
