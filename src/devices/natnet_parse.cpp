// NatNet packet parsers (natnet_client.hpp): bounded little-endian reads of
// NAT_SERVERINFO, NAT_MODELDEF and NAT_FRAMEOFDATA, by the server's version.
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "metrobot/devices/natnet_client.hpp"

namespace metrobot::dev {

namespace {

/// Reads little-endian values from a datagram's payload. The first failed
/// read records why (what, at which byte) and every read after it fails too,
/// so a parser reads straight on and checks ok() where it must stop.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> b) : b_(b) {}
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return b_.size() - pos_; }
  void fail(const std::string& why) {
    if (ok()) error_ = why;
  }
  bool need(std::size_t n, const char* what) {
    if (!ok()) return false;
    if (left() < n) {
      fail(fmt::format("truncated: {} needs {} bytes at byte {}, {} left", what, n, pos_, left()));
      return false;
    }
    return true;
  }
  std::uint64_t uint(int bytes, const char* what) {
    if (!need(std::size_t(bytes), what)) return 0;
    std::uint64_t u = 0;
    for (int k = bytes - 1; k >= 0; --k) u = (u << 8) | b_[pos_ + std::size_t(k)];
    pos_ += std::size_t(bytes);
    return u;
  }
  std::int32_t i32(const char* what) { return std::int32_t(std::uint32_t(uint(4, what))); }
  std::uint32_t u32(const char* what) { return std::uint32_t(uint(4, what)); }
  std::uint16_t u16(const char* what) { return std::uint16_t(uint(2, what)); }
  std::uint64_t u64(const char* what) { return uint(8, what); }
  double f32(const char* what) {
    const std::uint32_t u = u32(what);
    float f;
    std::memcpy(&f, &u, 4);
    return double(f);
  }
  double f64(const char* what) {
    const std::uint64_t u = u64(what);
    double d;
    std::memcpy(&d, &u, 8);
    return d;
  }
  Eigen::Vector3d vec3(const char* what) {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = f32(what);
    return v;
  }
  /// qx qy qz qw on the wire.
  Eigen::Quaterniond quat(const char* what) {
    const double x = f32(what), y = f32(what), z = f32(what), w = f32(what);
    return Eigen::Quaterniond(w, x, y, z);
  }
  /// A NUL-terminated string within the payload.
  std::string cstr(const char* what) {
    if (!ok()) return {};
    const auto* start = b_.data() + pos_;
    const void* nul = std::memchr(start, 0, left());
    if (!nul) {
      fail(fmt::format("truncated: {} at byte {} has no terminating NUL", what, pos_));
      return {};
    }
    const std::size_t n = std::size_t(static_cast<const std::uint8_t*>(nul) - start);
    std::string s(reinterpret_cast<const char*>(start), n);
    pos_ += n + 1;
    return s;
  }
  /// A count of items of at least `min_bytes` each, checked against the bytes left (no huge allocation).
  int count(std::size_t min_bytes, const char* what) {
    const std::int32_t n = i32(what);
    if (!ok()) return 0;
    if (n < 0 || std::size_t(n) * min_bytes > left()) {
      fail(fmt::format("garbage: {} is {} at byte {} but only {} bytes follow", what, n, pos_ - 4, left()));
      return 0;
    }
    return n;
  }
  void skip(std::size_t n, const char* what) {
    if (need(n, what)) pos_ += n;
  }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
  std::string error_;
};

/// NatNet 4.1's byte count after a section's count: the section must take exactly that many bytes.
class SectionSize {
 public:
  SectionSize(Reader& r, const NatNetVersion& v, const char* what) : r_(r), what_(what) {
    if (!v.at_least(4, 1)) return;
    const std::int32_t n = r.i32(what);
    if (r.ok() && (n < 0 || std::size_t(n) > r.left()))
      r.fail(
          fmt::format("garbage: the {} says {} bytes at byte {} but only {} follow", what, n, r.pos() - 4, r.left()));
    declared_ = n;
    start_ = r.pos();
  }
  /// Call once the section is read.
  void check() {
    if (declared_ < 0 || !r_.ok()) return;
    if (r_.pos() - start_ != std::size_t(declared_))
      r_.fail(
          fmt::format("garbage: the {} says {} bytes but its contents take {}", what_, declared_, r_.pos() - start_));
  }
  void skip() {
    if (declared_ >= 0) r_.skip(std::size_t(declared_), what_);
  }

 private:
  Reader& r_;
  const char* what_;
  std::int32_t declared_ = -1;
  std::size_t start_ = 0;
};

