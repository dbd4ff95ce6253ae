#include "metrobot/pipelines/campaign_data.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"
#include "metrobot/execution/journal.hpp"

namespace metrobot::pipelines {

namespace fs = std::filesystem;
using json = nlohmann::json;
using acoustics::parse_measurements_csv;

CampaignData read_campaign_data(const std::string& dir, const exec::StoreOptions& store) {
  CampaignData c;
  c.campaign = exec::read_campaign_record(dir, store);  // verified: format and definition hash
  std::vector<int> ids;
  for (const auto& w : c.campaign.at("definition").at("waypoints")) ids.push_back(w.at("id").get<int>());
  const auto state = exec::replay(exec::Journal::read(dir), ids);
  for (const auto& m : state.measured) {
    MeasuredWaypointData wd{m.waypoint, {}};
    for (const auto& [rel, sha] : m.files) {
      const std::string p = (fs::path(dir) / rel).string();
      if (!fs::exists(p)) throw InputError(p, 0, "", fmt::format("data file of waypoint {} is missing", m.waypoint));
      std::string text = read_text_file(p);
      if (sha256_hex(text) != sha)
        throw InputError(p, 0, "sha256",
                         fmt::format("data file of waypoint {} does not match its journal checksum", m.waypoint));
      wd.files.push_back({p, std::move(text)});
    }
    c.measured.push_back(std::move(wd));
  }
  c.skipped = state.skipped;
  c.failed = state.failed;
  c.pending = state.pending;
  return c;
}

CollectedMeasurements collect_acoustic_campaign(const std::string& dir, const std::string& field) {
  exec::StoreOptions store;
  store.accepted_formats = {"metrobot-campaign/1"};
  store.field = field;
  CampaignData d = read_campaign_data(dir, store);
  const json& device = d.campaign.at("definition")["options"]["device"];
  const std::string type = device.value("type", std::string());
  if (type != "microphone" && type != "soundcard")
    throw InputError(exec::campaign_record_path(dir), 0, "device.type",
                     "not an acoustic campaign (device type is neither microphone nor soundcard)", type);
  CollectedMeasurements c;
  for (const auto& m : d.measured) {
    c.measured_waypoints.push_back(m.waypoint);
    for (const auto& f : m.files)  // a sound card also keeps its recordings (wp_NNNNN.wav)
      if (fs::path(f.path).extension() == ".csv")
        for (auto& s : parse_measurements_csv(f.text, f.path)) c.samples.push_back(s);
  }
  c.campaign = std::move(d.campaign);
  c.skipped = std::move(d.skipped);
  c.failed = std::move(d.failed);
  c.pending = std::move(d.pending);
  return c;
}

}  // namespace metrobot::pipelines
