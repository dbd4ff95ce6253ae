#pragma once
// A campaign's measured data as its journal vouches for it: campaign.json
// (format and definition hash checked by the campaign store), the journal
// replayed over the definition's waypoints, and every measured waypoint's
// data files read back and checked against the SHA-256 the journal recorded.
// What `acoustic collect` and `characterize` read; nothing here knows what
// the files hold.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/execution/campaign_store.hpp"

namespace metrobot::pipelines {

struct CampaignDataFile {
  std::string path;  ///< absolute or relative to the caller's directory, as DIR/rel
  std::string text;  ///< the file's bytes, checked against the journal's SHA-256
};
struct MeasuredWaypointData {
  int waypoint = 0;
  std::vector<CampaignDataFile> files;
};
struct CampaignData {
  nlohmann::json campaign;                     ///< campaign.json as stored (verified)
  std::vector<MeasuredWaypointData> measured;  ///< journal order
  std::vector<std::pair<int, std::string>> skipped, failed;
  std::vector<int> pending;
};

/// InputError naming the file when campaign.json is missing or corrupt (the
/// store's messages, `store.field` naming DIR), a data file is missing
/// ("data file of waypoint N is missing") or altered (field sha256).
CampaignData read_campaign_data(const std::string& dir, const exec::StoreOptions& store);

/// Measurements of a finished (or partial) acoustic campaign.
struct CollectedMeasurements {
  std::vector<acoustics::PressureSample> samples;  ///< waypoint order, then frequency
  std::vector<int> measured_waypoints;
  std::vector<std::pair<int, std::string>> skipped, failed;
  std::vector<int> pending;
  nlohmann::json campaign;  ///< the recorded definition (config, device section)
};
/// The campaign's data files read as pressure rows: InputError naming the
/// file when one is missing, altered or malformed, or naming device.type
/// when the campaign's device is not a microphone; `field` names DIR.
CollectedMeasurements collect_acoustic_campaign(const std::string& journal_dir, const std::string& field = "journal");

}  // namespace metrobot::pipelines
