// A fake OptiTrack Motive NatNet server for the NatNet client's tests (issue
// 13 part 2), written from the public protocol description (the NatNet SDK's
// packet layouts), independently of the client: UDP, little-endian, packets of
// uint16 message id + uint16 payload byte count + payload. It answers
//  - NAT_CONNECT (0) with NAT_SERVERINFO (1): "Motive", an application version,
//    the NatNet version of --version, the clock frequency (1e9 ticks/s), its
//    data port, unicast, the multicast group;
//  - NAT_REQUEST_MODELDEF (4) with NAT_MODELDEF (5): one marker set and one
//    rigid body per scene body (markers' offsets, required labels 0, names from
//    4.0, a rotation from 4.2), a two-bone skeleton "Skeleton1" (id 10), a force
//    plate (id 1, channels Fx Fy Fz), a device "NI-DAQ" (id 2, ai0 ai1), from 4.0
//    two cameras, from 4.1 an asset; 4.1 puts a byte count after each type;
//  - NAT_KEEPALIVE (10): logged; any other request: NAT_UNRECOGNIZED_REQUEST (100);
// and streams NAT_FRAMEOFDATA (7) at --rate Hz, unicast, as Motive does: to the
// address and port the client's NAT_CONNECT came from (its command socket),
// sent from the data socket; --send-to-port P sends them to the client's
// address at port P instead (an older server's "client data port").
// Each frame: the marker sets, the loose markers as the legacy "other"
// markers, the rigid bodies, the skeleton, (4.1) the asset, the labelled
// markers, the force plate (Fx 0.5, Fy -0.25, Fz frame % 100, one subframe),
// the device (ai0 0.1 0.2, ai1 frame % 7 and that + 0.5), the suffix (timecode 0,
// timestamp frame index / rate, host ticks, 4.1's precision timestamp, params
// 0, end-of-data tag 0). Layouts of NatNet 3.0 for any version below it, 4.2
// for any above.
//
// The scene (--scene FILE, CSV with the header kind,id,name,x,y,z,qx,qy,qz,qw;
// '#' lines are comments):
//   body,ID,NAME,x,y,z,qx,qy,qz,qw   a rigid body's pose in Motive's frame (m)
//   marker,BODY_ID,NAME,x,y,z        one of its markers, offset in the body frame (m)
//   loose,ID,,x,y,z                  an unlabelled marker (point-cloud id ID), fixed (m)
// Each frame every marker is observed at its true place plus seeded Gaussian
// noise (--noise M per axis, --seed S) or, with probability --drop-fraction P
// (seeded), occluded. An occluded body marker is still streamed as a labelled
// marker with the occluded and model-solved flags (0x01 | 0x04 | 0x08) at the
// fitted body's prediction of it, residual 0; a visible one has 0x02 | 0x08 and
// its distance to that prediction as the residual. An occluded loose marker is
// left out. The body's pose is the least-squares rigid fit (Kabsch) of its
// offsets to its visible markers, tracking-valid with at least three, else the
// last fit with the flag clear; its mean error the mean residual. Labelled
// ids: body id << 16 | (marker index + 1); loose markers: their id (model 0),
// 0x02 | 0x10. Where a body is comes from a PoseSource, the scene's fixed
// poses here (another source can drive them later).
//
// --unlabelled streams the bodies' visible markers as unlabelled markers, in
// a shuffled order, and no rigid body (Motive with no asset defined).
// Faults: --no-reply (never answers), --no-frames (answers, never streams),
// --close-after N (stops streaming after N frames), --garbage-after N (after
// N frames, random datagrams and NAT_FRAMEOFDATA headers over random bytes).
// Binds 127.0.0.1 only; writes {"command": P, "data": P} to --ports-file once
// listening, JSON lines of events to --log; exits 0 on SIGTERM.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Version {
  int major = 4, minor = 1;
  bool at_least(int ma, int mi) const { return major > ma || (major == ma && minor >= mi); }
};

