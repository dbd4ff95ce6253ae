// The NatNet client (natnet_client.hpp) against the fake NatNet server
// (tests/support/fake_natnet_server.cpp, a separate process on loopback
// ports) streaming a scene the test writes: the server info and model
// definitions of NatNet 3.0 to 4.2 read back; frames whose rigid bodies and
// labelled markers are the scene's to 1e-6 m without noise, and whose errors
// have the injected noise's statistics with it; occlusions at the injected
// rate; refused versions, a silent server, a stream that stops, garbage; and
// the parsers fed truncated and corrupted packets captured from the fake.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "fake_natnet.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/devices/natnet_client.hpp"

using namespace metrobot;
using namespace metrobot::dev;
using testutil::FakeNatNet;
using testutil::NatNetScene;

namespace {

NatNetScene scene() {
  NatNetScene s;
  s.bodies.push_back({1,
                      "flange_target",
                      {0.412, -0.083, 0.957},
                      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
                      {{0.040, 0, 0}, {0, 0.052, 0}, {-0.031, -0.027, 0.012}, {0.010, 0.020, 0.045}}});
  s.bodies.push_back(
      {2,
       "base_target",
       {-0.25, 0.6, 0.05},
       Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ())),
       {{0.06, 0.01, 0}, {-0.05, 0.04, 0}, {0.01, -0.07, 0.02}, {-0.02, -0.02, 0.05}, {0.03, 0.05, 0.03}}});
  s.loose = {{101, {0.3, 0.3, 0.0}}, {102, {-0.1, 0.2, 1.5}}};
  return s;
}

NatNetOptions options_of(const FakeNatNet& fake) {
  NatNetOptions o;
  o.command_port = fake.command_port();
  o.data_port = 0;  // ephemeral: tests run side by side
  o.connect_timeout_s = 1;
  o.frame_timeout_s = 0.5;
  return o;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::vector<NatNetFrame> frames_of(NatNetClient& c, int n) {
  std::vector<NatNetFrame> f;
  std::string why;
  EXPECT_TRUE(c.next_frames(n, 5.0, f, why)) << why;
  return f;
}

/// E|origin error|^2 / sigma^2 of a least-squares rigid fit to a body's
/// markers with isotropic noise sigma (first order): the centroid's 3/n plus
/// the rotation error's lever arm to the origin, tr(A^-1 [c]x^T [c]x) with
/// A = sum [p_i]x^T [p_i]x over the offsets p_i from the centroid c.
double fit_origin_variance(const testutil::NatNetSceneBody& b) {
  auto cross = [](const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return m;
  };
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : b.markers) c += p;
  c /= double(b.markers.size());
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  for (const auto& p : b.markers) A += cross(p - c).transpose() * cross(p - c);
  return 3.0 / double(b.markers.size()) + (A.inverse() * cross(c).transpose() * cross(c)).trace();
}

/// The scene body a labelled marker belongs to, or nullptr.
const testutil::NatNetSceneBody* body_of(const NatNetScene& s, const NatNetMarker& m) {
  for (const auto& b : s.bodies)
    if (b.id == m.model_id()) return &b;
  return nullptr;
}

