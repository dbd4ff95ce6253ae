// The optical tracker as a measurement device (device type `natnet`, natnet_device.hpp).
#include "metrobot/devices/natnet_device.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

#include <fmt/format.h>

#include "device_options.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "tracker_file.hpp"

namespace metrobot::dev {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

/// Branch and bound over the layout markers: each takes an unused point
/// consistent with every marker assigned before it, or none.
struct Matcher {
  const std::vector<Vec3>& layout;
  const std::vector<Vec3>& points;
  double tol;
  std::vector<int> current, best;
  std::vector<bool> used;
  int best_count = 0;
  double best_sse = std::numeric_limits<double>::infinity();

  void search(size_t i, int count, double sse) {
    const int remaining = static_cast<int>(layout.size() - i);
    if (count + remaining < best_count || (count + remaining == best_count && sse >= best_sse)) return;
    if (i == layout.size()) {
      best_count = count;
      best_sse = sse;
      best = current;
      return;
    }
    for (size_t j = 0; j < points.size(); ++j) {
      if (used[j]) continue;
      double add = 0;
      bool ok = true;
      for (size_t k = 0; k < i && ok; ++k) {
        if (current[k] < 0) continue;
        const double e = (points[j] - points[size_t(current[k])]).norm() - (layout[i] - layout[k]).norm();
        ok = std::abs(e) <= tol;
        add += e * e;
      }
      if (!ok) continue;
      used[j] = true;
      current[i] = static_cast<int>(j);
      search(i + 1, count + 1, sse + add);
      used[j] = false;
    }
    current[i] = -1;
    search(i + 1, count, sse);
  }
};

struct Accumulated {
  std::vector<std::vector<Vec3>> seen;  ///< per layout marker, its positions over the frames
};

class NatNetDevice final : public exec::MeasurementDevice {
 public:
  explicit NatNetDevice(NatNetDeviceOptions o) : o_(std::move(o)), client_(o_.tracker) {
    if (o_.rigid_body > 0) body_correspondence();
  }
  std::string name() const override { return client_.where(); }
  double settle_time_s() const override { return o_.settle_time_s; }

  /// Before the arm moves: frames arrive and the tool is in them.
  bool check_ready(std::string* why) override {
    std::vector<NatNetFrame> frames;
    std::string w;
    if (!client_.next_frames(1, o_.tracker.frame_timeout_s + 0.5, frames, w)) {
      if (why) *why = w;
      return false;
    }
    Accumulated acc{std::vector<std::vector<Vec3>>(o_.layout.size())};
    accumulate(frames.front(), acc);
    int seen = 0;
    for (const auto& p : acc.seen) seen += !p.empty();
    if (seen >= 3) return true;
    if (why)
      *why = fmt::format("{} streams, but only {} of the tool's {} markers are seen ({}): bring the tool into view",
                         client_.where(), seen, o_.layout.size(),
                         o_.rigid_body > 0 ? fmt::format("rigid body {}", o_.rigid_body) : "unlabelled markers");
    return false;
  }

  exec::MeasurementReply measure(const exec::MeasurementRequest& req) override {
    exec::MeasurementReply r;
    r.status = exec::MeasureStatus::Failed;
    std::vector<NatNetFrame> frames;
    std::string why;
    if (!client_.next_frames(o_.frames, o_.tracker.frame_timeout_s + 0.1 * o_.frames, frames, why)) {
      r.status = exec::MeasureStatus::Lost;  // silent or garbage: the campaign pauses rather than visit every waypoint
      r.message = why;
      return r;
    }
    Accumulated acc{std::vector<std::vector<Vec3>>(o_.layout.size())};
    for (const auto& f : frames) accumulate(f, acc);
    std::vector<detail::TrackedMarker> markers;
    for (const auto& p : acc.seen)
      markers.push_back(
          detail::tracked_marker(p, !p.empty() && double(p.size()) >= o_.min_visible_fraction * double(frames.size())));
    return detail::tracker_reply(
        req, markers, {{"frames", frames.size()}, {"first_frame", frames.front().frame_number}},
        fmt::format(" in at least {:g} % of {} frames", 100 * o_.min_visible_fraction, frames.size()));
  }

 private:
  /// Which marker of the rigid body's definition is which layout marker.
  void body_correspondence() {
    std::string field, why;
    if (!natnet_body_correspondence(client_.models(), o_, client_.where(), body_to_layout_, field, why))
      throw InputError("", 0, field, why, field == "device.markers" ? o_.markers : std::to_string(o_.rigid_body));
  }

  void accumulate(const NatNetFrame& f, Accumulated& acc) const {
    if (o_.rigid_body > 0) {
      for (const auto& m : f.labeled_markers) {
        if (m.model_id() != o_.rigid_body || m.occluded()) continue;
        const int k = m.marker_id() - 1;
        if (k >= 0 && k < static_cast<int>(body_to_layout_.size()))
          acc.seen[size_t(body_to_layout_[size_t(k)])].push_back(m.position);
      }
      return;
    }
    std::vector<Vec3> pts;
    for (const auto& m : f.labeled_markers)
      if (m.model_id() == 0 && !m.occluded()) pts.push_back(m.position);
    if (pts.empty()) pts = f.other_markers;
    const std::vector<int> match = match_markers_by_distance(o_.layout, pts, o_.match_tolerance_m);
    for (size_t i = 0; i < match.size(); ++i)
      if (match[i] >= 0) acc.seen[i].push_back(pts[size_t(match[i])]);
  }