struct Args {
  std::string ports_file, log, scene;
  Version version;
  double rate = 120, noise = 0, drop = 0;
  unsigned long seed = 1;
  long garbage_after = -1, close_after = -1;
  int send_to_port = 0;
  bool no_frames = false, no_reply = false;
  bool unlabelled = false;  // --unlabelled: the bodies' markers streamed as unlabelled ones, no rigid body
  // Arm mode: the scene's body 1 is the tool, its pose the robot base in the
  // tracker's frame, moved by the arm the campaign journal says is where.
  std::string arm_journal, arm_urdf, arm_tool_link;
};

// The scene.
struct SceneMarker {
  std::string name;
  Eigen::Vector3d offset;
};
struct SceneBody {
  int id = 0;
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  std::vector<SceneMarker> markers;
};
struct LooseMarker {
  int id = 0;
  Eigen::Vector3d position;
};
struct Scene {
  std::vector<SceneBody> bodies;
  std::vector<LooseMarker> loose;
};

[[noreturn]] void die(const std::string& msg) {
  std::fprintf(stderr, "fake_natnet_server: %s\n", msg.c_str());
  std::exit(2);
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

double number(const std::vector<std::string>& c, size_t k, int line) {
  char* end = nullptr;
  const double v = k < c.size() ? std::strtod(c[k].c_str(), &end) : 0;
  if (k >= c.size() || end == c[k].c_str())
    die("scene line " + std::to_string(line) + ": column " + std::to_string(k + 1) + " is not a number");
  return v;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path);
  if (!in) die("cannot read the scene " + path);
  Scene s;
  std::string line;
  int n = 0;
  for (bool header = true; std::getline(in, line);) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      if (line.rfind("kind,id,name,x,y,z", 0) != 0) die("the scene's header must be kind,id,name,x,y,z,qx,qy,qz,qw");
      header = false;
      continue;
    }
    const auto c = split_csv(line);
    const Eigen::Vector3d p(number(c, 3, n), number(c, 4, n), number(c, 5, n));
    const int id = int(number(c, 1, n));
    if (c[0] == "body") {
      SceneBody b;
      b.id = id;
      b.name = c[2];
      b.position = p;
      b.orientation = Eigen::Quaterniond(number(c, 9, n), number(c, 6, n), number(c, 7, n), number(c, 8, n));
      b.orientation.normalize();
      s.bodies.push_back(b);
    } else if (c[0] == "marker") {
      SceneBody* body = nullptr;
      for (auto& b : s.bodies)
        if (b.id == id) body = &b;
      if (!body) die("scene line " + std::to_string(n) + ": no body " + std::to_string(id) + " above it");
      body->markers.push_back({c[2], p});
    } else if (c[0] == "loose") {
      s.loose.push_back({id, p});
    } else {
      die("scene line " + std::to_string(n) + ": unknown kind '" + c[0] + "'");
    }
  }
  return s;
}

/// Where a rigid body is at a frame. The scene file's fixed poses now; a
/// later source can move the bodies (a simulated arm, say) frame by frame.
class PoseSource {
 public:
  virtual ~PoseSource() = default;
  virtual Eigen::Isometry3d pose(const SceneBody& body, long frame_index, double t_s) = 0;
  /// -1: occlusions are drawn per frame; else the index of a still pose,
  /// whose occlusions stay the same over its frames (a static arm).
  virtual long still_pose() const { return -1; }
};

class FixedPoses final : public PoseSource {
 public:
  Eigen::Isometry3d pose(const SceneBody& body, long, double) override {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = body.orientation.toRotationMatrix();
    T.translation() = body.position;
    return T;
  }
};

