// `metrobot scan ...` commands (see commands.hpp): scan evaluate (quality of a
// reconstruction against a reference mesh). `scan run` and `scan reconstruct`
// are added below, in the marked place.
#include "commands.hpp"
#include "metrobot/jobs/common.hpp"

#include <cstdio>
#include <memory>

#include "metrobot/jobs/scan_evaluate.hpp"

using namespace metrobot;

namespace {

CommandHook add_scan_evaluate(CLI::App& scan) {
  auto job = std::make_shared<jobs::ScanEvaluateJob>();
  auto* ev = scan.add_subcommand("evaluate", "quality of a reconstruction against a reference mesh (accuracy, "
                                             "completeness, Chamfer, F-score, Hausdorff 95), absolute and aligned");
  ev->add_option("--reconstruction", job->reconstruction, "PLY point cloud or mesh, robot base frame, m")->required();
  ev->add_option("--reference", job->reference,
                 "reference mesh (.ply .stl .obj ...) or bunny | box:SX,SY,SZ | cylinder:R,H | sphere:R | composite[:L]")
      ->required();
  ev->add_option("--reference-pose", job->reference_pose, std::string("T_base_object: ") + jobs::kPoseArgHelp);
  auto* sc = ev->add_option("--scale", job->scale, "uniform scale of the reference about its origin");
  auto* sz = ev->add_option("--size-m", job->size_m, "scale the reference so that its largest extent is this, m");
  sc->excludes(sz);
  ev->add_option("--views", job->views,
                 "camera poses T_base_camera for the observability mask: CSV x,y,z,qx,qy,qz,qw or JSON list of 4x4");
  ev->add_option("--camera", job->camera, "camera model of the views: d435 | d405")->capture_default_str();
  ev->add_option("--samples", job->samples, "reference surface samples")->capture_default_str();
  ev->add_option("--seed", job->seed, "sampling seed")->capture_default_str();
  ev->add_option("--align-max-distance", job->align_max_distance_m, "ICP correspondence distance for the aligned metrics, m")
      ->capture_default_str();
  auto no_align_flag = std::make_shared<bool>(false);
  ev->add_flag("--no-align", *no_align_flag, "absolute metrics only");
  ev->add_option("--output", job->output, "JSON report");
  CommandHook h;
  h.command = ev;
  h.run = [job, no_align_flag]() {
    job->align = !*no_align_flag;
    const auto j = jobs::run_scan_evaluate(*job);
    std::fputs(j["report"].get<std::string>().c_str(), stdout);
    if (!job->output.empty()) std::printf("wrote %s\n", job->output.c_str());
    return 0;
  };
  return h;
}

}  // namespace

std::vector<CommandHook> add_scan_commands(CLI::App& app) {
  auto* scan = app.add_subcommand("scan", "geometric scan: simulated depth camera, reconstruction, quality metrics");
  scan->require_subcommand(1);
  std::vector<CommandHook> hooks;
  hooks.push_back(add_scan_evaluate(*scan));
  // ---- `scan run` and `scan reconstruct` go here (one add_scan_<name>(*scan) each, as above).
  return hooks;
}