void expect_models_match(const NatNetModels& m, const NatNetScene& s, const NatNetVersion& v) {
  ASSERT_EQ(m.rigid_bodies.size(), s.bodies.size());
  ASSERT_EQ(m.marker_sets.size(), s.bodies.size());
  double worst = 0;
  for (size_t b = 0; b < s.bodies.size(); ++b) {
    const NatNetRigidBodyDef* d = m.rigid_body(s.bodies[b].id);
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(d->name, s.bodies[b].name);
    EXPECT_EQ(d->parent_id, -1);
    EXPECT_EQ(m.marker_sets[b].name, s.bodies[b].name);
    ASSERT_EQ(d->markers.size(), s.bodies[b].markers.size());
    ASSERT_EQ(m.marker_sets[b].marker_names.size(), s.bodies[b].markers.size());
    for (size_t i = 0; i < d->markers.size(); ++i) {
      worst = std::max(worst, (d->markers[i].offset - s.bodies[b].markers[i]).norm());
      EXPECT_EQ(d->markers[i].required_label, 0);
      const std::string name = s.bodies[b].name + "_m" + std::to_string(i + 1);
      EXPECT_EQ(m.marker_sets[b].marker_names[i], name);
      EXPECT_EQ(d->markers[i].name, v.at_least(4, 0) ? name : "");
    }
  }
  EXPECT_LT(worst, 1e-6);  // float32 offsets
  ASSERT_EQ(m.skeletons.size(), 1u);
  EXPECT_EQ(m.skeletons[0].name, "Skeleton1");
  ASSERT_EQ(m.skeletons[0].bones.size(), 2u);
  EXPECT_EQ(m.skeletons[0].bones[1].name, "Spine");
  EXPECT_EQ(m.skeletons[0].bones[1].parent_id, 1);
  ASSERT_EQ(m.force_plates.size(), 1u);
  EXPECT_EQ(m.force_plates[0].serial, "FP-0001");
  EXPECT_EQ(m.force_plates[0].channel_names, (std::vector<std::string>{"Fx", "Fy", "Fz"}));
  ASSERT_EQ(m.devices.size(), 1u);
  EXPECT_EQ(m.devices[0].name, "NI-DAQ");
  EXPECT_EQ(m.devices[0].channel_names.size(), 2u);
  EXPECT_EQ(m.cameras.size(), v.at_least(4, 0) ? 2u : 0u);
  if (!m.cameras.empty()) {
    EXPECT_EQ(m.cameras[1].name, "Prime41 #2");
  }
  EXPECT_EQ(m.skipped, v.at_least(4, 1) ? 1 : 0);  // 4.1's asset, skipped by its byte count
}

/// A frame without noise: every pose and marker the scene's.
void expect_frame_is_the_scene(const NatNetFrame& f, const NatNetScene& s, const NatNetVersion& v, double& worst_m,
                               double& worst_rad) {
  ASSERT_EQ(f.rigid_bodies.size(), s.bodies.size());
  for (const auto& b : s.bodies) {
    const NatNetRigidBody* r = f.rigid_body(b.id);
    ASSERT_NE(r, nullptr);
    EXPECT_TRUE(r->tracking_valid());
    worst_m = std::max({worst_m, (r->position - b.position).norm(), r->mean_error_m});
    worst_rad = std::max(worst_rad, r->orientation.normalized().angularDistance(b.orientation));
  }
  size_t body_markers = 0, loose = 0;
  for (const NatNetMarker& m : f.labeled_markers) {
    EXPECT_FALSE(m.occluded());
    if (const auto* b = body_of(s, m)) {
      ++body_markers;
      worst_m = std::max(worst_m, (m.position - b->marker(size_t(m.marker_id() - 1))).norm());
      EXPECT_EQ(m.params & 0x08, 0x08);  // has a model
    } else {
      ASSERT_EQ(m.model_id(), 0);
      EXPECT_EQ(m.params & 0x10, 0x10);  // unlabelled
      for (const auto& [id, p] : s.loose)
        if (id == m.marker_id()) ++loose, worst_m = std::max(worst_m, (m.position - p).norm());
    }
  }
  EXPECT_EQ(body_markers, 9u);
  EXPECT_EQ(loose, s.loose.size());
  ASSERT_EQ(f.other_markers.size(), s.loose.size());
  for (size_t k = 0; k < s.loose.size(); ++k)
    worst_m = std::max(worst_m, (f.other_markers[k] - s.loose[k].second).norm());
  ASSERT_EQ(f.marker_sets.size(), 2u);
  EXPECT_EQ(f.marker_sets[1].name, "base_target");
  ASSERT_EQ(f.marker_sets[1].positions.size(), 5u);
  worst_m = std::max(worst_m, (f.marker_sets[1].positions[4] - s.bodies[1].marker(4)).norm());
  ASSERT_EQ(f.skeletons.size(), 1u);
  ASSERT_EQ(f.skeletons[0].bones.size(), 2u);
  EXPECT_EQ(f.skeletons[0].bones[1].id, (10 << 16) | 2);
  EXPECT_EQ(f.assets, v.at_least(4, 1) ? 1 : 0);
  // The fake's analog channels depend on the frame number: they came from the right bytes.
  ASSERT_EQ(f.force_plates.size(), 1u);
  ASSERT_EQ(f.force_plates[0].channels.size(), 3u);
  EXPECT_EQ(f.force_plates[0].channels[2], (std::vector<float>{float(f.frame_number % 100)}));
  ASSERT_EQ(f.devices.size(), 1u);
  EXPECT_EQ(f.devices[0].channels[1],
            (std::vector<float>{float(f.frame_number % 7), float(f.frame_number % 7) + 0.5f}));
  EXPECT_TRUE(f.has_host_ticks);
  EXPECT_EQ(f.has_precision_timestamp, v.at_least(4, 1));
}

}  // namespace