/// Arm mode (--arm-journal, --arm-urdf, --arm-tool-link): the tracker sees
/// the arm that really moves. Each frame it reads the campaign journal's new
/// lines; a "reached" event's q_rad (the joint state the driver reported once
/// the arm stopped) is where the arm is, until the next one. The body's pose
/// is the scene's (the robot base in the tracker's frame) times the URDF's
/// forward kinematics of the tool link; its markers are the scene's offsets
/// in the tool-link frame. Before the first event the arm is at q = 0.
class ArmPoses final : public PoseSource {
 public:
  explicit ArmPoses(const Args& a)
      : journal_(a.arm_journal),
        chain_(metrobot::RobotModel::from_urdf_file(a.arm_urdf).chain(a.arm_tool_link)),
        q_(Eigen::VectorXd::Zero(chain_.dof())) {}
  Eigen::Isometry3d pose(const SceneBody& body, long, double) override {
    if (body.id == 1) poll();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = body.orientation.toRotationMatrix();
    T.translation() = body.position;
    return body.id == 1 ? T * metrobot::forward_kinematics(chain_, q_) : T;
  }
  long still_pose() const override { return poses_; }

 private:
  void poll() {
    std::ifstream in(journal_);
    if (!in) return;
    in.seekg(offset_);
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // a line still being written: read it next time
      offset_ += static_cast<std::streamoff>(line.size() + 1);
      const auto j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded() || j.value("type", "") != "reached") continue;
      const auto& q = j["payload"]["q_rad"];
      for (int k = 0; k < chain_.dof() && k < static_cast<int>(q.size()); ++k) q_[k] = q[size_t(k)].get<double>();
      ++poses_;
    }
  }
  std::string journal_;
  metrobot::KinematicChain chain_;
  Eigen::VectorXd q_;
  std::streamoff offset_ = 0;
  long poses_ = 0;
};

// One frame as the fake "cameras" saw it.
struct BodyObservation {
  int id = 0;
  Eigen::Isometry3d fit = Eigen::Isometry3d::Identity();
  bool tracked = false;
  double mean_error = 0;
  std::vector<Eigen::Vector3d> markers;  // observed, or the fit's prediction when occluded
  std::vector<bool> occluded;
  std::vector<double> residual;
};
struct FrameObservation {
  std::vector<BodyObservation> bodies;
  std::vector<LooseMarker> loose;  // the visible ones, with noise
};

/// Least-squares rigid transform taking `from` onto `to` (Kabsch).
Eigen::Isometry3d rigid_fit(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  Eigen::Vector3d cf = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) cf += from[i], ct += to[i];
  cf /= double(from.size());
  ct /= double(to.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) H += (from[i] - cf) * (to[i] - ct).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  T.translation() = ct - T.linear() * cf;
  return T;
}

class Observer {
 public:
  Observer(const Scene& scene, const Args& a, PoseSource& poses)
      : scene_(scene), args_(a), poses_(poses), rng_(a.seed), last_fit_(scene.bodies.size()) {
    for (size_t b = 0; b < scene.bodies.size(); ++b) last_fit_[b] = poses_.pose(scene.bodies[b], 0, 0);
  }
  FrameObservation observe(long frame_index, double t_s) {
    FrameObservation f;
    for (size_t b = 0; b < scene_.bodies.size(); ++b) f.bodies.push_back(observe_body(b, frame_index, t_s));
    for (const auto& m : scene_.loose)
      if (!dropped()) f.loose.push_back({m.id, m.position + noise()});
    if (args_.unlabelled) {  // no asset in Motive: a point cloud, in no particular order
      for (size_t b = 0; b < f.bodies.size(); ++b)
        for (size_t k = 0; k < f.bodies[b].markers.size(); ++k)
          if (!f.bodies[b].occluded[k]) f.loose.push_back({int(1000 + 100 * b + k), f.bodies[b].markers[k]});
      f.bodies.clear();
      std::shuffle(f.loose.begin(), f.loose.end(), rng_);
    }
    return f;
  }

