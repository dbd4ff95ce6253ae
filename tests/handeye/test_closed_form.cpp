// Closed forms and the refinement on noise-free data (exact recovery), and the
// degeneracy tests.
#include <algorithm>

#include <gtest/gtest.h>

#include "metrobot/core/error.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

using namespace metrobot;
using namespace metrobot::handeye;

namespace {

SimulatedData noise_free(Mode mode, int azimuths = 8) {
  SimulationOptions o;
  o.mode = mode;
  o.azimuths = azimuths;
  o.noise = {0, 0, 0, 0};
  Rng rng(7);
  return simulate_half_sphere(o, rng);
}

void expect_exact(const Iso3& est, const Iso3& truth, double tol, const std::string& what) {
  const PoseError e = pose_error(est, truth);
  EXPECT_LT(e.rotation_rad, tol) << what;
  EXPECT_LT(e.translation_m, tol) << what;
}

}  // namespace

// The default set is the issue's: 8 azimuths over the full circle x 3
// latitudes, where OpenCV 4.6's Tsai and Daniilidis fail by 157-260 mm
// (relative rotations reach pi).
TEST(HandEyeClosedForm, RecoverTruthExactlyOnFullCircleSet) {
  for (Mode mode : {Mode::EyeInHand, Mode::EyeToHand}) {
    const SimulatedData s = noise_free(mode);
    const std::vector<Iso3> P = robot_side(s.measured.T_base_flange, mode);
    const auto& C = s.measured.T_camera_target;
    SolveOptions o;
    o.mode = mode;
    const ClosedFormResult park = solve_park(P, C, o), dq = solve_daniilidis(P, C, o), shah = solve_shah(P, C);
    ASSERT_TRUE(park.ok) << park.message;
    ASSERT_TRUE(dq.ok) << dq.message;
    ASSERT_TRUE(shah.ok) << shah.message;
    const std::string m = mode_name(mode);
    expect_exact(park.X, s.X, 1e-9, "park X " + m);
    expect_exact(park.Z, s.Z, 1e-9, "park Z " + m);
    expect_exact(dq.X, s.X, 1e-9, "daniilidis X " + m);
    expect_exact(dq.Z, s.Z, 1e-9, "daniilidis Z " + m);
    expect_exact(shah.X, s.X, 1e-9, "shah X " + m);
    expect_exact(shah.Z, s.Z, 1e-9, "shah Z " + m);
    // Through the public entry point, refinement included.
    for (const char* method : {"park", "daniilidis", "shah", "refined"}) {
      o.method = method_from_string(method);
      const HandEyeResult r = solve_hand_eye(s.measured, o);
      expect_exact(r.X, s.X, 1e-9, std::string(method) + " X " + m);
      expect_exact(r.Z, s.Z, 1e-9, std::string(method) + " Z " + m);
      EXPECT_LT(r.motion_consistency.translation_rms_mm, 1e-6);
    }
  }
}

// Wide, irregular pose sets: random robot orientations (relative rotations
// anywhere in [0, pi]), including pairs rotating by almost exactly pi.
TEST(HandEyeClosedForm, RecoverTruthOnRandomWideSpreads) {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Iso3 X = Iso3::Identity(), Z = Iso3::Identity();
    X.linear() = random_rotation(rng);
    X.translation() = random_normal3(rng, 0.1);
    Z.linear() = random_rotation(rng);
    Z.translation() = random_normal3(rng, 0.5);
    std::vector<Iso3> P, C;
    for (int i = 0; i < 10; ++i) {
      Iso3 Pi = Iso3::Identity();
      Pi.linear() = random_rotation(rng);
      if (i == 1) Pi.linear() = P[0].linear() * Eigen::AngleAxisd(M_PI - 1e-7, Vec3(1, 2, 3).normalized());
      Pi.translation() = random_normal3(rng, 0.4);
      P.push_back(Pi);
      C.push_back(X.inverse() * Pi.inverse() * Z);
    }
    SolveOptions o;
    for (const ClosedFormResult& r : {solve_park(P, C, o), solve_daniilidis(P, C, o), solve_shah(P, C)}) {
      ASSERT_TRUE(r.ok) << r.message;
      expect_exact(r.X, X, 1e-9, "random X, trial " + std::to_string(trial));
      expect_exact(r.Z, Z, 1e-9, "random Z, trial " + std::to_string(trial));
    }
  }
}