// Every version read: NAT_SERVERINFO's fields and the model definitions
// (names, ids, marker offsets) round-trip; the fake exits cleanly on SIGTERM.
TEST(NatNetClient, ConnectsAndReadsTheServerAndItsModelsInEveryVersion) {
  const NatNetScene s = scene();
  for (const std::string version : {"3.0", "3.1", "4.0", "4.1", "4.2"}) {
    SCOPED_TRACE(version);
    FakeNatNet fake(s, {"--version", version, "--no-frames"});
    NatNetClient client(options_of(fake));
    const NatNetServerInfo& info = client.server_info();
    EXPECT_EQ(info.application, "Motive");
    EXPECT_EQ(info.natnet_version.text(), version + ".0.0");
    EXPECT_TRUE(info.has_transport);
    EXPECT_EQ(info.clock_hz, 1000000000u);
    EXPECT_EQ(info.data_port, fake.data_port());
    EXPECT_FALSE(info.multicast);
    EXPECT_EQ(info.multicast_group, "239.255.42.99");
    expect_models_match(client.models(), s, info.natnet_version);
    expect_models_match(client.request_models(), s, info.natnet_version);
    EXPECT_GE(fake.events("connect").size(), 1u);  // more if a reply took longer than the 0.25 s resend
    EXPECT_GE(fake.events("modeldef").size(), 2u);
    EXPECT_EQ(client.where(), "tracker (NatNet at 127.0.0.1:" + std::to_string(fake.command_port()) + ")");
    const int status = fake.terminate();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
    EXPECT_EQ(fake.events("exit").size(), 1u);
  }
}

// Without noise the frames are the scene (float32 on the wire: 1e-6 m, 2e-6
// rad), frame numbers and timestamps increase together (1/rate apart), and
// every section after the rigid bodies (skeleton, asset, labelled markers,
// analog channels, suffix) is read from the right bytes, in 3.0 to 4.2.
TEST(NatNetClient, ZeroNoiseFramesAreTheSceneInEveryVersion) {
  const NatNetScene s = scene();
  for (const std::string version : {"3.0", "3.1", "4.0", "4.1", "4.2"}) {
    SCOPED_TRACE(version);
    FakeNatNet fake(s, {"--version", version, "--rate", "250"});
    NatNetClient client(options_of(fake));
    const auto frames = frames_of(client, 25);
    ASSERT_EQ(frames.size(), 25u);
    double worst_m = 0, worst_rad = 0;
    for (size_t k = 0; k < frames.size(); ++k) {
      expect_frame_is_the_scene(frames[k], s, client.version(), worst_m, worst_rad);
      if (k == 0) continue;
      const long dn = frames[k].frame_number - frames[k - 1].frame_number;
      EXPECT_GE(dn, 1);
      EXPECT_NEAR(frames[k].timestamp_s - frames[k - 1].timestamp_s, dn / 250.0, 1e-9);
      EXPECT_GT(frames[k].mid_exposure_ticks, frames[k - 1].mid_exposure_ticks);
      EXPECT_GT(frames[k].transmit_ticks, frames[k].mid_exposure_ticks);
      EXPECT_GE(frames[k].received_s, frames[k - 1].received_s);
    }
    std::printf("NatNet %s: worst position error %.3g m, orientation %.3g rad over 25 frames\n", version.c_str(),
                worst_m, worst_rad);
    EXPECT_LT(worst_m, 1e-6);
    EXPECT_LT(worst_rad, 2e-6);
    EXPECT_EQ(client.status().bad_packets, 0);
    EXPECT_TRUE(client.status().error.empty());
  }
}

