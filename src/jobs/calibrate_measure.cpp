// `metrobot calibrate measure` (calibrate_measure.hpp).
#include "metrobot/jobs/calibrate_measure.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/jobs/campaign_jobs.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/pipelines/campaign_data.hpp"

namespace metrobot::jobs {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

struct MarkerRow {
  Vec3 p = Vec3::Constant(NAN);
  double spread = NAN;
};

/// A tracker device's wp_NNNNN.csv (natnet_device.hpp): marker,x,y,z,spread_m,frames.
std::vector<MarkerRow> parse_tracker_file(const std::string& text, const std::string& path) {
  std::vector<MarkerRow> rows;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    if (++n == 1) {
      if (line.rfind("marker,x,y,z", 0) != 0)
        throw InputError(path, 1, "", "not a tracker measurement (header marker,x,y,z,spread_m,frames)", line);
      continue;
    }
    if (line.empty()) continue;
    std::vector<double> v;
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
    if (v.size() != 6) throw InputError(path, n, "", "expected 6 cells (marker,x,y,z,spread_m,frames)", line);
    rows.push_back({Vec3(v[1], v[2], v[3]), v[4]});
  }
  return rows;
}

/// The joint state the driver reported when the arm stopped at each waypoint (the last one: a retry moves again).
std::map<int, Eigen::VectorXd> reached_joints(const std::string& journal_dir) {
  std::map<int, Eigen::VectorXd> q;
  for (const auto& e : exec::Journal::read(journal_dir)) {
    if (e.type != "reached" || !e.payload.contains("q_rad")) continue;
    const auto& a = e.payload["q_rad"];
    Eigen::VectorXd v(static_cast<int>(a.size()));
    for (size_t k = 0; k < a.size(); ++k) v[static_cast<int>(k)] = a[k].get<double>();
    q[e.waypoint] = v;
  }
  return q;
}

void assemble(const std::string& journal, CalibrateMeasureSummary& s, json& per_configuration) {
  exec::StoreOptions store;
  store.field = "--output";
  const pipelines::CampaignData data = pipelines::read_campaign_data(journal, store);
  s.configurations = static_cast<int>(data.campaign.at("definition").at("waypoints").size());
  const auto q = reached_joints(journal);
  std::vector<std::pair<int, calib::Observation>> obs;
  std::vector<double> spreads;
  for (const auto& m : data.measured) {
    if (m.files.empty() || !q.count(m.waypoint)) continue;
    const auto rows = parse_tracker_file(m.files.front().text, m.files.front().path);
    if (s.markers == 0) s.markers = static_cast<int>(rows.size());
    if (static_cast<int>(rows.size()) != s.markers)
      throw InputError(m.files.front().path, 0, "", fmt::format("{} markers, the others {}", rows.size(), s.markers));
    calib::Observation o;
    o.q = q.at(m.waypoint);
    int seen = 0;
    for (const auto& r : rows) {
      o.markers.push_back(r.p);
      if (std::isfinite(r.p.x())) {
        ++seen;
        spreads.push_back(r.spread);
      }
    }
    s.observations += seen;
    s.missing += s.markers - seen;
    obs.emplace_back(m.waypoint, std::move(o));
  }
  std::sort(obs.begin(), obs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<calib::Observation> ordered;
  for (auto& [w, o] : obs) {  // measure.json's list is the CSV's rows, in order
    per_configuration.push_back({{"waypoint", w}, {"markers_seen", o.observed_count()}});
    s.row_waypoints.push_back(w);
    ordered.push_back(std::move(o));
  }
  s.rows = static_cast<int>(ordered.size());
  if (!spreads.empty()) {
    std::sort(spreads.begin(), spreads.end());
    s.max_spread_m = spreads.back();
    s.median_spread_m = spreads[spreads.size() / 2];
  }
  if (ordered.empty()) return;  // nothing to identify from: the campaign's status says why (not exit 2: it moved)
  OutputSet out(s.output);
  out.add("measurements.csv",
          calib::format_measurements(ordered, static_cast<int>(ordered.front().q.size()), s.markers));
  json j = s.to_json();
  j["configurations_measured"] = per_configuration;
  out.add("measure.json", j.dump(2) + "\n");
  out.commit();
  s.written = true;
}

}  // namespace

json CalibrateMeasureSummary::to_json() const {
  return {{"configurations", configurations},
          {"rows", rows},
          {"markers", markers},
          {"observations", observations},
          {"missing", missing},
          {"max_spread_m", max_spread_m},
          {"median_spread_m", median_spread_m},
          {"campaign", campaign.to_json()},
          {"journal", campaign.journal_dir}};
}

std::string CalibrateMeasureSummary::brief_report() const {
  // The campaign's counts line; its hint (campaign resume) would not write measurements.csv.
  const std::string c = campaign.brief_report();
  std::string s = c.substr(0, c.find('\n') + 1);
  const std::string again =
      fmt::format("run the same command again (`metrobot calibrate measure {} --output {}`)", config, output);
  if (campaign.exit_status == pipelines::kCampaignPaused)
    return s + "paused: " + again + " to go on; measurements.csv is written once every configuration is done\n";
  if (!written) return s + "calibrate measure: no configuration was measured, nothing written; " + again + "\n";
  if (campaign.exit_status == pipelines::kCampaignFinishedFailed)
    s += "some configurations failed (left out of measurements.csv); " + again + " retries them\n";
  return s + fmt::format(
                 "calibrate measure: {} of {} configurations, {} markers each: {} observations, {} not seen; marker "
                 "spread over the frames: median {:.3f} mm, largest {:.3f} mm\n  -> {}\n",
                 rows, configurations, markers, observations, missing, 1e3 * median_spread_m, 1e3 * max_spread_m,
                 (fs::path(output) / "measurements.csv").string());
}

CalibrateMeasureSummary calibrate_measure(const std::string& config_path, const std::string& output_dir,
                                          const std::atomic<bool>* stop) {
  int device_line = 0;
  const pipelines::CampaignConfig cfg = read_campaign_config(config_path, &device_line);
  if (cfg.device_type != dev::DeviceType::NatNet && cfg.device_type != dev::DeviceType::Tracker)
    throw InputError(config_path, device_line, "device.type",
                     "calibrate measure needs a tracker device (type: natnet, or tracker: the simulated one)",
                     dev::to_string(cfg.device_type));
  CalibrateMeasureSummary s;
  s.output = output_dir;
  s.config = config_path;
  const std::string journal = (fs::path(output_dir) / "journal").string();
  s.campaign = campaign_run(config_path, journal, stop);
  if (s.campaign.exit_status == pipelines::kCampaignPaused) return s;
  json per_configuration = json::array();
  assemble(journal, s, per_configuration);
  if (!s.written && s.campaign.exit_status == pipelines::kCampaignFinished)
    s.campaign.exit_status = pipelines::kCampaignFinishedFailed;  // every configuration skipped: nothing to identify
  return s;
}

}  // namespace metrobot::jobs