constexpr std::size_t kRigidBodyBytes = 4 + 12 + 16 + 4 + 2;  // id, position, quaternion, mean error, params
constexpr std::size_t kLabeledMarkerBytes = 4 + 12 + 4 + 2 + 4;

NatNetRigidBody read_rigid_body(Reader& r) {
  NatNetRigidBody b;
  b.id = r.i32("rigid body id");
  b.position = r.vec3("rigid body position");
  b.orientation = r.quat("rigid body orientation");
  b.mean_error_m = r.f32("rigid body mean error");
  b.params = r.u16("rigid body params");
  return b;
}

void read_marker_sets(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  const int n = r.count(5, "marker set count");
  SectionSize size(r, v, "marker set section");
  for (int i = 0; i < n && r.ok(); ++i) {
    NatNetMarkerSet s;
    s.name = r.cstr("marker set name");
    const int m = r.count(12, "marker count");
    for (int k = 0; k < m && r.ok(); ++k) s.positions.push_back(r.vec3("marker position"));
    f.marker_sets.push_back(std::move(s));
  }
  size.check();
}

void read_other_markers(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  const int n = r.count(12, "other marker count");
  SectionSize size(r, v, "other marker section");
  for (int i = 0; i < n && r.ok(); ++i) f.other_markers.push_back(r.vec3("other marker position"));
  size.check();
}

void read_rigid_bodies(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  const int n = r.count(kRigidBodyBytes, "rigid body count");
  SectionSize size(r, v, "rigid body section");
  for (int i = 0; i < n && r.ok(); ++i) f.rigid_bodies.push_back(read_rigid_body(r));
  size.check();
}

void read_skeletons(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  const int n = r.count(8, "skeleton count");
  SectionSize size(r, v, "skeleton section");
  for (int i = 0; i < n && r.ok(); ++i) {
    NatNetSkeleton s;
    s.id = r.i32("skeleton id");
    const int bones = r.count(kRigidBodyBytes, "skeleton bone count");
    for (int k = 0; k < bones && r.ok(); ++k) s.bones.push_back(read_rigid_body(r));
    f.skeletons.push_back(std::move(s));
  }
  size.check();
}

void read_assets(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  if (!v.at_least(4, 1)) return;
  f.assets = r.count(8, "asset count");
  SectionSize size(r, v, "asset section");
  size.skip();
}

void read_labeled_markers(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  const int n = r.count(kLabeledMarkerBytes, "labelled marker count");
  SectionSize size(r, v, "labelled marker section");
  for (int i = 0; i < n && r.ok(); ++i) {
    NatNetMarker m;
    m.id = r.u32("labelled marker id");
    m.position = r.vec3("labelled marker position");
    m.size_m = r.f32("labelled marker size");
    m.params = r.u16("labelled marker params");
    m.residual_m = r.f32("labelled marker residual");
    f.labeled_markers.push_back(m);
  }
  size.check();
}

void read_channel_data(Reader& r, const NatNetVersion& v, std::vector<NatNetChannelData>& out, const char* what) {
  const int n = r.count(8, what);
  SectionSize size(r, v, what);
  for (int i = 0; i < n && r.ok(); ++i) {
    NatNetChannelData d;
    d.id = r.i32("channel device id");
    const int channels = r.count(4, "channel count");
    for (int c = 0; c < channels && r.ok(); ++c) {
      const int frames = r.count(4, "channel subframe count");
      std::vector<float> values;
      for (int k = 0; k < frames && r.ok(); ++k) values.push_back(float(r.f32("channel value")));
      d.channels.push_back(std::move(values));
    }
    out.push_back(std::move(d));
  }
  size.check();
}

/// Timecode to the end-of-data tag; the frame must end there.
void read_suffix(Reader& r, const NatNetVersion& v, NatNetFrame& f) {
  f.timecode = r.u32("timecode");
  f.timecode_subframe = r.u32("timecode subframe");
  f.timestamp_s = r.f64("timestamp");
  f.has_host_ticks = true;  // 3.0 and later, the only versions read
  f.mid_exposure_ticks = r.u64("mid-exposure timestamp");
  f.data_received_ticks = r.u64("data-received timestamp");
  f.transmit_ticks = r.u64("transmit timestamp");
  // 4.1 sends a precision timestamp; the documents disagree about 4.0, so 4.0 is read by what is left.
  constexpr std::size_t kTail = 2 + 4, kPrecision = 8;
  f.has_precision_timestamp = v.at_least(4, 1) || (v.major == 4 && r.left() == kTail + kPrecision);
  if (f.has_precision_timestamp) {
    f.precision_s = r.u32("precision timestamp");
    f.precision_fraction = r.u32("precision timestamp fraction");
  }
  f.params = r.u16("frame params");
  r.i32("end-of-data tag");
  if (r.ok() && r.left() != 0)
    r.fail(fmt::format("garbage: {} bytes left over after the frame's end-of-data tag (NatNet {} layout)", r.left(),
                       v.text()));
}

