// Registration: point-to-plane ICP and the pose graph with kinematic priors,
// on clouds sampled from an analytic surface with known noise and known poses.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/scan/fusion.hpp"
#include "metrobot/scan/objects.hpp"
#include "metrobot/scan/registration.hpp"

using namespace metrobot;
using namespace metrobot::scan;

namespace {

/// The non-symmetric composite (box, cylinder, sphere; 10 cm): flat faces and
/// edges constrain every rotation, as ICP needs.
TriMesh test_object() { return make_composite(0.1); }

/// Camera on a ring (latitude, azimuth, radius) looking at the origin (optical frame: z forward, y down).
Iso3 ring_pose(double lat, double az, double radius) {
  const Vec3 p(radius * std::cos(lat) * std::cos(az), radius * std::cos(lat) * std::sin(az), radius * std::sin(lat));
  const Vec3 z = (-p).normalized();
  return look_frame(p, z, z.cross(Vec3::UnitZ()).normalized());
}

/// What a camera at T_base_camera sees of the (base-frame) samples: the
/// front-facing points (self-occlusion is ignored: every point is still on the
/// surface, which is all registration needs), in the camera frame, with
/// isotropic Gaussian noise sigma.
Cloud view(const Cloud& base_samples, const Iso3& T_base_camera, double sigma, Rng& rng) {
  Cloud c;
  const Iso3 T_cb = T_base_camera.inverse();
  const Vec3 o = T_base_camera.translation();
  for (size_t i = 0; i < base_samples.points_m.size(); ++i) {
    const Vec3& p = base_samples.points_m[i];
    const Vec3 ray = (p - o).normalized();
    if (base_samples.normals[i].dot(-ray) < 0.2) continue;  // back-facing or grazing
    c.points_m.push_back(T_cb * p + random_normal3(rng, sigma));
  }
  return c;
}

Iso3 perturb(const Iso3& T, double sigma_t, double sigma_r, Rng& rng) {
  Iso3 E = Iso3::Identity();
  E.linear() = random_small_rotation(rng, sigma_r);
  E.translation() = random_normal3(rng, sigma_t);
  return T * E;
}

}  // namespace

// Truth: a rigid offset of 2 mm / 4.5 mrad. Both clouds are independent samples of
// the surface (no point pairs in common) with 0.1 mm isotropic noise.
// Tolerance: with ~20000 correspondences at 1 mm spacing and 0.1 mm noise in
// both clouds the statistical error is ~0.14/sqrt(20000) mm ~ 1 um per axis in
// translation and ~1 um / 5 cm ~ 20 urad in rotation; the sampling of two
// different point sets adds little (noise-free: < 0.2 um, < 10 urad). We allow
// 20 um and 0.2 mrad (10 um at the 5 cm half-size), about 10x the expected error.
TEST(Registration, PointToPlaneIcpRecoversKnownOffset) {
  Rng rng(7);
  const TriMesh mesh = test_object();
  Cloud target_raw = sample_surface_points(mesh, 60000, rng);
  Cloud source_raw = sample_surface_points(mesh, 60000, rng);
  for (auto& p : target_raw.points_m) p += random_normal3(rng, 1e-4);
  for (auto& p : source_raw.points_m) p += random_normal3(rng, 1e-4);
  target_raw.normals.clear();
  source_raw.normals.clear();
  PreprocessOptions pre;
  pre.voxel_m = 0.001;
  const Cloud target = preprocess_cloud(target_raw, pre);
  const Cloud source0 = preprocess_cloud(source_raw, pre);
  ASSERT_GT(target.points_m.size(), 5000u);
  ASSERT_EQ(target.normals.size(), target.points_m.size());
  // The source is the same surface seen in a frame offset by T_true^-1.
  Iso3 T_true = Iso3::Identity();
  T_true.linear() = rotation_exp(Vec3(0.003, -0.002, 0.0025));  // 4.4 mrad
  T_true.translation() = Vec3(0.0012, -0.0010, 0.0012);         // 1.9 mm
  const Cloud source = transform_cloud(source0, T_true.inverse());
  IcpOptions o;
  o.max_correspondence_m = 0.002;
  const IcpResult r = icp_point_to_plane(source, target, Iso3::Identity(), o);
  const Iso3 E = r.T_target_source * T_true.inverse();
  const double dt = E.translation().norm(), dr = rotation_log(E.linear()).norm();
  RecordProperty("translation_error_um", std::to_string(dt * 1e6));
  RecordProperty("rotation_error_urad", std::to_string(dr * 1e6));
  std::printf("ICP: fitness %.3f, rmse %.4f mm, error %.2f um / %.1f urad (%d correspondences)\n", r.fitness,
              r.inlier_rmse_m * 1e3, dt * 1e6, dr * 1e6, r.correspondences);
  EXPECT_LT(dt, 20e-6);
  EXPECT_LT(dr, 2e-4);
  EXPECT_GT(r.fitness, 0.95);
  EXPECT_LT(r.inlier_rmse_m, 1e-3);  // point-to-point distances at 1 mm spacing
  // Starting at the truth, it stays there.
  const IcpResult r2 = icp_point_to_plane(source, target, T_true, o);
  EXPECT_LT((r2.T_target_source * T_true.inverse()).translation().norm(), 20e-6);
}