// 0.2 mm of noise per axis on every marker: the labelled markers' errors have
// that mean (0) and spread; the rigid bodies' mean error is the mean of their
// markers' residuals; the residuals' mean square is sigma^2 (3 - 6/n), what a
// rigid fit to n markers leaves (chi-square with 3n - 6 degrees of freedom a frame).
TEST(NatNetClient, NoisyMarkersHaveTheInjectedStatistics) {
  const NatNetScene s = scene();
  const double sigma = 2e-4;
  FakeNatNet fake(s, {"--noise", "0.0002", "--seed", "11", "--rate", "500"});
  NatNetClient client(options_of(fake));
  const auto frames = frames_of(client, 300);
  ASSERT_EQ(frames.size(), 300u);
  double sum = 0, sum2 = 0;
  long n = 0;
  std::map<int, double> rb2;
  std::map<int, double> res2;
  std::map<int, long> res_n;
  double worst_mean_error_gap = 0;
  for (const auto& f : frames) {
    std::map<int, double> residual_sum;
    for (const NatNetMarker& m : f.labeled_markers) {
      const auto* b = body_of(s, m);
      if (!b) continue;
      const Eigen::Vector3d e = m.position - b->marker(size_t(m.marker_id() - 1));
      sum += e.sum(), sum2 += e.squaredNorm(), n += 3;
      res2[b->id] += m.residual_m * m.residual_m, ++res_n[b->id];
      residual_sum[b->id] += m.residual_m;
    }
    for (const auto& b : s.bodies) {
      const NatNetRigidBody* r = f.rigid_body(b.id);
      ASSERT_NE(r, nullptr);
      rb2[b.id] += (r->position - b.position).squaredNorm();
      worst_mean_error_gap =
          std::max(worst_mean_error_gap, std::abs(r->mean_error_m - residual_sum[b.id] / double(b.markers.size())));
    }
  }
  const double mean = sum / double(n), sd = std::sqrt(sum2 / double(n) - mean * mean);
  std::printf("%ld marker coordinates: mean %.3g m, sd %.4g m (injected %.4g)\n", n, mean, sd, sigma);
  EXPECT_LT(std::abs(mean), 5 * sigma / std::sqrt(double(n)));
  EXPECT_NEAR(sd / sigma, 1.0, 5 * std::sqrt(1.0 / (2.0 * double(n))));
  EXPECT_LT(worst_mean_error_gap, 1e-7);
  for (const auto& b : s.bodies) {
    // The streamed pose's origin error: chi-square-like with 3 components a frame, about its first-order variance.
    const double expected = sigma * sigma * fit_origin_variance(b), got = rb2[b.id] / double(frames.size());
    std::printf("body %d: origin rms %.4g m, a rigid fit's %.4g m\n", b.id, std::sqrt(got), std::sqrt(expected));
    EXPECT_NEAR(got / expected, 1.0, 5 * std::sqrt(2.0 / (3.0 * double(frames.size()))));
  }
  for (const auto& b : s.bodies) {
    const double k = double(b.markers.size()), dof = double(frames.size()) * (3 * k - 6);
    const double ratio = res2[b.id] / double(res_n[b.id]) / (sigma * sigma * (3 - 6 / k));
    std::printf("body %d: mean square residual / sigma^2 (3 - 6/n) = %.4f (%g degrees of freedom)\n", b.id, ratio, dof);
    EXPECT_NEAR(ratio, 1.0, 5 * std::sqrt(2.0 / dof));
  }
}

