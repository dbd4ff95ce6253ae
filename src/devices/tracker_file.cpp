// The tracker devices' measurement file (tracker_file.hpp).
#include "tracker_file.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "metrobot/core/files.hpp"
#include "metrobot/core/hash.hpp"

namespace metrobot::dev::detail {

TrackedMarker tracked_marker(const std::vector<Vec3>& positions, bool seen) {
  TrackedMarker m;
  m.frames = positions.size();
  if (!seen || positions.empty()) return m;
  m.mean = Vec3::Zero();
  for (const auto& x : positions) m.mean += x;
  m.mean /= double(positions.size());
  double s = 0;
  for (const auto& x : positions) s += (x - m.mean).squaredNorm();
  m.spread_m = std::sqrt(s / double(positions.size()));
  return m;
}

exec::MeasurementReply tracker_reply(const exec::MeasurementRequest& req, const std::vector<TrackedMarker>& markers,
                                     nlohmann::json metadata, const std::string& not_seen) {
  exec::MeasurementReply r;
  r.status = exec::MeasureStatus::Failed;
  std::string csv = "marker,x,y,z,spread_m,frames\n";
  int seen = 0;
  double max_spread = 0;
  for (size_t i = 0; i < markers.size(); ++i) {
    const TrackedMarker& m = markers[i];
    if (m.seen()) ++seen, max_spread = std::max(max_spread, m.spread_m);
    csv += fmt::format("{},{:.9g},{:.9g},{:.9g},{:.6g},{}\n", i + 1, m.mean.x(), m.mean.y(), m.mean.z(), m.spread_m,
                       m.frames);
  }
  if (seen < 3) {  // nothing to identify from: retried, then failed (never a "measured" row of NaN)
    r.message = fmt::format("the tool is not seen: {} of its {} markers{}", seen, markers.size(), not_seen);
    return r;
  }
  const std::string file = fmt::format("wp_{:05d}.csv", req.waypoint_id);
  try {
    write_file_atomic((std::filesystem::path(req.data_dir) / file).string(), csv);
  } catch (const std::exception& e) {
    r.message = e.what();
    return r;
  }
  r.status = exec::MeasureStatus::Ok;
  r.files.push_back({file, sha256_hex(csv)});
  metadata["markers_seen"] = seen;
  metadata["max_spread_m"] = max_spread;
  r.metadata = std::move(metadata);
  return r;
}

}  // namespace metrobot::dev::detail
