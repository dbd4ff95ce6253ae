// `acoustic collect`: an acoustic campaign's measurements as one CSV (the
// collection itself is pipelines/campaign_data.hpp's).
#include "metrobot/jobs/acoustic_campaign.hpp"

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"

namespace metrobot::jobs {

using namespace metrobot::acoustics;

pipelines::CollectSummary run_acoustic_collect(const std::string& dir, const std::string& out) {
  if (out.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const CollectedMeasurements c = collect_acoustic_campaign(dir, "--journal");
  if (c.samples.empty()) throw InputError(dir, 0, "--journal", "the campaign has no measured waypoint yet");
  pipelines::CollectSummary s;
  s.journal = dir;
  s.output = out;
  s.measured = c.measured_waypoints.size();
  s.samples = c.samples.size();
  s.skipped = c.skipped;
  s.failed = c.failed.size();
  s.pending = c.pending.size();
  s.device = c.campaign["definition"]["options"]["device"];
  s.campaign_id = c.campaign["definition"].value("campaign_id", std::string());
  write_file_atomic(out, format_measurements_csv(c.samples));
  write_file_atomic(sidecar_path(out), s.to_json().dump(2) + "\n");
  return s;
}

}  // namespace metrobot::jobs