// Each marker observation occluded with probability 0.05: the occluded flag
// on that fraction of the body markers (binomial, 4 sigma), streamed at the
// fitted body's prediction with the model-solved flag; a body with fewer than
// three visible markers is not tracking-valid; occluded loose markers are left out.
TEST(NatNetClient, DropFractionSetsTheOccludedFlagAtThatRate) {
  const NatNetScene s = scene();
  FakeNatNet fake(s, {"--drop-fraction", "0.05", "--seed", "5", "--rate", "500"});
  NatNetClient client(options_of(fake));
  const auto frames = frames_of(client, 400);
  ASSERT_EQ(frames.size(), 400u);
  long observations = 0, occluded = 0, loose = 0, untracked = 0;
  double worst_prediction = 0;
  for (const auto& f : frames) {
    std::map<int, int> visible;
    for (const NatNetMarker& m : f.labeled_markers) {
      const auto* b = body_of(s, m);
      if (!b) {
        ++loose;
        continue;
      }
      ++observations;
      if (!m.occluded()) {
        ++visible[b->id];
        continue;
      }
      ++occluded;
      EXPECT_EQ(m.params & 0x04, 0x04);
      EXPECT_EQ(m.residual_m, 0.0);
      const NatNetRigidBody* r = f.rigid_body(b->id);
      const Eigen::Vector3d predicted =
          r->position + r->orientation.normalized() * b->markers[size_t(m.marker_id() - 1)];
      worst_prediction = std::max(worst_prediction, (m.position - predicted).norm());
    }
    for (const auto& b : s.bodies) {
      EXPECT_EQ(f.rigid_body(b.id)->tracking_valid(), visible[b.id] >= 3) << "frame " << f.frame_number;
      untracked += visible[b.id] < 3;
    }
  }
  const double p = 0.05, frac = double(occluded) / double(observations);
  const double bound = 4 * std::sqrt(p * (1 - p) / double(observations));
  std::printf("%ld of %ld body markers occluded (%.4f, bound +-%.4f), %ld untracked body-frames, %ld of %zu loose\n",
              occluded, observations, frac, bound, untracked, loose, 2 * frames.size());
  EXPECT_EQ(observations, 9 * 400);
  EXPECT_NEAR(frac, p, bound);
  EXPECT_NEAR(double(loose) / (2.0 * 400), 1 - p, 4 * std::sqrt(p * (1 - p) / 800.0));
  EXPECT_LT(worst_prediction, 1e-6);
}

// A server streaming a NatNet this client does not read is refused when
// connecting, naming the tracker, its address and the version it reported.
TEST(NatNetClient, UnsupportedVersionsAreRefusedNamingTheVersion) {
  for (const std::string version : {"2.9", "5.0"}) {
    FakeNatNet fake(scene(), {"--version", version});
    try {
      NatNetClient c(options_of(fake));
      ADD_FAILURE() << "connected to a NatNet " << version << " server";
    } catch (const InputError& e) {
      std::printf("%s\n", e.what());
      EXPECT_EQ(e.field(), "tracker");
      EXPECT_TRUE(has(e.what(), "NatNet " + version + ".0.0")) << e.what();
      EXPECT_TRUE(has(e.what(), "127.0.0.1:" + std::to_string(fake.command_port()))) << e.what();
      EXPECT_TRUE(has(e.what(), "3.x and 4.x")) << e.what();
    }
  }
}

// A server that never answers: an InputError naming the address, after the
// connect timeout and not much later.
TEST(NatNetClient, NoReplyIsAnErrorNamingTheAddressWithinTheTimeout) {
  FakeNatNet fake(scene(), {"--no-reply"});
  NatNetOptions o = options_of(fake);
  o.connect_timeout_s = 0.5;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    NatNetClient c(o);
    ADD_FAILURE() << "connected to a server that never answers";
  } catch (const InputError& e) {
    const double took = seconds_since(t0);
    std::printf("after %.2f s: %s\n", took, e.what());
    EXPECT_EQ(e.field(), "tracker");
    EXPECT_TRUE(has(e.what(), "tracker (NatNet at 127.0.0.1:" + std::to_string(fake.command_port()) + ")"));
    EXPECT_TRUE(has(e.what(), "no reply to NAT_CONNECT within 0.5 s")) << e.what();
    EXPECT_GE(took, 0.5);
    EXPECT_LT(took, 1.5);
  }
}

