// `metrobot acoustic collect` (measurements of an acoustic campaign) and
// `metrobot acoustic mesh offset` (conformal meshes around an object), added
// under the `acoustic` group created by cmd_acoustic.cpp.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/acoustic_offset.hpp"
#include "metrobot/jobs/acoustic_report.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"

using namespace metrobot;

std::vector<CommandHook> add_acoustic_campaign_commands(CLI::App& app) {
  std::vector<CommandHook> hooks;
  CLI::App* ac = app.get_subcommand("acoustic");
  {
    auto dir = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    auto* c = ac->add_subcommand("collect", "measurements of an acoustic campaign (journal) as one CSV");
    c->add_option("--journal", *dir, "campaign directory (campaign run --journal DIR)")->required();
    c->add_option("--output", *out, "CSV x,y,z,frequency,re,im (sidecar .json: skipped points and reasons)")->required();
    hooks.push_back({c, [dir, out]() {
                       auto j = jobs::run_acoustic_collect(*dir, *out);
                       std::printf("collected %zu samples from %zu measured points (%zu skipped, %zu failed, %zu pending) "
                                   "-> %s\n",
                                   j["samples"].get<size_t>(), j["measured"].get<size_t>(), j["skipped"].size(),
                                   j["failed"].get<size_t>(), j["pending"].get<size_t>(), out->c_str());
                       return 0;
                     }});
  }
  {
    auto job = std::make_shared<jobs::AcousticCampaignJob>();
    auto* c = ac->add_subcommand("campaign",
                                 "microphone campaign on the runner, reconstruction, prediction and report (resumable)");
    c->add_option("config", job->config, "campaign YAML (trajectory acoustic_mesh, device microphone)")->required();
    c->add_option("--output", job->output, "directory: journal/, measurements.csv, prediction.csv, report.html")
        ->required();
    c->add_option("--method", job->method, "expansion | equivalent-sources")->capture_default_str();
    c->add_option("--regularisation", job->regularisation, "gcv | lcurve | none | fixed:LAMBDA")->capture_default_str();
    c->add_option("--circle-radius", job->circle_radius_m, "prediction circle radius about the mesh centre, m")
        ->capture_default_str();
    c->add_option("--circle-points", job->circle_points, "points on the circle")->capture_default_str();
    c->add_option("--source-radius", job->source_radius_m,
                  "radius holding the source, m (expansion order); default: from the cell's studied object");
    hooks.push_back({c, [job]() {
                       job->stop_flag = exec::install_stop_signal_handlers();
                       auto r = jobs::run_acoustic_campaign(*job);
                       const auto& s = r.summary;
                       if (!s.contains("frequencies")) {
                         const int code = s["exit_status"].get<int>();
                         if (code == jobs::kCampaignPaused)
                           std::printf("paused: resume with `metrobot acoustic campaign %s --output %s`\n",
                                       job->config.c_str(), job->output.c_str());
                         else
                           std::printf("campaign stopped (exit %d); resume with `metrobot acoustic campaign %s --output %s`\n",
                                       code, job->config.c_str(), job->output.c_str());
                         return code;
                       }
                       std::printf("acoustic campaign: %zu of %zu points measured (%zu unreachable, %zu failed) in %.1f s\n",
                                   s["measured"].get<size_t>(), s["points"].get<size_t>(), s["skipped"].get<size_t>(),
                                   s["failed"].get<size_t>(), s["campaign_time_s"].get<double>());
                       for (const auto& f : s["frequencies"])
                         std::printf("  %8.1f Hz: relative L2 error on the circle %.3e (lambda %.2e)\n",
                                     f["frequency_hz"].get<double>(), f["relative_l2_error"].get<double>(),
                                     f["lambda"].get<double>());
                       std::printf("report: %s/report.html\n", job->output.c_str());
                       if (!s["reliable"].get<bool>()) {
                         for (const auto& why : s["reliability_issues"])
                           std::printf("NOT RELIABLE: %s\n", why.get<std::string>().c_str());
                         return exit_code::kUnreliable;
                       }
                       return s["failed"].get<size_t>() > 0 ? jobs::kCampaignFinishedFailed : 0;
                     }});
  }
  {
    auto job = std::make_shared<jobs::AcousticMeshOffsetJob>();
    CLI::App* mesh = ac->get_subcommand("mesh");
    auto* o = mesh->add_subcommand("offset", "conformal measurement mesh at a distance from an object's surface");
    o->add_option("--object", job->object, "object surface mesh (.ply, .msh, .stl or .obj; m)")->required();
    o->add_option("--distance", job->distance_m, "stand-off from the object's surface, m")->required();
    o->add_option("--resolution", job->resolution_m, "target mean edge length, m")->required();
    o->add_option("--elements", job->elements, "P0 or P1 (measurement points file)")->capture_default_str();
    o->add_option("--smoothing", job->smoothing_iterations, "relax + re-project rounds")->capture_default_str();
    o->add_option("--output", job->output, "mesh file: .msh, .ply or .mesh")->required();
    hooks.push_back({o, [job]() {
                       auto j = jobs::run_acoustic_mesh_offset(*job);
                       std::printf("offset mesh at %g m: %zu vertices, %zu triangles, edge mean %.4f m, smallest angle "
                                   "%.1f deg, level-set error %.2g m; %zu %s points\nwrote %s, %s\n",
                                   j["distance_m"].get<double>(), j["vertices"].get<size_t>(),
                                   j["triangles"].get<size_t>(), j["edge_mean_m"].get<double>(),
                                   j["min_angle_deg"].get<double>(), j["max_level_error_m"].get<double>(),
                                   j["points"].get<size_t>(), j["elements"].get<std::string>().c_str(),
                                   j["mesh"].get<std::string>().c_str(), j["points_file"].get<std::string>().c_str());
                       return 0;
                     }});
  }
  return hooks;
}