 private:
  bool dropped() { return args_.drop > 0 && uniform_(rng_) < args_.drop; }
  /// Marker k of body b at a still pose: occluded or not for all its frames.
  bool dropped_at(long pose, size_t b, size_t k) const {
    if (args_.drop <= 0) return false;
    std::mt19937_64 g(args_.seed * 1000003ULL + static_cast<unsigned long>(pose) * 7919ULL + b * 131ULL + k);
    return std::uniform_real_distribution<double>(0, 1)(g) < args_.drop;
  }
  Eigen::Vector3d noise() {
    if (args_.noise <= 0) return Eigen::Vector3d::Zero();
    return Eigen::Vector3d(normal_(rng_), normal_(rng_), normal_(rng_)) * args_.noise;
  }
  BodyObservation observe_body(size_t b, long frame_index, double t_s) {
    const SceneBody& body = scene_.bodies[b];
    const Eigen::Isometry3d T = poses_.pose(body, frame_index, t_s);
    BodyObservation o;
    o.id = body.id;
    std::vector<Eigen::Vector3d> from, to;
    const long still = poses_.still_pose();
    for (size_t k = 0; k < body.markers.size(); ++k) {
      const auto& m = body.markers[k];
      const bool occ = still >= 0 ? dropped_at(still, b, k) : dropped();
      o.occluded.push_back(occ);
      o.markers.push_back(T * m.offset + noise());
      if (!occ) from.push_back(m.offset), to.push_back(o.markers.back());
    }
    o.tracked = from.size() >= 3;
    o.fit = o.tracked ? rigid_fit(from, to) : last_fit_[b];
    last_fit_[b] = o.fit;
    double sum = 0;
    for (size_t i = 0; i < body.markers.size(); ++i) {
      const Eigen::Vector3d predicted = o.fit * body.markers[i].offset;
      o.residual.push_back(o.occluded[i] ? 0.0 : (o.markers[i] - predicted).norm());
      if (o.occluded[i]) o.markers[i] = predicted;
      sum += o.residual.back();
    }
    o.mean_error = from.empty() ? 0 : sum / double(from.size());
    return o;
  }
  const Scene& scene_;
  const Args& args_;
  PoseSource& poses_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0, 1};
  std::uniform_real_distribution<double> uniform_{0, 1};
  std::vector<Eigen::Isometry3d> last_fit_;
};

/// Little-endian packet writer; sections() write 4.1's byte counts.
class Writer {
 public:
  explicit Writer(const Version& v) : v_(v) {}
  std::string bytes;
  void u8(unsigned v) { bytes += char(v & 0xff); }
  void u16(unsigned v) { u8(v), u8(v >> 8); }
  void u32(uint32_t v) { u16(v & 0xffff), u16(v >> 16); }
  void i32(int32_t v) { u32(uint32_t(v)); }
  void u64(uint64_t v) { u32(uint32_t(v)), u32(uint32_t(v >> 32)); }
  void f32(double d) {
    const float f = float(d);
    uint32_t u;
    std::memcpy(&u, &f, 4);
    u32(u);
  }
  void f64(double d) {
    uint64_t u;
    std::memcpy(&u, &d, 8);
    u64(u);
  }
  void str(const std::string& s) { bytes += s, bytes += '\0'; }
  void vec3(const Eigen::Vector3d& p) { f32(p.x()), f32(p.y()), f32(p.z()); }
  void quat(const Eigen::Quaterniond& q) { f32(q.x()), f32(q.y()), f32(q.z()), f32(q.w()); }
  /// A 4.1 byte count placeholder (nothing before 4.1); returns where the section starts.
  size_t begin_section() {
    if (!v_.at_least(4, 1)) return std::string::npos;
    u32(0);
    return bytes.size();
  }
  void end_section(size_t start) {
    if (start == std::string::npos) return;
    const uint32_t n = uint32_t(bytes.size() - start);
    for (int k = 0; k < 4; ++k) bytes[start - 4 + size_t(k)] = char((n >> (8 * k)) & 0xff);
  }

 private:
  Version v_;
};

std::string packet(unsigned id, const std::string& payload) {
  Writer w(Version{});
  w.u16(id);
  w.u16(unsigned(payload.size()));
  return w.bytes + payload;
}