TEST(Registration, IcpOnEmptyCloudReturnsZeroFitness) {
  Cloud empty, one;
  one.points_m = {Vec3::Zero()};
  const IcpResult r = icp_point_to_plane(empty, one, Iso3::Identity(), IcpOptions{});
  EXPECT_EQ(r.fitness, 0.0);
  EXPECT_THROW(register_frames({}, {}, RegistrationOptions{}), InputError);
  // A cloud without a pose: the calling code's mistake, not the user's input (issue 11.7).
  EXPECT_THROW(register_frames({one}, {}, RegistrationOptions{}), UsageError);
  RegistrationOptions bad;
  bad.prior_sigma_translation_m = 0;
  EXPECT_THROW(bad.validate(), InputError);
}

// A 10-view ring (latitude pi/4, radius 0.2 m) with independent kinematic pose
// errors of 1 mm / 2 mrad per frame, frame 0 off by 3 mm. Sequential ICP
// (frame 0 held at its kinematic pose, the reference setup) fixes the shape but
// keeps frame 0's error for the whole model. The pose graph with kinematic
// priors puts the model at the prior-weighted mean: its absolute error is about
// the mean of the ten errors, ~1 mm / sqrt(10) plus 0.3 mm from frame 0.
TEST(Registration, PoseGraphPriorsKeepAbsolutePosition) {
  Rng rng(11);
  const TriMesh mesh = test_object();
  const Cloud samples = sample_surface_points(mesh, 150000, rng);
  const int n = 10;
  std::vector<Iso3> truth, prior;
  std::vector<Cloud> clouds;
  for (int k = 0; k < n; ++k) {
    truth.push_back(ring_pose(M_PI / 4, 2 * M_PI * k / n, 0.2));
    clouds.push_back(view(samples, truth.back(), 1e-4, rng));
    prior.push_back(perturb(truth.back(), 1e-3 / std::sqrt(3.0), 2e-3 / std::sqrt(3.0), rng));
  }
  {  // frame 0: a 3 mm error, mostly along the camera's x axis
    Iso3 E = Iso3::Identity();
    E.translation() = Vec3(0.0028, 0.001, 0.0005);
    prior[0] = truth[0] * E;
  }
  auto rms_position_error = [&](const std::vector<Iso3>& T) {
    double s = 0;
    for (int k = 0; k < n; ++k) s += (T[k].translation() - truth[k].translation()).squaredNorm();
    return std::sqrt(s / n);
  };
  // Error of the relative poses between ring neighbours (the shape).
  auto rms_relative_error = [&](const std::vector<Iso3>& T) {
    double s = 0;
    for (int k = 0; k < n; ++k) {
      const int j = (k + 1) % n;
      const Iso3 rel = T[k].inverse() * T[j], rel_true = truth[k].inverse() * truth[j];
      s += (rel * rel_true.inverse()).translation().squaredNorm();
    }
    return std::sqrt(s / n);
  };
  RegistrationOptions o;
  o.preprocess.voxel_m = 0.001;
  o.prior_sigma_translation_m = 0.0015;
  o.prior_sigma_rotation_rad = 0.003;
  o.icp.max_correspondence_m = 0.002;
  o.method = RegistrationMethod::Sequential;
  const RegistrationResult seq = register_frames(clouds, prior, o);
  o.method = RegistrationMethod::PoseGraph;
  const RegistrationResult pg = register_frames(clouds, prior, o);
  const double e_prior = rms_position_error(prior), e_seq = rms_position_error(seq.T_base_camera),
               e_pg = rms_position_error(pg.T_base_camera);
  const double r_prior = rms_relative_error(prior), r_seq = rms_relative_error(seq.T_base_camera),
               r_pg = rms_relative_error(pg.T_base_camera);
  std::printf("%s\n%s\n", seq.brief_report().c_str(), pg.brief_report().c_str());
  std::printf("camera position RMS error: kinematic %.3f mm, sequential ICP %.3f mm, pose graph %.3f mm\n",
              e_prior * 1e3, e_seq * 1e3, e_pg * 1e3);
  std::printf("neighbour relative error RMS: kinematic %.3f mm, sequential ICP %.3f mm, pose graph %.3f mm\n",
              r_prior * 1e3, r_seq * 1e3, r_pg * 1e3);
  // Sequential ICP: the shape is fixed (relative poses) but the model is shifted by frame 0's error, or drifts.
  EXPECT_GT(e_seq, 2.0e-3);
  // The pose graph fixes the shape as well and keeps the absolute position near the mean error.
  EXPECT_LT(r_pg, 0.1e-3);
  EXPECT_LT(e_pg, 0.8e-3);
  EXPECT_LT(e_pg, 0.5 * e_prior);
  int used = 0, loops = 0;
  for (const auto& e : pg.edges) {
    used += e.used;
    loops += e.used && e.loop_closure;
  }
  EXPECT_GE(used, n);   // every ring neighbour pair
  EXPECT_GE(loops, 1);  // and loop closures beyond neighbours
}