// A server that answers but streams nothing: after frame_timeout_s the link
// is in error, naming the tracker's address and the silence.
TEST(NatNetClient, SilentTrackerIsATimeoutErrorNamingIt) {
  FakeNatNet fake(scene(), {"--no-frames"});
  NatNetClient client(options_of(fake));
  const auto t0 = std::chrono::steady_clock::now();
  NatNetFrame f;
  std::string why;
  EXPECT_FALSE(client.wait_frame(-1, 3.0, f, why));
  const double took = seconds_since(t0);
  std::printf("after %.2f s: %s\n", took, why.c_str());
  const std::string want = "no NatNet frames from 127.0.0.1:" + std::to_string(fake.command_port()) + " for 0.5 s";
  EXPECT_TRUE(has(why, want)) << why;
  EXPECT_LT(took, 1.5);
  EXPECT_EQ(client.status().error, why);
  EXPECT_EQ(client.status().frames, 0);
  // Unicast: the client keeps itself registered with NAT_KEEPALIVE once a second, frames or not.
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_GE(fake.events("keepalive").size(), 1u);
}

namespace {

/// Follows the stream with wait_frame until the link fails: the last frame number seen and the reason.
long follow_until_failure(NatNetClient& client, std::string& why, double& silent_for_s) {
  long last = -1;
  NatNetFrame f;
  auto t = std::chrono::steady_clock::now();
  while (client.wait_frame(last, 3.0, f, why)) {
    last = f.frame_number;
    t = std::chrono::steady_clock::now();
  }
  silent_for_s = seconds_since(t);
  return last;
}

}  // namespace

// A stream that stops after 25 frames: all 25 are delivered (numbered 1 to
// 25), then the silence is reported after frame_timeout_s.
TEST(NatNetClient, StreamThatStopsIsReported) {
  FakeNatNet fake(scene(), {"--close-after", "25", "--rate", "250"});
  NatNetClient client(options_of(fake));
  std::string why;
  double silent = 0;
  EXPECT_EQ(follow_until_failure(client, why, silent), 25);
  std::printf("%.2f s after the last frame: %s\n", silent, why.c_str());
  EXPECT_LT(silent, 1.5);
  EXPECT_TRUE(has(why, "no NatNet frames from 127.0.0.1:" + std::to_string(fake.command_port()))) << why;
  EXPECT_EQ(client.status().frames, 25);
  EXPECT_EQ(client.status().bad_packets, 0);
}

// A server that sends garbage after 20 good frames: the 20 are delivered,
// the garbage counted and rejected (no crash), and the link reports it with
// the last reason.
TEST(NatNetClient, GarbageAfterGoodFramesIsReported) {
  FakeNatNet fake(scene(), {"--garbage-after", "20", "--rate", "250", "--seed", "3"});
  NatNetClient client(options_of(fake));
  std::string why;
  double silent = 0;
  EXPECT_EQ(follow_until_failure(client, why, silent), 20);
  const NatNetLinkStatus st = client.status();
  std::printf("%ld bad packets: %s\n", st.bad_packets, why.c_str());
  EXPECT_TRUE(has(why, "garbage from NatNet at 127.0.0.1:" + std::to_string(fake.command_port()))) << why;
  EXPECT_GE(st.bad_packets, 5);
  EXPECT_TRUE(has(why, st.last_bad_packet)) << st.last_bad_packet;
  EXPECT_EQ(st.frames, 20);
}

// A server that sends its frames to the client's data port rather than to
// its command socket (an older server's unicast): read as well.
TEST(NatNetClient, FramesSentToTheDataPortAreReadToo) {
  int port = 0;
  {
    const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    ::close(s);
  }
  FakeNatNet fake(scene(), {"--send-to-port", std::to_string(port), "--rate", "250"});
  NatNetOptions o = options_of(fake);
  o.data_port = port;
  NatNetClient client(o);
  EXPECT_EQ(frames_of(client, 10).size(), 10u);
  const auto connects = fake.events("connect");
  ASSERT_EQ(connects.size(), 1u);
  EXPECT_EQ(connects[0]["frames_to"], "127.0.0.1:" + std::to_string(port));
}