std::string server_info(const Args& a, int data_port) {
  Writer w(a.version);
  std::string name(256, '\0');
  std::memcpy(name.data(), "Motive", 6);
  w.bytes += name;
  // Motive's own version: 3.1 streams NatNet 4.1, 2.x streams 3.x.
  for (int v : {std::max(a.version.major - 1, 0), a.version.minor, 0, 0}) w.u8(unsigned(v));
  for (int v : {a.version.major, a.version.minor, 0, 0}) w.u8(unsigned(v));
  w.u64(1000000000ull);
  w.u16(unsigned(data_port));
  w.u8(0);  // unicast
  for (int b : {239, 255, 42, 99}) w.u8(unsigned(b));
  return w.bytes;
}

void rigid_body_description(Writer& w, const Version& v, const std::string& name, int id, int parent,
                            const Eigen::Vector3d& offset, const std::vector<SceneMarker>& markers) {
  w.str(name);
  w.i32(id);
  w.i32(parent);
  w.vec3(offset);
  if (v.at_least(4, 2)) w.quat(Eigen::Quaterniond::Identity());
  w.i32(int32_t(markers.size()));
  for (const auto& m : markers) w.vec3(m.offset);
  for (size_t i = 0; i < markers.size(); ++i) w.i32(0);  // passive markers: no required active label
  if (v.at_least(4, 0))
    for (const auto& m : markers) w.str(m.name);
}

/// The datasets besides the scene's: a skeleton, a force plate, a device, cameras, an asset.
int extra_descriptions(Writer& w, const Version& v) {
  int n = 0;
  auto dataset = [&](int type, auto&& body) {
    w.i32(type);
    const size_t s = w.begin_section();
    body();
    w.end_section(s);
    ++n;
  };
  dataset(2, [&] {
    w.str("Skeleton1");
    w.i32(10);
    w.i32(2);
    rigid_body_description(w, v, "Hips", 1, -1, {0, 0, 1}, {});
    rigid_body_description(w, v, "Spine", 2, 1, {0, 0, 0.3}, {});
  });
  dataset(3, [&] {
    w.i32(1);
    w.str("FP-0001");
    w.f32(0.6), w.f32(0.4);
    w.vec3({0, 0, 0});
    for (int k = 0; k < 144; ++k) w.f32(k % 13 == 0 ? 1.0 : 0.0);
    for (int k = 0; k < 12; ++k) w.f32(0.1 * k);
    w.i32(1);  // plate type
    w.i32(0);  // channel data type
    w.i32(3);
    for (const char* c : {"Fx", "Fy", "Fz"}) w.str(c);
  });
  dataset(4, [&] {
    w.i32(2);
    w.str("NI-DAQ");
    w.str("DAQ-01");
    w.i32(1);
    w.i32(0);
    w.i32(2);
    for (const char* c : {"ai0", "ai1"}) w.str(c);
  });
  if (v.at_least(4, 0))
    for (int k = 0; k < 2; ++k)
      dataset(5, [&] {
        w.str("Prime41 #" + std::to_string(k + 1));
        w.vec3({2.0 * (k ? -1 : 1), 2, 2.5});
        w.quat(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 + k, Eigen::Vector3d::UnitZ())));
      });
  if (v.at_least(4, 1))
    dataset(6, [&] {
      w.str("Asset1");
      w.i32(1);   // asset type
      w.i32(20);  // id
      w.i32(0);   // rigid bodies
      w.i32(1);   // markers
      w.str("A1");
      w.i32(1);
      w.vec3({0.1, 0.1, 0.1});
      w.f32(0.0127);
      w.u16(0);
    });
  return n;
}

