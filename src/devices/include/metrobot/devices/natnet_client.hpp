#pragma once
// OptiTrack NatNet client (issue 13 part 2): the tracker's rigid bodies and
// markers as Motive streams them, over NatNet's documented UDP packets,
// little-endian, no NaturalPoint library:
//  - every packet is uint16 message id, uint16 payload byte count, payload;
//    a datagram whose length is not 4 + the count is rejected;
//  - connect: NAT_CONNECT (0) from the command socket to the server's command
//    port (1510), answered by NAT_SERVERINFO (1): application name (256 bytes),
//    application version and NatNet version (4 bytes each), then from NatNet
//    3.0 on the host's high-resolution clock frequency (uint64), its data port
//    (uint16), multicast or not (uint8) and the multicast group (4 bytes);
//  - the NatNet version the server reports decides every layout below.
//    Read: 3.x and 4.x (3.0, 3.1, 4.0, 4.1 and later 4.x; 4.1 adds a byte
//    count after each section's count and each description's type, 4.2 a
//    rotation to the rigid-body description). Anything else (2.x, 5.x) is an
//    InputError naming "tracker" and what the server reported;
//  - model definitions: NAT_REQUEST_MODELDEF (4) -> NAT_MODELDEF (5): marker
//    sets, rigid bodies (name, id, parent, offset; from 3.0 their markers'
//    offsets and required active labels; from 4.0 the markers' names),
//    skeletons, force plates, devices, cameras; 4.1's assets are skipped by
//    their byte count;
//  - frames: NAT_FRAMEOFDATA (7): frame number, marker sets, the legacy
//    "other" markers, rigid bodies, skeletons, (4.1) assets (skipped by their
//    byte count), labelled markers, force plates, devices, then timecode,
//    timestamp, from 3.0 the camera mid-exposure, data-received and transmit
//    timestamps (host clock ticks), in 4.1 the precision timestamp, the frame
//    parameters and a 4-byte end-of-data tag. Every read is bounds-checked
//    and a frame must end exactly where its bytes do: a truncated or garbage
//    packet is rejected with the reason, counted, and never read past;
//  - addressing. Unicast (the default; Motive's "Transmission Type: Unicast"):
//    Motive sends each frame to the address and port the client's NAT_CONNECT
//    came from, i.e. the command socket, which NAT_KEEPALIVE (10) keeps
//    registered once a second; the client also listens on `data_port` of its
//    local address (an older server's unicast target) when that port is free.
//    Multicast: the data socket is bound to `multicast_group`:`data_port` and
//    joins the group on `local_address`. Only datagrams from the server's
//    address are read.
// Units and frames: Motive's, unconverted. Positions in metres when Motive
// streams in metres (docs/HARDWARE.md), in Motive's world frame with its up
// axis (Y up by default, Z up when Motive is set so); quaternions as Motive
// sends them (qx, qy, qz, qw). A receiver thread keeps the latest frames;
// `frame_timeout_s` without a good frame, or 5 bad packets in a row, is a
// link error naming the tracker and its address (cleared by the next good frame).
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace metrobot::dev {

/// A `tracker:` section: where Motive streams and how long to wait for it.
struct NatNetOptions {
  std::string server_address = "127.0.0.1";  ///< the PC running Motive (an IPv4 address)
  std::string local_address = "127.0.0.1";   ///< this PC's address on that network: every socket is bound to it
  int command_port = 1510;                   ///< Motive's command port (Streaming pane, Advanced)
  int data_port = 1511;                      ///< Motive's data port; 0: an ephemeral port (tests)
  std::string multicast_group = "239.255.42.99";
  bool multicast = false;        ///< false: Motive's transmission type is Unicast
  double connect_timeout_s = 2;  ///< NAT_CONNECT and NAT_REQUEST_MODELDEF wait this long for a reply
  double frame_timeout_s = 1;    ///< no good frame for this long: the link is in error
  void validate() const;         ///< InputError naming tracker.<field>
  template <class A>
  void serialize(A& a);
  static NatNetOptions from_json(const nlohmann::json& section, const std::string& config_path);
  nlohmann::json to_json() const;  ///< every field, with "type": "natnet"
};

/// major.minor.build.revision as NAT_SERVERINFO carries it.
struct NatNetVersion {
  int major = 0, minor = 0, build = 0, revision = 0;
  bool at_least(int ma, int mi) const { return major > ma || (major == ma && minor >= mi); }
  std::string text() const;  ///< "4.1.0.0"
};
/// The versions whose layouts the parsers read: 3.x and 4.x.
bool natnet_version_supported(const NatNetVersion& v);

struct NatNetServerInfo {
  std::string application;  ///< "Motive"
  NatNetVersion application_version, natnet_version;
  bool has_transport = false;  ///< the NatNet 3.0 fields below were sent
  std::uint64_t clock_hz = 0;  ///< host clock ticks per second (the frames' *_ticks)
  int data_port = -1;
  bool multicast = false;
  std::string multicast_group;  ///< dotted quad
};

struct NatNetRigidBodyMarkerDef {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< in the rigid body's frame, m
  int required_label = 0;                            ///< active marker label, 0 for passive markers
  std::string name;                                  ///< NatNet 4.0 and later
};
struct NatNetRigidBodyDef {
  std::string name;
  int id = 0, parent_id = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();              ///< from the parent, m
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  ///< NatNet 4.2 and later
  std::vector<NatNetRigidBodyMarkerDef> markers;                 ///< NatNet 3.0 and later
};
struct NatNetMarkerSetDef {
  std::string name;
  std::vector<std::string> marker_names;
};
struct NatNetSkeletonDef {
  std::string name;
  int id = 0;
  std::vector<NatNetRigidBodyDef> bones;
};
struct NatNetChannelDeviceDef {  ///< a force plate or another analog device
  int id = 0;
  std::string name, serial;  ///< a force plate has no name
  std::vector<std::string> channel_names;
};
struct NatNetCameraDef {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};
/// NAT_MODELDEF's datasets.
struct NatNetModels {
  std::vector<NatNetMarkerSetDef> marker_sets;
  std::vector<NatNetRigidBodyDef> rigid_bodies;
  std::vector<NatNetSkeletonDef> skeletons;
  std::vector<NatNetChannelDeviceDef> force_plates, devices;
  std::vector<NatNetCameraDef> cameras;
  int skipped = 0;  ///< datasets skipped by their byte count (4.1 assets, unknown types)
  const NatNetRigidBodyDef* rigid_body(int id) const;  ///< nullptr when absent
};

/// A labelled marker (or, with model id 0, an unlabelled one with its point-cloud id).
struct NatNetMarker {
  std::uint32_t id = 0;  ///< model (asset) id in the high 16 bits, marker id in the low 16
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double size_m = 0;
  std::uint16_t params =
      0;  ///< 0x01 occluded, 0x02 point-cloud solved, 0x04 model solved, 0x08 has model, 0x10 unlabelled, 0x20 active
  double residual_m = 0;
  int model_id() const { return int(id >> 16); }
  int marker_id() const { return int(id & 0xffff); }
  bool occluded() const { return (params & 0x01) != 0; }
};
struct NatNetRigidBody {
  int id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< from qx qy qz qw
  double mean_error_m = 0;
  std::uint16_t params = 0;
  bool tracking_valid() const { return (params & 0x01) != 0; }
};
struct NatNetMarkerSet {
  std::string name;
  std::vector<Eigen::Vector3d> positions;
};
struct NatNetSkeleton {
  int id = 0;
  std::vector<NatNetRigidBody> bones;
};
struct NatNetChannelData {  ///< a force plate's or device's channels, each a list of subframes
  int id = 0;
  std::vector<std::vector<float>> channels;
};
/// One NAT_FRAMEOFDATA.
struct NatNetFrame {
  long frame_number = 0;
  std::vector<NatNetMarkerSet> marker_sets;
  std::vector<Eigen::Vector3d> other_markers;  ///< the legacy unlabelled list
  std::vector<NatNetRigidBody> rigid_bodies;
  std::vector<NatNetSkeleton> skeletons;
  int assets = 0;  ///< 4.1 assets, skipped by their byte count
  std::vector<NatNetMarker> labeled_markers;
  std::vector<NatNetChannelData> force_plates, devices;
  std::uint32_t timecode = 0, timecode_subframe = 0;
  double timestamp_s = 0;                                                             ///< Motive's frame timestamp
  bool has_host_ticks = false;                                                        ///< NatNet 3.0 and later
  std::uint64_t mid_exposure_ticks = 0, data_received_ticks = 0, transmit_ticks = 0;  ///< host clock (clock_hz)
  bool has_precision_timestamp = false;
  std::uint32_t precision_s = 0, precision_fraction = 0;
  std::uint16_t params = 0;                         ///< 0x01 recording, 0x02 tracked models changed
  double received_s = 0;                            ///< steady clock (s) when the client received it; 0 from the parser
  const NatNetRigidBody* rigid_body(int id) const;  ///< nullptr when absent
};

/// Parsers of one packet's payload (the bytes after the 4-byte header) as a
/// server of `version` sends it: false with `why` (what was being read, at
/// which byte) when it is truncated or inconsistent; they never read past
/// `payload` and never throw.
bool parse_natnet_frame(std::span<const std::uint8_t> payload, const NatNetVersion& version, NatNetFrame& frame,
                        std::string& why);
bool parse_natnet_models(std::span<const std::uint8_t> payload, const NatNetVersion& version, NatNetModels& models,
                         std::string& why);
bool parse_natnet_server_info(std::span<const std::uint8_t> payload, NatNetServerInfo& info, std::string& why);
/// A datagram's header: false with `why` when it is shorter than 4 bytes or
/// its byte count is not the datagram's.
bool split_natnet_packet(std::span<const std::uint8_t> datagram, std::uint16_t& message_id,
                         std::span<const std::uint8_t>& payload, std::string& why);

struct NatNetLinkStatus {
  long frames = 0;              ///< good frames received
  long bad_packets = 0;         ///< datagrams rejected (every reason counted)
  std::string last_bad_packet;  ///< why the last one was rejected
  std::string error;            ///< non-empty while the link is in error (silence, garbage)
  double since_last_frame_s = 0;
};

class NatNetClient {
 public:
  /// Binds the sockets, sends NAT_CONNECT (again every 0.25 s) until
  /// NAT_SERVERINFO comes, checks the NatNet version, starts the receiver and
  /// reads the model definitions. InputError (field "tracker") naming the
  /// address and what the server said, or that it said nothing.
  explicit NatNetClient(NatNetOptions options);
  ~NatNetClient();
  NatNetClient(const NatNetClient&) = delete;
  NatNetClient& operator=(const NatNetClient&) = delete;

  const NatNetServerInfo& server_info() const;
  const NatNetVersion& version() const { return server_info().natnet_version; }
  /// The model definitions read when connecting, or by the last request_models().
  NatNetModels models() const;
  /// Asks again (Motive's assets changed): InputError naming the tracker when no valid NAT_MODELDEF comes.
  NatNetModels request_models();
  /// The latest frame whose number is above `after_frame_number`, waiting at
  /// most `timeout_s`; false with `why` on a timeout or a link error.
  bool wait_frame(long after_frame_number, double timeout_s, NatNetFrame& frame, std::string& why);
  /// The next `n` frames (at most 1024) received after the call, in order.
  bool next_frames(int n, double timeout_s, std::vector<NatNetFrame>& frames, std::string& why);
  NatNetLinkStatus status() const;
  /// "tracker (NatNet at 127.0.0.1:1510)"
  std::string where() const;
  const NatNetOptions& options() const { return opt_; }

  struct Impl;  ///< sockets, receiver thread, frames (natnet_client.cpp)

 private:
  NatNetOptions opt_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace metrobot::dev
