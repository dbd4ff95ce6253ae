// `metrobot scan evaluate|reconstruct|run`: quality of a reconstruction
// against a reference mesh; registration and fusion of depth frames; simulated
// scan campaigns (hand-eye, views, reconstruction, metrics).
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "metrobot/core/exit_codes.hpp"
#include "metrobot/execution/runner.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/jobs/scan_evaluate.hpp"
#include "metrobot/jobs/scan_jobs.hpp"

using namespace metrobot;

namespace {

void add_scan_evaluate(CLI::App& parent, Commands& commands) {
  auto job = std::make_shared<jobs::ScanEvaluateJob>();
  auto* ev = parent.add_subcommand("evaluate",
                                   "quality of a reconstruction against a reference mesh (accuracy, "
                                   "completeness, Chamfer, F-score, Hausdorff 95), absolute and aligned");
  ev->add_option("--reconstruction", job->reconstruction, "PLY point cloud or mesh, robot base frame, m")->required();
  ev->add_option(
        "--reference", job->reference,
        "reference mesh (.ply .stl .obj ...) or bunny | box:SX,SY,SZ | cylinder:R,H | sphere:R | composite[:L]")
      ->required();
  ev->add_option("--reference-pose", job->reference_pose, std::string("T_base_object: ") + jobs::kPoseArgHelp);
  auto* sc = ev->add_option("--scale", job->scale, "uniform scale of the reference about its origin (default: none)");
  auto* sz = ev->add_option("--size-m", job->size_m,
                            "scale the reference so that its largest extent is this, m (default: none)");
  sc->excludes(sz);
  ev->add_option("--views", job->views,
                 "camera poses T_base_camera for the observability mask: CSV x,y,z,qx,qy,qz,qw or JSON list of 4x4");
  ev->add_option("--camera", job->camera, "camera model of the views: d435 | d405")->capture_default_str();
  ev->add_option("--samples", job->samples, "reference surface samples")->capture_default_str();
  ev->add_option("--seed", job->seed, "sampling seed")->capture_default_str();
  ev->add_option("--align-max-distance", job->align_max_distance_m,
                 "ICP correspondence distance for the aligned metrics, m")
      ->capture_default_str();
  auto no_align_flag = std::make_shared<bool>(false);
  ev->add_flag("--no-align", *no_align_flag, "absolute metrics only");
  ev->add_option("--output", job->output, "JSON report");
  commands.on(ev, [job, no_align_flag]() {
    job->align = !*no_align_flag;
    const auto summary = jobs::run_scan_evaluate(*job);
    std::fputs(summary.brief_report().c_str(), stdout);
    if (!job->output.empty()) std::printf("wrote %s\n", job->output.c_str());
    return 0;
  });
}

void add_scan_reconstruct(CLI::App& parent, Commands& commands) {
  auto job = std::make_shared<jobs::ScanReconstructJob>();
  auto* rc =
      parent.add_subcommand("reconstruct", "register and fuse a directory of depth frames into a mesh (robot frame)");
  rc->add_option("--frames", job->frames, "directory of frame_NNNNNN.json + .depth.f32")->required();
  rc->add_option("--output", job->output, "output directory: mesh.ply, cloud.ply, poses.csv, reconstruction.json")
      ->required();
  rc->add_option("--handeye", job->handeye,
                 "hand-eye JSON with T_flange_camera, or 'identity' (default: the handeye.json `scan run` wrote for "
                 "FRAMES = OUT/campaign/data, else FRAMES/handeye.json; none found: exit 2)");
  rc->add_option("--method", job->method, "none | sequential | pose-graph")->capture_default_str();
  rc->add_option("--reference", job->reference, "reference object (bunny, sphere:R, mesh file) for the object pose");
  rc->add_option("--reference-pose", job->reference_pose,
                 std::string("start of the object-pose ICP, T_base_object: ") + jobs::kPoseArgHelp +
                     "; without it the reference is found by "
                     "global registration (FPFH + RANSAC), then ICP");
  commands.on(rc, [job]() {
    jobs::ScanReconstructSummary summary;
    try {
      summary = jobs::reconstruct_frames(*job, exec::install_stop_signal_handlers());
    } catch (const scan::StopRequested&) {
      std::printf("stopped before the end of the reconstruction: nothing written; run the same command again\n");
      return exit_code::kPaused;
    }
    std::printf("%s\nwrote %s/{mesh.ply, cloud.ply, poses.csv, reconstruction.json}\n", summary.brief_report.c_str(),
                job->output.c_str());
    return 0;
  });
}

void add_scan_run(CLI::App& parent, Commands& commands) {
  auto config = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  auto* run = parent.add_subcommand("run", "simulated scan campaign: hand-eye, ring of views, reconstruction, metrics");
  run->add_option("config", *config, "scan YAML (see examples/scan-bunny.yaml)")->required();
  run->add_option("--output", *output, "output directory")->required();
  commands.on(run, [config, output]() {
    const auto cfg = jobs::ScanRunConfig::from_yaml(*config);
    const auto s = jobs::run_scan(cfg, *output, exec::install_stop_signal_handlers());
    std::fputs(s.brief_report().c_str(), stdout);
    if (s.paused) return pipelines::kCampaignPaused;
    std::printf("wrote %s/{mesh.ply, cloud.ply, poses.csv, report.json, report.html, config.json, campaign/}\n",
                output->c_str());
    if (!s.reliable()) {
      for (const auto& issue : s.reliability_issues) std::fprintf(stderr, "metrobot: warning: %s\n", issue.c_str());
      return exit_code::kUnreliable;
    }
    return 0;
  });
}

}  // namespace

void add_scan_verb(CLI::App& app, Commands& commands) {
  auto* scan = app.add_subcommand("scan", "geometric scan: simulated depth camera, reconstruction, quality metrics");
  scan->require_subcommand(1);
  add_scan_evaluate(*scan, commands);
  add_scan_reconstruct(*scan, commands);
  add_scan_run(*scan, commands);
}