std::string model_definitions(const Scene& s, const Version& v) {
  Writer body(v);
  int n = 0;
  for (const auto& b : s.bodies) {  // a marker set per body, as Motive sends
    body.i32(0);
    const size_t start = body.begin_section();
    body.str(b.name);
    body.i32(int32_t(b.markers.size()));
    for (const auto& m : b.markers) body.str(m.name);
    body.end_section(start);
    ++n;
  }
  for (const auto& b : s.bodies) {
    body.i32(1);
    const size_t start = body.begin_section();
    rigid_body_description(body, v, b.name, b.id, -1, Eigen::Vector3d::Zero(), b.markers);
    body.end_section(start);
    ++n;
  }
  n += extra_descriptions(body, v);
  Writer w(v);
  w.i32(n);
  return w.bytes + body.bytes;
}

void rigid_body_data(Writer& w, int id, const Eigen::Isometry3d& T, double error, bool tracked) {
  w.i32(id);
  w.vec3(T.translation());
  w.quat(Eigen::Quaterniond(T.linear()));
  w.f32(error);
  w.u16(tracked ? 1 : 0);
}

void frame_markers(Writer& w, const FrameObservation& o, const Scene& s) {
  w.i32(int32_t(o.bodies.size()));
  size_t sec = w.begin_section();
  for (size_t b = 0; b < o.bodies.size(); ++b) {
    w.str(s.bodies[b].name);
    w.i32(int32_t(o.bodies[b].markers.size()));
    for (const auto& p : o.bodies[b].markers) w.vec3(p);
  }
  w.end_section(sec);
  w.i32(int32_t(o.loose.size()));  // legacy "other" markers: the unlabelled ones
  sec = w.begin_section();
  for (const auto& m : o.loose) w.vec3(m.position);
  w.end_section(sec);
}

void frame_bodies(Writer& w, const Version& v, const FrameObservation& o) {
  w.i32(int32_t(o.bodies.size()));
  size_t sec = w.begin_section();
  for (const auto& b : o.bodies) rigid_body_data(w, b.id, b.fit, b.mean_error, b.tracked);
  w.end_section(sec);
  w.i32(1);  // the skeleton: two bones at fixed poses, ids skeleton << 16 | bone
  sec = w.begin_section();
  w.i32(10);
  w.i32(2);
  for (int bone = 1; bone <= 2; ++bone) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0, 0, 1 + 0.3 * (bone - 1));
    rigid_body_data(w, (10 << 16) | bone, T, 0.0002, true);
  }
  w.end_section(sec);
  if (v.at_least(4, 1)) {  // one asset with one marker
    w.i32(1);
    sec = w.begin_section();
    w.i32(20);
    w.i32(0);
    w.i32(1);
    w.i32(1);
    w.vec3({0.1, 0.1, 0.1});
    w.f32(0.0127);
    w.u16(0);
    w.f32(0.0001);
    w.end_section(sec);
  }
}

void frame_labelled(Writer& w, const FrameObservation& o) {
  size_t n = o.loose.size();
  for (const auto& b : o.bodies) n += b.markers.size();
  w.i32(int32_t(n));
  const size_t sec = w.begin_section();
  for (const auto& b : o.bodies)
    for (size_t i = 0; i < b.markers.size(); ++i) {
      w.u32((uint32_t(b.id) << 16) | uint32_t(i + 1));
      w.vec3(b.markers[i]);
      w.f32(0.0127);
      w.u16(b.occluded[i] ? 0x01 | 0x04 | 0x08 : 0x02 | 0x08);
      w.f32(b.residual[i]);
    }
  for (const auto& m : o.loose) {
    w.u32(uint32_t(m.id));
    w.vec3(m.position);
    w.f32(0.0127);
    w.u16(0x02 | 0x10);
    w.f32(0);
  }
  w.end_section(sec);
}

void frame_analog(Writer& w, long frame_number) {
  w.i32(1);  // the force plate
  size_t sec = w.begin_section();
  w.i32(1);
  w.i32(3);
  for (double value : {0.5, -0.25, double(frame_number % 100)}) w.i32(1), w.f32(value);
  w.end_section(sec);
  w.i32(1);  // the device
  sec = w.begin_section();
  w.i32(2);
  w.i32(2);
  w.i32(2), w.f32(0.1), w.f32(0.2);
  w.i32(2), w.f32(double(frame_number % 7)), w.f32(double(frame_number % 7) + 0.5);
  w.end_section(sec);
}

