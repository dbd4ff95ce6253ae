#pragma once
// The optical tracker as a campaign's measurement device (device type
// `natnet`, issue 13.2): at each waypoint, once the arm has settled, it
// averages `frames` NatNet frames (natnet_client.hpp) of the tool's markers
// and writes them in the tool's marker layout order:
//   device:
//     type: natnet
//     server_address: 192.168.1.20   # and every other NatNetOptions key
//     markers: tool-markers.yaml     # the tool's layout (key `markers`, tool-link frame, m)
//     rigid_body: 1                  # Motive's streaming id of the tool; 0: unlabelled markers
//     frames: 10                     # averaged per configuration
//     min_visible_fraction: 0.5      # a marker seen in fewer frames is NaN (occluded)
//     match_tolerance_m: 0.003       # layout distances vs the tracker's
//     settle_time_s: 0.5
// Which tracked marker is which layout marker is found from distances, never
// assumed: with `rigid_body`, the rigid body's definition (its marker
// offsets, read when connecting) is matched once to the layout, and the
// labelled markers of that body are read through that correspondence
// (occluded ones are not seen); with `rigid_body: 0`, each frame's
// unlabelled markers are matched to the layout. data/wp_NNNNN.csv has one
// row per layout marker: marker,x,y,z,spread_m,frames (tracker frame, m;
// spread the rms distance of the frames' positions to their mean; NaN when
// the marker was not seen in enough frames). Fewer than three markers seen
// is a Failed measurement (retried, then failed: never a "measured" row of
// NaN); a tracker that stops sending or sends garbage is Lost (the runner
// pauses the campaign, the waypoint stays pending). A rigid body that is not
// there, or whose markers do not match the layout, is an InputError when the
// device is made; no frames, or fewer than three markers in view, fails
// check_ready(): both before the arm moves.
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "metrobot/core/geometry.hpp"
#include "metrobot/devices/natnet_client.hpp"
#include "metrobot/execution/device.hpp"

namespace metrobot::dev {

struct NatNetDeviceOptions {
  NatNetOptions tracker;
  std::string markers;       ///< the layout YAML as written (relative to the config)
  std::vector<Vec3> layout;  ///< read from it (tool-link frame, m)
  int rigid_body = 1;
  int frames = 10;
  double min_visible_fraction = 0.5;
  double match_tolerance_m = 0.003;
  double settle_time_s = 0.5;

  template <class A>
  void serialize(A& a);
  /// From the raw `device:` section; the layout file resolved against the
  /// config's directory and read. InputError naming device.<key>.
  static NatNetDeviceOptions from_json(const nlohmann::json& section, const std::string& config_path);
  nlohmann::json to_json() const;
  /// The layout file's path as from_json resolved it.
  std::string markers_path;
};

/// Assigns `points` to the `layout` by their mutual distances: result[i] is
/// the index of the point that is layout marker i, or -1. The assignment
/// with the most markers whose every pairwise distance agrees with the
/// layout's within `tolerance_m`, the smallest squared disagreement among
/// those; empty when fewer than 3 markers can be matched.
std::vector<int> match_markers_by_distance(const std::vector<Vec3>& layout, const std::vector<Vec3>& points,
                                           double tolerance_m);

/// With `rigid_body`: which marker of that body's definition is which layout
/// marker (body_to_layout[k] = layout index); false with the field and why
/// when the body is not streamed or its markers do not match the layout.
bool natnet_body_correspondence(const NatNetModels& models, const NatNetDeviceOptions& options,
                                const std::string& where, std::vector<int>& body_to_layout, std::string& field,
                                std::string& why);

/// Connects to the tracker and checks the rigid body (InputError, see above).
std::unique_ptr<exec::MeasurementDevice> make_natnet_device(const NatNetDeviceOptions& options);

}  // namespace metrobot::dev