TEST(HandEyeConditioning, DegeneratePoseSetsAreReportedNotSolved) {
  const SimulatedData good = noise_free(Mode::EyeInHand);
  SolveOptions o;
  {
    const Conditioning c = check_conditioning(good.measured.T_base_flange, good.measured.T_camera_target, o);
    EXPECT_TRUE(c.ok) << c.reason;
    EXPECT_GT(c.axis_spread_rad, 0.2);
    EXPECT_EQ(c.n_poses, 24);
  }
  // Fewer than 3 poses.
  {
    PoseData d = good.measured;
    d.T_base_flange.resize(2);
    d.T_camera_target.resize(2);
    EXPECT_THROW(solve_hand_eye(d, o), InputError);
  }
  // A single latitude ring with the camera rotating about one vertical axis
  // only: every relative rotation is about parallel axes.
  {
    SimulationOptions so;
    so.latitudes_rad = {M_PI / 4};
    so.rolls_rad = {0.0};  // one roll: the camera turns about the vertical only
    so.noise = {0, 0, 0, 0};
    so.X = make_transform(Vec3(0.03, 0.01, 0.05), Vec3(0, 0, 0.4));
    Rng rng(3);
    const SimulatedData ring = simulate_half_sphere(so, rng);
    const Conditioning c = check_conditioning(ring.measured.T_base_flange, ring.measured.T_camera_target, o);
    EXPECT_FALSE(c.ok);
    EXPECT_LT(c.axis_spread_rad, 1e-6);
    EXPECT_NE(c.reason.find("parallel"), std::string::npos) << c.reason;
    try {
      solve_hand_eye(ring.measured, o);
      ADD_FAILURE() << "parallel axes accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "qx,qy,qz,qw");
      EXPECT_NE(std::string(e.what()).find("parallel"), std::string::npos) << e.what();
    }
  }
  // Camera rows that do not correspond to the robot rows (shuffled).
  {
    PoseData d = good.measured;
    std::reverse(d.T_camera_target.begin(), d.T_camera_target.begin() + 12);
    try {
      solve_hand_eye(d, o);
      ADD_FAILURE() << "shuffled rows accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("do not correspond"), std::string::npos) << e.what();
    }
  }
  // Near-zero rotations: pure translations of the flange.
  {
    PoseData d;
    const Iso3 X = make_transform(Vec3(0.03, 0.01, 0.05), Vec3(0.1, 0.2, 0.3));
    const Iso3 Z = make_transform(Vec3(0.5, 0, 0), Vec3(0, 0, 0));
    for (int i = 0; i < 6; ++i) {
      Iso3 P = make_transform(Vec3(0.4 + 0.01 * i, 0.02 * i, 0.3), Vec3(0.001 * i, 0, 0));
      d.T_base_flange.push_back(P);
      d.T_camera_target.push_back(X.inverse() * P.inverse() * Z);
    }
    try {
      solve_hand_eye(d, o);
      ADD_FAILURE() << "near-zero rotations accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("barely rotate"), std::string::npos) << e.what();
    }
  }
}

TEST(HandEyeOptions, ValidateNamesTheField) {
  SolveOptions o;
  try {
    o.method = method_from_string("tsai");
    o.validate();
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "method");
  }
  o = SolveOptions{};
  EXPECT_THROW(o.loss = robust_loss_from_string("l1"), InputError);
  o = SolveOptions{};
  o.noise.camera_translation_m = 0;
  EXPECT_THROW(o.validate(), InputError);
}