std::string frame(const Args& a, const Scene& s, const FrameObservation& o, long frame_number, long index,
                  uint64_t ticks) {
  Writer w(a.version);
  w.i32(int32_t(frame_number));
  frame_markers(w, o, s);
  frame_bodies(w, a.version, o);
  frame_labelled(w, o);
  frame_analog(w, frame_number);
  w.u32(0), w.u32(0);  // no timecode generator
  w.f64(double(index) / a.rate);
  w.u64(ticks);            // mid-exposure
  w.u64(ticks + 2000000);  // camera data received 2 ms later
  w.u64(ticks + 3000000);  // transmitted
  if (a.version.at_least(4, 1)) w.u32(uint32_t(index / a.rate)), w.u32(0);
  w.u16(0);
  w.i32(0);  // end of data
  return w.bytes;
}

/// Random datagrams, every other one a NAT_FRAMEOFDATA header over random bytes.
std::string garbage(std::mt19937_64& rng, long k) {
  std::uniform_int_distribution<int> byte(0, 255), length(1, 400);
  std::string junk(size_t(length(rng)), '\0');
  for (char& c : junk) c = char(byte(rng));
  return k % 2 ? packet(7, junk) : junk;
}

int bind_loopback(int& port) {
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (s < 0 || ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0)
    die("bind 127.0.0.1: " + std::string(std::strerror(errno)));
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  port = ntohs(a.sin_port);
  return s;
}

std::string endpoint(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {0};
  ::inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(a.sin_port));
}

class Server {
 public:
  Server(const Args& a, const Scene& s, PoseSource& poses)
      : a_(a), scene_(s), observer_(s, a, poses), junk_rng_(a.seed + 1) {
    cmd_ = bind_loopback(cmd_port_);
    data_ = bind_loopback(data_port_);
  }
  ~Server() {
    ::close(cmd_);
    ::close(data_);
  }
  void write_ports() const {
    const std::string tmp = a_.ports_file + ".tmp";
    std::ofstream(tmp) << "{\"command\": " << cmd_port_ << ", \"data\": " << data_port_ << "}\n";
    std::rename(tmp.c_str(), a_.ports_file.c_str());
  }
  void log(const std::string& json) const {
    if (!a_.log.empty()) std::ofstream(a_.log, std::ios::app) << json << "\n";
  }
  void run() {
    log("{\"event\": \"listening\", \"command\": " + std::to_string(cmd_port_) + "}");
    const auto t0 = std::chrono::steady_clock::now();
    auto next = t0;
    const auto period =
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / a_.rate));
    while (!g_stop) {
      const auto now = std::chrono::steady_clock::now();
      const int wait = std::max(0, int(std::chrono::duration_cast<std::chrono::milliseconds>(next - now).count()));
      pollfd p{cmd_, POLLIN, 0};
      if (::poll(&p, 1, have_client_ ? wait : 100) > 0) serve_request();
      const auto after = std::chrono::steady_clock::now();
      if (!have_client_ || after - next > 10 * period) next = after;  // the first frame right away, no bursts
      if (!have_client_ || after < next) continue;
      next += period;
      const uint64_t ticks = uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(next - t0).count());
      stream_one(ticks);
    }
    log("{\"event\": \"exit\", \"frames\": " + std::to_string(sent_) + "}");
  }

 private:
  void reply(const sockaddr_in& to, unsigned id, const std::string& payload) {
    const std::string p = packet(id, payload);
    ::sendto(cmd_, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  void serve_request() {
    char buf[2048];
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(cmd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n < 4 || a_.no_reply) return;
    const unsigned id = unsigned(uint8_t(buf[0])) | unsigned(uint8_t(buf[1])) << 8;
    if (id == 0) {
      client_ = from;
      if (a_.send_to_port > 0) client_.sin_port = htons(uint16_t(a_.send_to_port));
      have_client_ = true;
      log("{\"event\": \"connect\", \"from\": \"" + endpoint(from) + "\", \"frames_to\": \"" + endpoint(client_) +
          "\"}");
      reply(from, 1, server_info(a_, data_port_));
    } else if (id == 4) {
      log("{\"event\": \"modeldef\"}");
      reply(from, 5, model_definitions(scene_, a_.version));
    } else if (id == 10) {
      log("{\"event\": \"keepalive\"}");
    } else {
      reply(from, 100, "");
    }
  }
  void stream_one(uint64_t ticks) {
    if (a_.no_frames || (a_.close_after >= 0 && sent_ >= a_.close_after)) return;
    std::string p;
    if (a_.garbage_after >= 0 && sent_ >= a_.garbage_after) {
      p = garbage(junk_rng_, junk_++);
    } else {
      const FrameObservation o = observer_.observe(sent_, double(sent_) / a_.rate);
      p = packet(7, frame(a_, scene_, o, 1 + sent_, sent_, ticks));
      ++sent_;
    }
    ::sendto(data_, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&client_), sizeof client_);
  }
  const Args& a_;
  const Scene& scene_;
  Observer observer_;
  std::mt19937_64 junk_rng_;
  int cmd_ = -1, data_ = -1, cmd_port_ = 0, data_port_ = 0;
  sockaddr_in client_{};
  bool have_client_ = false;
  long sent_ = 0, junk_ = 0;
};