bool finish(const Reader& r, std::string& why) {
  if (r.ok()) return true;
  why = r.error();
  return false;
}

// Model definitions.

NatNetRigidBodyDef read_rigid_body_def(Reader& r, const NatNetVersion& v) {
  NatNetRigidBodyDef d;
  d.name = r.cstr("rigid body name");
  d.id = r.i32("rigid body id");
  d.parent_id = r.i32("rigid body parent id");
  d.offset = r.vec3("rigid body offset");
  if (v.at_least(4, 2)) d.rotation = r.quat("rigid body rotation");
  const int n = r.count(16, "rigid body marker count");
  d.markers.resize(std::size_t(n));
  for (auto& m : d.markers) m.offset = r.vec3("rigid body marker offset");
  for (auto& m : d.markers) m.required_label = r.i32("rigid body marker label");
  if (v.at_least(4, 0))
    for (auto& m : d.markers) m.name = r.cstr("rigid body marker name");
  return d;
}

NatNetMarkerSetDef read_marker_set_def(Reader& r) {
  NatNetMarkerSetDef d;
  d.name = r.cstr("marker set name");
  const int n = r.count(1, "marker set marker count");
  for (int i = 0; i < n && r.ok(); ++i) d.marker_names.push_back(r.cstr("marker name"));
  return d;
}

NatNetSkeletonDef read_skeleton_def(Reader& r, const NatNetVersion& v) {
  NatNetSkeletonDef d;
  d.name = r.cstr("skeleton name");
  d.id = r.i32("skeleton id");
  const int n = r.count(33, "skeleton bone count");
  for (int i = 0; i < n && r.ok(); ++i) d.bones.push_back(read_rigid_body_def(r, v));
  return d;
}

void read_channel_names(Reader& r, NatNetChannelDeviceDef& d) {
  const int n = r.count(1, "channel name count");
  for (int i = 0; i < n && r.ok(); ++i) d.channel_names.push_back(r.cstr("channel name"));
}

NatNetChannelDeviceDef read_force_plate_def(Reader& r) {
  NatNetChannelDeviceDef d;
  d.id = r.i32("force plate id");
  d.serial = r.cstr("force plate serial number");
  // width, length, origin (3), the 12x12 calibration matrix, 4 corners (3 each): floats
  r.skip(4 * (2 + 3 + 144 + 12), "force plate geometry");
  r.i32("force plate type");
  r.i32("force plate channel data type");
  read_channel_names(r, d);
  return d;
}

NatNetChannelDeviceDef read_device_def(Reader& r) {
  NatNetChannelDeviceDef d;
  d.id = r.i32("device id");
  d.name = r.cstr("device name");
  d.serial = r.cstr("device serial number");
  r.i32("device type");
  r.i32("device channel data type");
  read_channel_names(r, d);
  return d;
}

NatNetCameraDef read_camera_def(Reader& r) {
  NatNetCameraDef d;
  d.name = r.cstr("camera name");
  d.position = r.vec3("camera position");
  d.orientation = r.quat("camera orientation");
  return d;
}

/// One dataset of a known type; false for a type this client does not read.
bool read_dataset(Reader& r, const NatNetVersion& v, int type, NatNetModels& m) {
  switch (type) {
    case 0:
      m.marker_sets.push_back(read_marker_set_def(r));
      return true;
    case 1:
      m.rigid_bodies.push_back(read_rigid_body_def(r, v));
      return true;
    case 2:
      m.skeletons.push_back(read_skeleton_def(r, v));
      return true;
    case 3:
      m.force_plates.push_back(read_force_plate_def(r));
      return true;
    case 4:
      m.devices.push_back(read_device_def(r));
      return true;
    case 5:
      m.cameras.push_back(read_camera_def(r));
      return true;
    default:
      return false;
  }
}

}  // namespace

std::string NatNetVersion::text() const { return fmt::format("{}.{}.{}.{}", major, minor, build, revision); }