  NatNetDeviceOptions o_;
  NatNetClient client_;
  std::vector<int> body_to_layout_;  ///< body marker k -> layout index
};

}  // namespace

std::vector<int> match_markers_by_distance(const std::vector<Vec3>& layout, const std::vector<Vec3>& points,
                                           double tolerance_m) {
  Matcher m{layout, points, tolerance_m, std::vector<int>(layout.size(), -1), {}, std::vector<bool>(points.size())};
  m.search(0, 0, 0.0);
  if (m.best_count < 3) return {};
  return m.best;
}

bool natnet_body_correspondence(const NatNetModels& models, const NatNetDeviceOptions& o, const std::string& where,
                                std::vector<int>& body_to_layout, std::string& field, std::string& why) {
  const NatNetRigidBodyDef* body = models.rigid_body(o.rigid_body);
  if (!body) {
    std::string ids;
    for (const auto& b : models.rigid_bodies) ids += fmt::format("{}{} ({})", ids.empty() ? "" : ", ", b.id, b.name);
    field = "device.rigid_body";
    why = fmt::format("{} streams no rigid body {} (it has: {})", where, o.rigid_body, ids.empty() ? "none" : ids);
    return false;
  }
  std::vector<Vec3> offsets;
  for (const auto& m : body->markers) offsets.push_back(m.offset);
  const std::vector<int> match = match_markers_by_distance(o.layout, offsets, o.match_tolerance_m);
  int matched = 0;
  for (int j : match) matched += j >= 0;
  if (offsets.size() != o.layout.size() || matched != static_cast<int>(o.layout.size())) {
    field = "device.markers";
    why = fmt::format(
        "rigid body {} ({}) of {} has {} markers, {} of which match the {} of the layout within {} m: define the "
        "rigid body from the tool's markers, or fix the layout",
        body->id, body->name, where, offsets.size(), matched, o.layout.size(), o.match_tolerance_m);
    return false;
  }
  body_to_layout.assign(offsets.size(), -1);
  for (size_t i = 0; i < match.size(); ++i) body_to_layout[size_t(match[i])] = static_cast<int>(i);
  return true;
}

template <class A>
void NatNetDeviceOptions::serialize(A& a) {
  tracker.serialize(a);  // type: natnet, and where the tracker streams
  a("markers", markers, "the tool's marker layout YAML (key markers, tool-link frame, m; required)");
  a("rigid_body", rigid_body, "Motive's streaming id of the tool's rigid body; 0: unlabelled markers");
  a("frames", frames, "frames averaged per configuration");
  a("min_visible_fraction", min_visible_fraction, "a marker seen in fewer of the frames is NaN");
  a("match_tolerance_m", match_tolerance_m, "layout distances against the tracker's, m");
  a("settle_time_s", settle_time_s, "wait after the arm stops, s");
}

NatNetDeviceOptions NatNetDeviceOptions::from_json(const json& j, const std::string& src) {
  NatNetDeviceOptions o = detail::read_options<NatNetDeviceOptions>(j, "device", src, "the NatNet tracker");
  try {
    o.tracker.validate();
  } catch (const InputError& e) {
    std::string f = e.field();
    if (f.rfind("tracker.", 0) == 0) f = "device." + f.substr(8);
    throw InputError(src, 0, f, e.message(), e.value());
  }
  if (o.markers.empty())
    throw InputError(src, 0, "device.markers", "the tool's marker layout YAML is required (tool-link frame, m)");
  fs::path p = o.markers;
  if (p.is_relative() && !src.empty()) p = fs::path(src).parent_path() / p;
  o.markers_path = p.lexically_normal().string();
  if (!fs::exists(o.markers_path)) throw InputError(src, 0, "device.markers", "no such file", o.markers);
  o.layout = read_point_list_yaml(o.markers_path, "markers");
  if (o.layout.size() < 3)
    throw InputError(o.markers_path, 0, "markers", "at least three markers are needed to tell them apart");
  if (o.rigid_body < 0) throw InputError(src, 0, "device.rigid_body", "a streaming id >= 1, or 0 for unlabelled");
  if (o.frames < 1 || o.frames > 1024) throw InputError(src, 0, "device.frames", "must be in [1, 1024]");
  if (!(o.min_visible_fraction > 0 && o.min_visible_fraction <= 1))
    throw InputError(src, 0, "device.min_visible_fraction", "must be in (0, 1]");
  if (!(std::isfinite(o.match_tolerance_m) && o.match_tolerance_m > 0))
    throw InputError(src, 0, "device.match_tolerance_m", "must be > 0 (m)");
  if (!(std::isfinite(o.settle_time_s) && o.settle_time_s >= 0))
    throw InputError(src, 0, "device.settle_time_s", "must be >= 0 (s)");
  return o;
}

json NatNetDeviceOptions::to_json() const { return config::write_json_config(*this); }

std::unique_ptr<exec::MeasurementDevice> make_natnet_device(const NatNetDeviceOptions& o) {
  return std::make_unique<NatNetDevice>(o);
}

}  // namespace metrobot::dev