Version parse_version(const std::string& s) {
  Version v;
  if (std::sscanf(s.c_str(), "%d.%d", &v.major, &v.minor) != 2) die("--version wants MAJOR.MINOR, not " + s);
  return v;
}

Args parse_args(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) die(k + " needs a value");
      return argv[++i];
    };
    if (k == "--ports-file")
      a.ports_file = next();
    else if (k == "--log")
      a.log = next();
    else if (k == "--scene")
      a.scene = next();
    else if (k == "--version")
      a.version = parse_version(next());
    else if (k == "--rate")
      a.rate = std::atof(next().c_str());
    else if (k == "--noise")
      a.noise = std::atof(next().c_str());
    else if (k == "--seed")
      a.seed = std::strtoul(next().c_str(), nullptr, 10);
    else if (k == "--drop-fraction")
      a.drop = std::atof(next().c_str());
    else if (k == "--garbage-after")
      a.garbage_after = std::atol(next().c_str());
    else if (k == "--close-after")
      a.close_after = std::atol(next().c_str());
    else if (k == "--send-to-port")
      a.send_to_port = std::atoi(next().c_str());
    else if (k == "--no-frames")
      a.no_frames = true;
    else if (k == "--unlabelled")
      a.unlabelled = true;
    else if (k == "--no-reply")
      a.no_reply = true;
    else if (k == "--arm-journal")
      a.arm_journal = next();
    else if (k == "--arm-urdf")
      a.arm_urdf = next();
    else if (k == "--arm-tool-link")
      a.arm_tool_link = next();
    else
      die("unknown argument " + k);
  }
  if (a.ports_file.empty() || a.scene.empty()) die("--ports-file and --scene are required");
  if (!(a.rate > 0 && a.rate <= 2000)) die("--rate must be in (0, 2000] Hz");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse_args(argc, argv);
  struct sigaction sa {};
  sa.sa_handler = on_signal;  // no SA_RESTART: poll() returns on the signal
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
  const Scene scene = load_scene(args.scene);
  FixedPoses fixed;
  std::unique_ptr<ArmPoses> arm;
  if (!args.arm_journal.empty()) arm = std::make_unique<ArmPoses>(args);
  PoseSource& poses = arm ? static_cast<PoseSource&>(*arm) : fixed;
  Server server(args, scene, poses);
  server.write_ports();
  server.run();
  return 0;
}
