// Accuracy over 100 seeded trials of the issue's set (24 half-sphere poses,
// camera noise 2 mrad / 1 mm, robot noise 0.5 mrad / 0.1 mm per axis) against
// the Cramer-Rao bound computed here, independently of the library, from the
// same measurement model; and the reported standard deviations against the
// observed errors.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

using namespace metrobot;
using namespace metrobot::handeye;

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Iso3 apply(const Iso3& T, const Vec6& d) {  // the noise model's perturbation (Exp(w) R, t + v)
  Iso3 o = T;
  o.linear() = rotation_exp(d.head<3>()) * T.linear();
  o.translation() += d.tail<3>();
  return o;
}

Vec6 camera_residual(const Iso3& meas, const Iso3& pred) {
  Vec6 r;
  r << rotation_log(meas.linear() * pred.linear().transpose()), meas.translation() - pred.translation();
  return r;
}

struct Crb {
  Mat12 cov;
  double median_translation_m = 0, median_rotation_rad = 0;
  double rms_translation_m = 0, rms_rotation_rad = 0;
  double q9999_translation_m = 0;  ///< 99.99th percentile of the error norm
};

// Fisher information of the camera measurements C_i = X^-1 T_base_flange_i^-1 Z
// at the truth; robot-pose noise enters through the effective covariance of
// each camera residual (first order). Parameters [dw_X, dt_X, dw_Z, dt_Z].
Crb cramer_rao(const SimulatedData& s, const NoiseModel& n) {
  Eigen::Matrix<double, 12, 12> F = Eigen::Matrix<double, 12, 12>::Zero();
  const double h = 1e-7;
  for (size_t i = 0; i < s.truth.T_base_flange.size(); ++i) {
    const Iso3& Tbf = s.truth.T_base_flange[i];
    const Iso3& C = s.truth.T_camera_target[i];
    auto pred = [&](const Eigen::Matrix<double, 18, 1>& d) {
      const Iso3 X = apply(s.X, d.segment<6>(0)), Z = apply(s.Z, d.segment<6>(6));
      const Iso3 B = apply(Tbf, d.segment<6>(12));
      return Iso3(X.inverse() * B.inverse() * Z);
    };
    Eigen::Matrix<double, 6, 18> J;
    for (int k = 0; k < 18; ++k) {
      Eigen::Matrix<double, 18, 1> d = Eigen::Matrix<double, 18, 1>::Zero();
      d[k] = h;
      J.col(k) = (camera_residual(C, pred(-d)) - camera_residual(C, pred(d))) / (2 * h);
    }
    Vec6 cam, rob;
    cam << Vec3::Constant(n.camera_rotation_rad * n.camera_rotation_rad),
        Vec3::Constant(n.camera_translation_m * n.camera_translation_m);
    rob << Vec3::Constant(n.robot_rotation_rad * n.robot_rotation_rad),
        Vec3::Constant(n.robot_translation_m * n.robot_translation_m);
    const Eigen::Matrix<double, 6, 12> Jt = J.leftCols<12>();
    const Mat6 Jr = J.rightCols<6>();
    const Mat6 S = Mat6(cam.asDiagonal()) + Jr * rob.asDiagonal() * Jr.transpose();
    F += Jt.transpose() * S.inverse() * Jt;
  }
  Crb c;
  c.cov = F.inverse();
  // Distribution of the error norms of an efficient estimator: sample N(0, CRB).
  const Eigen::Matrix3d Lt = c.cov.block<3, 3>(3, 3).llt().matrixL();
  const Eigen::Matrix3d Lr = c.cov.block<3, 3>(0, 0).llt().matrixL();
  Rng rng(12345);
  std::vector<double> et, er;
  for (int k = 0; k < 200000; ++k) {
    et.push_back((Lt * random_normal3(rng, 1.0)).norm());
    er.push_back((Lr * random_normal3(rng, 1.0)).norm());
  }
  c.median_translation_m = median(et);
  c.median_rotation_rad = median(er);
  std::sort(et.begin(), et.end());
  c.q9999_translation_m = et[static_cast<size_t>(0.9999 * et.size())];
  c.rms_translation_m = std::sqrt(c.cov.block<3, 3>(3, 3).trace());
  c.rms_rotation_rad = std::sqrt(c.cov.block<3, 3>(0, 0).trace());
  return c;
}

struct TrialStats {
  double med_t, med_r, max_t, max_r, ratio_t, ratio_r;
  Crb crb;
  SimulatedData first;
};

