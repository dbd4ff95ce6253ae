// `acoustic campaign`: the campaign config read, the stages wired
// (pipelines/acoustic_campaign.hpp), the outputs written.
#include "metrobot/jobs/acoustic_report.hpp"

#include <chrono>
#include <filesystem>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "acoustic_flags.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/devices/microphone_device.hpp"
#include "metrobot/jobs/acoustic_campaign.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/pipelines/acoustic_campaign_results.hpp"
#include "metrobot/pipelines/acoustic_report.hpp"

namespace metrobot::jobs {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace metrobot::acoustics;

namespace {

/// The cell and the acoustic_mesh trajectory of the campaign YAML.
pipelines::AcousticTrajectory read_trajectory(const std::string& config, plan::Environment& env) {
  YAML::Node root = load_yaml_file(config);
  if (YAML::Node c = root["cell"]) {
    fs::path cp = c.as<std::string>();
    if (cp.is_relative()) cp = fs::path(config).parent_path() / cp;
    env = plan::Environment::from_yaml_file(cp.string());
  }
  if (!root["trajectory"] || root["trajectory"]["type"].as<std::string>("") != "acoustic_mesh")
    throw InputError(config, root["trajectory"] ? root["trajectory"].Mark().line + 1 : 1, "trajectory.type",
                     "an acoustic campaign needs trajectory type acoustic_mesh");
  return acoustic_trajectory(root["trajectory"], config, env);
}

}  // namespace

AcousticCampaignResult run_acoustic_campaign(const AcousticCampaignJob& job) {
  if (job.config.empty()) throw InputError("", 0, "CONFIG", "a campaign YAML is required");
  if (job.output.empty()) throw InputError("", 0, "--output", "an output directory is required");
  pipelines::AcousticSetupOptions so;
  so.circle_radius_m = job.circle_radius_m;
  so.circle_points = job.circle_points;
  so.source_radius_m = job.source_radius_m;
  acoustic_flags::run([&] {
    so.method = reconstruction_method_from_string(job.method);
    so.regularisation = parse_regularisation(job.regularisation);
    so.validate();
  });
  plan::Environment env;  // everything the report needs from the config, read before the campaign runs
  const pipelines::AcousticTrajectory traj = read_trajectory(job.config, env);
  if (env.studied.defined) so.studied_size_m = env.studied.size;
  const pipelines::AcousticSetup setup = acoustic_setup(traj.mesh, traj.elements, so);

  AcousticCampaignResult r;
  pipelines::AcousticCampaignSummary& s = r.summary;
  s.config = job.config;
  s.output = job.output;
  const fs::path out = job.output;
  s.journal = (out / "journal").string();
  const auto t0 = std::chrono::steady_clock::now();
  const bool resuming = fs::exists(out / "journal" / "campaign.json");
  if (resuming)
    spdlog::info("acoustic campaign: resuming {}", s.journal);
  else
    spdlog::info("acoustic campaign: {} points on the measurement mesh", setup.points.size());
  const pipelines::CampaignRunSummary cr =
      resuming ? campaign_resume(s.journal, job.stop_flag) : campaign_run(job.config, s.journal, job.stop_flag);
  s.campaign_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.exit_status = cr.exit_status;
  if (cr.exit_status != pipelines::kCampaignFinished && cr.exit_status != pipelines::kCampaignFinishedFailed) {
    s.status = cr.status;
    return r;
  }
  const CollectedMeasurements col = collect_acoustic_campaign(s.journal, "--journal");
  if (col.samples.empty()) throw InputError(s.journal, 0, "--journal", "no point of the mesh could be measured");
  const dev::MicrophoneDeviceOptions dev =
      dev::MicrophoneDeviceOptions::from_json(col.campaign["definition"]["options"]["device"], job.config);
  const auto sources = parse_source_spec(dev.source, "device.source");
  FieldReconstructorOptions fopt;
  fopt.reconstruction = setup.reconstruction;
  fopt.reconstruction.medium = dev.medium;
  fopt.reconstruction.validate();

  const auto fits = pipelines::reconstruct_per_frequency(col.samples, fopt, setup.circle_m);
  const auto scores = pipelines::score_against_sources(fits, sources, dev.medium, setup.circle_m);
  s.measured = col.measured_waypoints.size();
  s.skipped = col.skipped.size();
  s.failed = col.failed.size();
  s.circle_radius_m = job.circle_radius_m;
  s.device = dev.to_json();
  pipelines::add_fit_results(s, setup, fits, scores, job.method, "--circle-radius");
  pipelines::AcousticCampaignFacts facts{
      s.measured, s.skipped,      s.failed,           s.campaign_time_s, traj.summary.contains("sphere"),
      dev.source, dev.microphone, job.circle_radius_m};
  r.html = pipelines::acoustic_campaign_section(traj.mesh, traj.elements, setup, col.samples, fits, scores, facts);
  OutputSet os(out.string());
  os.add("measurements.csv", format_measurements_csv(col.samples));
  os.add("prediction.csv", format_measurements_csv(pipelines::prediction_rows(setup, fits)));
  os.add("report.html", pipelines::acoustic_campaign_page(r.html, s.reliability_issues));
  os.add("summary.json", s.to_json().dump(2) + "\n");
  os.commit();
  return r;
}

}  // namespace metrobot::jobs
