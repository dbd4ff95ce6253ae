#pragma once
// Private to the devices module: the measurement file both tracker devices
// write (natnet_device.hpp, tracker_device.hpp) and calibrate measure reads:
// data/wp_NNNNN.csv, one row per layout marker,
//   marker,x,y,z,spread_m,frames
// (tracker frame, m; the mean of the frames that saw it, the rms distance of
// those frames to it; NaN and the count when too few saw it).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/execution/device.hpp"

namespace metrobot::dev::detail {

struct TrackedMarker {
  Vec3 mean = Vec3::Constant(NAN);
  double spread_m = NAN;
  size_t frames = 0;  ///< frames that saw it
  bool seen() const { return std::isfinite(mean.x()); }
};

/// The mean and spread of one marker's positions over the frames (`seen`
/// false: NaN, with the count).
TrackedMarker tracked_marker(const std::vector<Vec3>& positions, bool seen);

/// Writes the file for `markers` atomically into the request's data folder:
/// an Ok reply listing it (with its hash) and `metadata` plus markers_seen
/// and max_spread_m; Failed saying why when fewer than three markers were
/// seen (`not_seen` says how) or the file could not be written.
exec::MeasurementReply tracker_reply(const exec::MeasurementRequest& req, const std::vector<TrackedMarker>& markers,
                                     nlohmann::json metadata, const std::string& not_seen);

}  // namespace metrobot::dev::detail