TrialStats run_trials(const SimulationOptions& so, int trials) {
  SolveOptions o;
  o.noise = so.noise;
  std::vector<double> et, er;
  double se_t = 0, se_r = 0, sp_t = 0, sp_r = 0;
  TrialStats st;
  for (int k = 0; k < trials; ++k) {
    Rng rng(1 + k);
    const SimulatedData s = simulate_half_sphere(so, rng);
    if (k == 0) {
      st.crb = cramer_rao(s, so.noise);  // the stations (hence the bound) are the same every trial
      st.first = s;
    }
    const HandEyeResult r = solve_hand_eye(s.measured, o);
    EXPECT_TRUE(r.has_covariance);
    const PoseError e = pose_error(r.X, s.X);
    et.push_back(e.translation_m);
    er.push_back(e.rotation_rad);
    se_t += e.translation_m * e.translation_m;
    se_r += e.rotation_rad * e.rotation_rad;
    sp_t += r.std_X.tail<3>().squaredNorm();
    sp_r += r.std_X.head<3>().squaredNorm();
  }
  st.med_t = median(et);
  st.med_r = median(er);
  st.max_t = *std::max_element(et.begin(), et.end());
  st.max_r = *std::max_element(er.begin(), er.end());
  st.ratio_t = std::sqrt(se_t / sp_t);
  st.ratio_r = std::sqrt(se_r / sp_r);
  std::printf(
      "refined: median %.4f mm / %.4f mrad, max %.4f mm / %.4f mrad; CRB median %.4f mm / %.4f mrad "
      "(RMS %.4f mm / %.4f mrad, 99.99%% %.4f mm); observed RMS / predicted std: %.3f (t), %.3f (r)\n",
      1e3 * st.med_t, 1e3 * st.med_r, 1e3 * st.max_t, 1e3 * st.max_r, 1e3 * st.crb.median_translation_m,
      1e3 * st.crb.median_rotation_rad, 1e3 * st.crb.rms_translation_m, 1e3 * st.crb.rms_rotation_rad,
      1e3 * st.crb.q9999_translation_m, st.ratio_t, st.ratio_r);
  return st;
}

void expect_honest_and_efficient(const TrialStats& st, const SimulationOptions& so) {
  // Efficiency: within 1.2x of the bound.
  EXPECT_LE(st.med_t, 1.2 * st.crb.median_translation_m);
  EXPECT_LE(st.med_r, 1.2 * st.crb.median_rotation_rad);
  // The covariance predicts the observed scatter.
  EXPECT_GT(st.ratio_t, 0.7);
  EXPECT_LT(st.ratio_t, 1.5);
  EXPECT_GT(st.ratio_r, 0.7);
  EXPECT_LT(st.ratio_r, 1.5);
  // The CRB itself agrees with the library's covariance at the truth (two
  // independent implementations of the same Fisher information).
  SolveOptions o;
  o.noise = so.noise;
  const HandEyeResult r0 = solve_hand_eye(st.first.measured, o);
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(std::sqrt(r0.covariance(k, k)) / std::sqrt(st.crb.cov(k, k)), 1.0, 0.1) << k;
}

}  // namespace

// The issue's 24 stations (8 azimuths over the full circle at latitudes pi/3,
// pi/4, pi/6, radius 0.2 m, the camera aimed at the target centre) with the
// camera roll about its optical axis taking 0, +2.1, -2.1 rad in turn: the
// issue fixes the positions, not the roll, and varied rolls are what a
// careful operator does. Every figure of the issue holds in absolute terms.
TEST(HandEyeAccuracy, IssueStations100TrialsMeetTheTargets) {
  SimulationOptions so;  // the issue's stations and noise, rolls 0 / +-2.1 rad are the defaults
  ASSERT_EQ(half_sphere_stations(so).size(), 24u);
  ASSERT_EQ(so.noise.camera_rotation_rad, 2e-3);
  ASSERT_EQ(so.noise.camera_translation_m, 1e-3);
  ASSERT_EQ(so.noise.robot_rotation_rad, 0.5e-3);
  ASSERT_EQ(so.noise.robot_translation_m, 0.1e-3);
  const TrialStats st = run_trials(so, 100);
  EXPECT_LE(st.med_t, 0.5e-3);
  EXPECT_LE(st.med_r, 1e-3);
  EXPECT_LE(st.max_t, 2e-3);  // no failure
  expect_honest_and_efficient(st, so);
}

// The same positions with every camera's x axis horizontal (the plain
// look-at set, rolls {0}): the estimator is still at the bound, but the bound
// itself is long-tailed (a camera shift along its optical axis trades against
// the target's height), so a 2 mm ceiling cannot hold for any unbiased
// estimator: its 99th percentile is above 2 mm. What does hold: no trial
// beyond the bound's 99.99th percentile.
TEST(HandEyeAccuracy, LookAtStationsAreAtTheBoundWhichIsLongTailed) {
  SimulationOptions so;
  so.rolls_rad = {0.0};
  const TrialStats st = run_trials(so, 100);
  expect_honest_and_efficient(st, so);
  EXPECT_LE(st.max_t, st.crb.q9999_translation_m);
  EXPECT_GT(st.crb.q9999_translation_m, 2e-3);  // why the roll matters
}