namespace {

/// Raw packets from the fake, read by a socket of the test's own (no client): NAT_MODELDEF and one NAT_FRAMEOFDATA.
struct Captured {
  std::vector<std::uint8_t> server_info, models, frame;
};

Captured capture(const std::string& version) {
  FakeNatNet fake(scene(), {"--version", version, "--rate", "200", "--noise", "0.0001"});
  const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(std::uint16_t(fake.command_port()));
  Captured c;
  auto ask = [&](std::uint8_t id) {
    const std::uint8_t header[4] = {id, 0, 0, 0};
    ::sendto(s, header, 4, 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  };
  ask(0);
  std::vector<std::uint8_t> buf(70000);
  for (int i = 0; i < 200 && (c.server_info.empty() || c.models.empty() || c.frame.empty()); ++i) {
    pollfd p{s, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const ssize_t n = ::recv(s, buf.data(), buf.size(), 0);
    if (n < 4) continue;
    std::vector<std::uint8_t> d(buf.begin(), buf.begin() + n);
    if (d[0] == 1) c.server_info = d, ask(4);
    if (d[0] == 5) c.models = d;
    if (d[0] == 7) c.frame = d;
  }
  ::close(s);
  return c;
}

std::span<const std::uint8_t> payload_of(const std::vector<std::uint8_t>& d) {
  std::uint16_t id = 0;
  std::span<const std::uint8_t> p;
  std::string why;
  EXPECT_TRUE(split_natnet_packet(d, id, p, why)) << why;
  return p;
}

}  // namespace

// The parsers on packets captured from the fake: whole, they parse; every
// truncation of them is rejected with a reason; read as the other version
// they are rejected; random corruptions and random buffers never crash
// (the sanitizer-free check: every read is bounds-checked, so at worst a
// corrupted number is read) and random buffers are all rejected.
TEST(NatNetParse, TruncatedOrCorruptedPacketsAreRejectedWithoutCrashing) {
  std::mt19937_64 rng(42);
  for (const std::string version : {"3.1", "4.1"}) {
    SCOPED_TRACE(version);
    const Captured c = capture(version);
    ASSERT_FALSE(c.frame.empty());
    ASSERT_FALSE(c.models.empty());
    NatNetServerInfo info;
    std::string why;
    ASSERT_TRUE(parse_natnet_server_info(payload_of(c.server_info), info, why)) << why;
    const NatNetVersion v = info.natnet_version, other = v.major == 4 ? NatNetVersion{3, 1} : NatNetVersion{4, 1};
    const auto frame = payload_of(c.frame), models = payload_of(c.models);
    NatNetFrame f;
    NatNetModels m;
    ASSERT_TRUE(parse_natnet_frame(frame, v, f, why)) << why;
    ASSERT_TRUE(parse_natnet_models(models, v, m, why)) << why;
    EXPECT_FALSE(parse_natnet_frame(frame, other, f, why));
    std::printf("NatNet %s frame read as %s: %s\n", v.text().c_str(), other.text().c_str(), why.c_str());
    EXPECT_FALSE(parse_natnet_models(models, other, m, why));
    for (size_t n = 0; n < frame.size(); ++n) {
      why.clear();
      EXPECT_FALSE(parse_natnet_frame(frame.first(n), v, f, why)) << n;
      EXPECT_FALSE(why.empty());
    }
    for (size_t n = 0; n < models.size(); ++n) EXPECT_FALSE(parse_natnet_models(models.first(n), v, m, why)) << n;
    for (size_t n = 0; n < 264; ++n)
      EXPECT_FALSE(parse_natnet_server_info(payload_of(c.server_info).first(n), info, why));
    int rejected = 0;
    for (int trial = 0; trial < 3000; ++trial) {
      std::vector<std::uint8_t> bad(frame.begin(), frame.end());
      for (int k = 0, flips = 1 + int(rng() % 8); k < flips; ++k) bad[rng() % bad.size()] = std::uint8_t(rng());
      rejected += !parse_natnet_frame(bad, v, f, why);
      std::vector<std::uint8_t> junk(1 + rng() % 600);
      for (auto& b : junk) b = std::uint8_t(rng());
      EXPECT_FALSE(parse_natnet_frame(junk, v, f, why));
      EXPECT_FALSE(parse_natnet_models(junk, v, m, why));
    }
    std::printf("NatNet %s: %d of 3000 corrupted frames rejected\n", v.text().c_str(), rejected);
    EXPECT_GT(rejected, 0);
  }
  std::uint16_t id = 0;
  std::span<const std::uint8_t> p;
  std::string why;
  const std::vector<std::uint8_t> short_datagram = {7, 0, 5}, wrong_count = {7, 0, 9, 0, 1, 2, 3};
  EXPECT_FALSE(split_natnet_packet(short_datagram, id, p, why));
  EXPECT_FALSE(split_natnet_packet(wrong_count, id, p, why));
  EXPECT_TRUE(has(why, "says 9 payload bytes")) << why;
}

// NatNet 4.0: the documents disagree on whether its frames carry 4.1's
// precision timestamp; the parser reads it when exactly its 8 bytes are there.
TEST(NatNetParse, NatNet40FramesWithAndWithoutThePrecisionTimestamp) {
  const Captured c = capture("4.0");
  ASSERT_FALSE(c.frame.empty());
  const auto frame = payload_of(c.frame);
  const NatNetVersion v{4, 0};
  NatNetFrame f;
  std::string why;
  ASSERT_TRUE(parse_natnet_frame(frame, v, f, why)) << why;
  EXPECT_FALSE(f.has_precision_timestamp);
  std::vector<std::uint8_t> with(frame.begin(), frame.end() - 6);  // before the params and the end tag
  for (std::uint8_t b : {7, 0, 0, 0, 9, 0, 0, 0}) with.push_back(b);
  with.insert(with.end(), frame.end() - 6, frame.end());
  ASSERT_TRUE(parse_natnet_frame(with, v, f, why)) << why;
  EXPECT_TRUE(f.has_precision_timestamp);
  EXPECT_EQ(f.precision_s, 7u);
  EXPECT_EQ(f.precision_fraction, 9u);
  with.insert(with.end() - 6, 0);  // one byte more: neither layout
  EXPECT_FALSE(parse_natnet_frame(with, v, f, why));
  EXPECT_TRUE(has(why, "left over")) << why;
}

// The `tracker:` section: read strictly, checked by field, written back whole.
TEST(NatNetOptions, ReadsAndChecksTheTrackerSection) {
  const NatNetOptions o = NatNetOptions::from_json({{"type", "natnet"},
                                                    {"server_address", "192.168.1.20"},
                                                    {"local_address", "192.168.1.50"},
                                                    {"multicast", true},
                                                    {"frame_timeout_s", 0.5}},
                                                   "campaign.yaml");
  EXPECT_EQ(o.server_address, "192.168.1.20");
  EXPECT_TRUE(o.multicast);
  EXPECT_EQ(o.command_port, 1510);
  EXPECT_EQ(o.data_port, 1511);
  const nlohmann::json j = o.to_json();
  EXPECT_EQ(j["type"], "natnet");
  EXPECT_EQ(j["multicast_group"], "239.255.42.99");
  EXPECT_EQ(NatNetOptions::from_json(j, "x").to_json(), j);
  auto refused = [](const nlohmann::json& section, const std::string& field) {
    try {
      NatNetOptions::from_json(section, "campaign.yaml");
      ADD_FAILURE() << section.dump();
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_EQ(e.file(), "campaign.yaml");
    }
  };
  refused({{"command_port", 70000}}, "tracker.command_port");
  refused({{"server_address", "motive-pc"}}, "tracker.server_address");
  refused({{"multicast", true}, {"multicast_group", "10.0.0.1"}}, "tracker.multicast_group");
  refused({{"frame_timeout_s", -1}}, "tracker.frame_timeout_s");
  refused({{"comand_port", 1510}}, "tracker.comand_port");
}