bool natnet_version_supported(const NatNetVersion& v) { return v.major == 3 || v.major == 4; }

const NatNetRigidBodyDef* NatNetModels::rigid_body(int id) const {
  for (const auto& b : rigid_bodies)
    if (b.id == id) return &b;
  return nullptr;
}

const NatNetRigidBody* NatNetFrame::rigid_body(int id) const {
  for (const auto& b : rigid_bodies)
    if (b.id == id) return &b;
  return nullptr;
}

bool split_natnet_packet(std::span<const std::uint8_t> datagram, std::uint16_t& message_id,
                         std::span<const std::uint8_t>& payload, std::string& why) {
  if (datagram.size() < 4) {
    why = fmt::format("garbage: a datagram of {} bytes (a NatNet header is 4)", datagram.size());
    return false;
  }
  message_id = std::uint16_t(datagram[0] | (datagram[1] << 8));
  const std::size_t n = std::size_t(datagram[2] | (datagram[3] << 8));
  if (n != datagram.size() - 4) {
    why = fmt::format("garbage: message {} says {} payload bytes, the datagram has {}", message_id, n,
                      datagram.size() - 4);
    return false;
  }
  payload = datagram.subspan(4);
  return true;
}

bool parse_natnet_server_info(std::span<const std::uint8_t> payload, NatNetServerInfo& info, std::string& why) {
  Reader r(payload);
  info = NatNetServerInfo{};
  r.need(256 + 8, "server info (name and versions)");
  if (!finish(r, why)) return false;
  const auto* name = reinterpret_cast<const char*>(payload.data());
  info.application.assign(name, strnlen(name, 256));
  r.skip(256, "application name");
  for (NatNetVersion* v : {&info.application_version, &info.natnet_version}) {
    v->major = int(r.uint(1, "version"));
    v->minor = int(r.uint(1, "version"));
    v->build = int(r.uint(1, "version"));
    v->revision = int(r.uint(1, "version"));
  }
  if (r.left() >= 8 + 2 + 1 + 4) {  // NatNet 3.0's sSender_Server
    info.has_transport = true;
    info.clock_hz = r.u64("clock frequency");
    info.data_port = r.u16("data port");
    info.multicast = r.uint(1, "multicast flag") != 0;
    const std::uint32_t g = r.u32("multicast group");
    info.multicast_group = fmt::format("{}.{}.{}.{}", g & 0xff, (g >> 8) & 0xff, (g >> 16) & 0xff, g >> 24);
  }
  return finish(r, why);
}

bool parse_natnet_frame(std::span<const std::uint8_t> payload, const NatNetVersion& version, NatNetFrame& frame,
                        std::string& why) {
  frame = NatNetFrame{};
  if (!natnet_version_supported(version)) {
    why = fmt::format("NatNet {} frames are not read (3.x and 4.x are)", version.text());
    return false;
  }
  Reader r(payload);
  frame.frame_number = r.i32("frame number");
  read_marker_sets(r, version, frame);
  read_other_markers(r, version, frame);
  read_rigid_bodies(r, version, frame);
  read_skeletons(r, version, frame);
  read_assets(r, version, frame);
  read_labeled_markers(r, version, frame);
  read_channel_data(r, version, frame.force_plates, "force plate section");
  read_channel_data(r, version, frame.devices, "device section");
  read_suffix(r, version, frame);
  return finish(r, why);
}

bool parse_natnet_models(std::span<const std::uint8_t> payload, const NatNetVersion& version, NatNetModels& models,
                         std::string& why) {
  models = NatNetModels{};
  if (!natnet_version_supported(version)) {
    why = fmt::format("NatNet {} model definitions are not read (3.x and 4.x are)", version.text());
    return false;
  }
  Reader r(payload);
  const int n = r.count(8, "dataset count");
  for (int i = 0; i < n && r.ok(); ++i) {
    const std::int32_t type = r.i32("dataset type");
    SectionSize size(r, version, "dataset");
    if (read_dataset(r, version, type, models)) {
      size.check();
    } else if (version.at_least(4, 1)) {
      size.skip();  // an asset, or a type newer than this client
      ++models.skipped;
    } else if (r.ok()) {
      r.fail(fmt::format("garbage: dataset {} has type {} at byte {} (NatNet {} knows 0-5)", i, type, r.pos() - 4,
                         version.text()));
    }
  }
  if (r.ok() && r.left() != 0) r.fail(fmt::format("garbage: {} bytes left over after {} datasets", r.left(), n));
  return finish(r, why);
}

}  // namespace metrobot::dev