// Eye-to-hand (camera fixed, target on the flange): same accuracy and the
// stds of both X = T_base_camera and Z = T_flange_target match the scatter.
TEST(HandEyeAccuracy, EyeToHandStdsMatchObservedErrors) {
  SimulationOptions so;
  so.mode = Mode::EyeToHand;
  SolveOptions o;
  o.mode = Mode::EyeToHand;
  o.noise = so.noise;
  double se[4] = {0, 0, 0, 0}, sp[4] = {0, 0, 0, 0};
  std::vector<double> et;
  for (int k = 0; k < 100; ++k) {
    Rng rng(1 + k);
    const SimulatedData s = simulate_half_sphere(so, rng);
    const HandEyeResult r = solve_hand_eye(s.measured, o);
    const PoseError ex = pose_error(r.X, s.X), ez = pose_error(r.Z, s.Z);
    et.push_back(ex.translation_m);
    const double e[4] = {ex.translation_m, ex.rotation_rad, ez.translation_m, ez.rotation_rad};
    const double p[4] = {r.std_X.tail<3>().squaredNorm(), r.std_X.head<3>().squaredNorm(),
                         r.std_Z.tail<3>().squaredNorm(), r.std_Z.head<3>().squaredNorm()};
    for (int i = 0; i < 4; ++i) {
      se[i] += e[i] * e[i];
      sp[i] += p[i];
    }
  }
  std::printf(
      "eye-to-hand: median X translation error %.4f mm; observed RMS / predicted std: X t %.3f, X R %.3f, "
      "Z t %.3f, Z R %.3f\n",
      1e3 * median(et), std::sqrt(se[0] / sp[0]), std::sqrt(se[1] / sp[1]), std::sqrt(se[2] / sp[2]),
      std::sqrt(se[3] / sp[3]));
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(std::sqrt(se[i] / sp[i]), 0.7) << i;
    EXPECT_LT(std::sqrt(se[i] / sp[i]), 1.5) << i;
  }
}

// A robust loss does not hurt clean data and rejects a gross outlier pose.
TEST(HandEyeAccuracy, RobustLossRejectsAnOutlierPose) {
  SimulationOptions so;
  Rng rng(5);
  SimulatedData s = simulate_half_sphere(so, rng);
  s.measured.T_camera_target[7].translation() += Vec3(0.02, -0.01, 0.015);  // 2.7 cm blunder
  SolveOptions o;
  o.noise = so.noise;
  const PoseError plain = pose_error(solve_hand_eye(s.measured, o).X, s.X);
  o.loss = RobustLoss::Cauchy;
  const PoseError robust = pose_error(solve_hand_eye(s.measured, o).X, s.X);
  std::printf("outlier pose: plain %.3f mm, cauchy %.3f mm\n", 1e3 * plain.translation_m, 1e3 * robust.translation_m);
  EXPECT_LT(robust.translation_m, 2e-3);
  EXPECT_LT(robust.translation_m, 0.5 * plain.translation_m);
}

// Issue 17.2: the real noise is 3x the model the user gave. The residuals show
// it (sigma0 about 3) and the reported standard deviations are scaled by it,
// so they still predict the observed errors (before: the model's stds, 3x too
// small: observed RMS / predicted std about 3).
TEST(HandEyeAccuracy, StdsScaleWithTheFittedNoise) {
  SimulationOptions so;
  so.noise.camera_rotation_rad *= 3;
  so.noise.camera_translation_m *= 3;
  so.noise.robot_rotation_rad *= 3;
  so.noise.robot_translation_m *= 3;
  SolveOptions o;  // the default model: a third of the real noise
  double se_t = 0, se_r = 0, sp_t = 0, sp_r = 0;
  std::vector<double> s0;
  for (int k = 0; k < 60; ++k) {
    Rng rng(100 + k);
    const SimulatedData s = simulate_half_sphere(so, rng);
    const HandEyeResult r = solve_hand_eye(s.measured, o);
    ASSERT_TRUE(r.has_covariance);
    EXPECT_NEAR(r.variance_factor, r.sigma0 * r.sigma0, 1e-12);
    s0.push_back(r.sigma0);
    const PoseError e = pose_error(r.X, s.X);
    se_t += e.translation_m * e.translation_m;
    se_r += e.rotation_rad * e.rotation_rad;
    sp_t += r.std_X.tail<3>().squaredNorm();
    sp_r += r.std_X.head<3>().squaredNorm();
  }
  const double ratio_t = std::sqrt(se_t / sp_t), ratio_r = std::sqrt(se_r / sp_r);
  std::printf("noise 3x the model: median sigma0 %.3f; observed RMS / reported std %.3f (t), %.3f (r)\n", median(s0),
              ratio_t, ratio_r);
  EXPECT_GT(median(s0), 2.6);
  EXPECT_LT(median(s0), 3.4);
  EXPECT_GT(ratio_t, 0.75);
  EXPECT_LT(ratio_t, 1.35);
  EXPECT_GT(ratio_r, 0.75);
  EXPECT_LT(ratio_r, 1.35);
}
