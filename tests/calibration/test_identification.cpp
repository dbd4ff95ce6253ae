#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/integration.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/selection.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::calib;

namespace {
const std::string kData = METROBOT_DATA_DIR;

struct Rig {
  RobotModel robot;
  KinematicChain chain;
  std::vector<Vec3> markers;
  CalibrationModel model;
};

Rig load(const std::string& urdf, const std::string& tip, std::vector<Vec3> markers = {}) {
  auto robot = RobotModel::from_urdf_file(kData + "/robots/" + urdf);
  auto chain = robot.chain(tip);
  if (markers.empty()) markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  auto model = CalibrationModel::build(chain, markers, MeasurementKind::Points);
  return {robot, chain, markers, model};
}

std::vector<Eigen::VectorXd> sample(const Rig& s, int n, Rng& rng) {
  SamplingOptions so;
  return sample_configurations(s.robot, s.chain, s.markers, n, so, rng).configurations;
}

struct Trial {
  Verification before, after;  // against noise-free truth
  IdentificationResult result;
  double predicted_rms_mm = 0;
};

Trial run_trial(const Rig& s, const std::vector<Eigen::VectorXd>& qcal, const std::vector<Eigen::VectorXd>& qval,
                const SimulationOptions& so, Rng& rng, const IdentifyOptions& io = {}) {
  TrueRobot truth = make_true_robot(s.chain, s.markers, so, rng);
  auto cal = simulate_measurements(truth, qcal, so, rng);
  std::vector<Observation> val_truth;
  simulate_measurements(truth, qval, so, rng, &val_truth);
  Trial t;
  t.result = identify(s.model, cal, io);
  t.before = verify(s.model, t.result.T_tracker_base_fit, s.model.nominal_values(), val_truth);
  t.after = verify(s.model, t.result.T_tracker_base_fit, t.result.values, val_truth);
  t.predicted_rms_mm = 1e3 * predicted_rms_error(s.model, t.result, qval);
  return t;
}
}  // namespace

TEST(Identification, ZeroNoiseRecoversTheTrueRobotExactly) {
  // Completeness: the true robot has 6-dof errors on every joint origin
  // (fixed joints too) and offsets; the 49/45-parameter model must fit it.
  for (auto [urdf, tip] : {std::pair{"panda.urdf", "panda_link8"}, std::pair{"ur10e.urdf", "tool0"}}) {
    Rig s = load(urdf, tip);
    Rng rng(101);
    auto qcal = sample(s, 60, rng), qval = sample(s, 40, rng);
    SimulationOptions so;
    so.tracker_noise_m = 0;
    Trial t = run_trial(s, qcal, qval, so, rng);
    EXPECT_TRUE(t.result.converged) << t.result.termination;
    EXPECT_TRUE(t.result.unidentifiable.empty());
    EXPECT_GT(t.before.overall.mean_mm, 1.0) << urdf;
    EXPECT_LT(t.after.overall.mean_mm, 1e-3) << urdf;
    EXPECT_LT(t.after.overall.max_mm, 1e-3) << urdf;
  }
}

TEST(Identification, TrackerNoiseOfPoint2mmGivesBelowPoint1mmOnValidation) {
  for (auto [urdf, tip] : {std::pair{"panda.urdf", "panda_link8"}, std::pair{"ur10e.urdf", "tool0"}}) {
    Rig s = load(urdf, tip);
    Rng rng(202);
    auto pool = sample(s, 400, rng);
    auto sel = select_configurations(s.model, pool, 100);
    std::vector<Eigen::VectorXd> qcal;
    for (int i : sel.selected) qcal.push_back(pool[i]);
    auto qval = sample(s, 60, rng);
    SimulationOptions so;  // 0.2 mm per axis
    Trial t = run_trial(s, qcal, qval, so, rng);
    EXPECT_GT(t.before.overall.mean_mm, 2.0) << urdf;
    EXPECT_LT(t.after.overall.mean_mm, 0.1) << urdf;
    // The residual matches the simulated noise (per coordinate).
    EXPECT_NEAR(1e3 * t.result.sigma_m, 0.2, 0.02);
  }
}

TEST(Identification, ReportedUncertaintyIsHonest) {
  // Over 20 seeded trials the validation error predicted from the parameter
  // covariance matches the observed one against truth.
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(303);
  double obs2 = 0, pred2 = 0;
  for (int trial = 0; trial < 20; ++trial) {
    auto qcal = sample(s, 80, rng), qval = sample(s, 30, rng);
    Trial t = run_trial(s, qcal, qval, SimulationOptions{}, rng);
    obs2 += t.after.overall.rms_mm * t.after.overall.rms_mm;
    pred2 += t.predicted_rms_mm * t.predicted_rms_mm;
  }
  const double ratio = std::sqrt(obs2 / pred2);
  EXPECT_GT(ratio, 0.7);
  EXPECT_LT(ratio, 1.5);
}

TEST(Identification, OcclusionsAreSkippedAndOutliersHandledByRobustLoss) {
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(404);
  auto qcal = sample(s, 100, rng), qval = sample(s, 40, rng);
  SimulationOptions so;
  so.occlusion_probability = 0.2;
  so.outlier_probability = 0.03;
  so.outlier_magnitude_m = 8e-3;
  Rng r1(9), r2(9);
  Trial plain = run_trial(s, qcal, qval, so, r1);
  IdentifyOptions robust;
  robust.robust_loss = "cauchy";
  robust.robust_scale_m = 0.5e-3;
  Trial rob = run_trial(s, qcal, qval, so, r2, robust);
  EXPECT_LT(plain.result.n_observations, 100 * 7 * 0.9);  // occluded markers were dropped
  EXPECT_LT(rob.after.overall.mean_mm, 0.1);
  EXPECT_LT(rob.after.overall.mean_mm, 0.6 * plain.after.overall.mean_mm);
}

TEST(Identification, JointThatNeverMovesIsNamedAndHeldAtNominal) {
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(505);
  auto qcal = sample(s, 100, rng), qval = sample(s, 40, rng);
  for (auto& q : qcal) q[6] = 0.3;  // joint 7 stuck
  for (auto& q : qval) q[6] = 0.3;
  SimulationOptions so;
  so.tracker_noise_m = 0;
  Trial t = run_trial(s, qcal, qval, so, rng);
  ASSERT_FALSE(t.result.unidentifiable.empty());
  bool names_joint7 = false;
  for (const auto& h : t.result.unidentifiable) {
    EXPECT_EQ(t.result.values[h.index], s.model.parameters()[h.index].nominal);  // held at nominal
    names_joint7 |= h.reason.find("panda_joint7") != std::string::npos;
  }
  EXPECT_TRUE(names_joint7);
  EXPECT_EQ(int(t.result.estimated.size() + t.result.unidentifiable.size()), s.model.n_free());
  // The rest is identified: on configurations with the same stuck joint the model is exact.
  EXPECT_LT(t.after.overall.max_mm, 1e-3);
}

TEST(Identification, MarkerLayoutHidingATiltIsReported) {
  // A single marker on the last joint axis: a tilt of that axis moves the
  // marker exactly like a shift of the axis, so one of the two cannot be
  // identified. (Several markers at different heights on the axis would
  // separate them.)
  std::vector<Vec3> line = {Vec3(0, 0, 0.1)};
  Rig s = load("panda.urdf", "panda_link8", line);
  Rng rng(606);
  auto qcal = sample(s, 80, rng), qval = sample(s, 30, rng);
  SimulationOptions so;
  so.tracker_noise_m = 0;
  so.marker_sigma_m = 0;  // keep the markers exactly colinear
  Trial t = run_trial(s, qcal, qval, so, rng);
  EXPECT_FALSE(t.result.unidentifiable.empty());
  for (const auto& h : t.result.unidentifiable) EXPECT_NE(h.reason.find("not identifiable"), std::string::npos);
  // The true axis is not exactly through the marker, so holding the hidden
  // parameter costs a few micrometres, no more.
  EXPECT_LT(t.after.overall.max_mm, 0.05);
}

TEST(Identification, ParallelAxesStayContinuous) {
  // UR joints 2-4 are parallel. Tilt them slightly in the true robot (the
  // case where DH's d parameter jumps to ~offset/tilt) and check that the
  // identified parameters stay small and vary continuously with the tilt.
  Rig s = load("ur10e.urdf", "tool0");
  Rng rng(707);
  auto qcal = sample(s, 80, rng), qval = sample(s, 20, rng);
  SimulationOptions so;
  so.tracker_noise_m = 0;
  std::vector<Eigen::VectorXd> sol;
  for (double tilt : {-1e-4, 1e-4}) {
    Rng r(5);
    TrueRobot truth = make_true_robot(s.chain, s.markers, so, r);
    for (auto& j : truth.chain.joints)
      if (j.name == "elbow_joint") j.origin.linear() = j.origin.linear() * rotation_exp(Vec3(tilt, 0, 0));
    auto cal = simulate_measurements(truth, qcal, so, r);
    auto res = identify(s.model, cal);
    std::vector<Observation> vt;
    simulate_measurements(truth, qval, so, r, &vt);
    EXPECT_LT(verify(s.model, res.T_tracker_base_fit, res.values, vt).overall.max_mm, 1e-3);
    Eigen::VectorXd v = res.values - s.model.nominal_values();
    EXPECT_LT(v.cwiseAbs().maxCoeff(), 0.02) << "a parameter blew up";
    sol.push_back(v);
  }
  EXPECT_LT((sol[0] - sol[1]).cwiseAbs().maxCoeff(), 2e-3);  // continuous through tilt = 0
}

TEST(Selection, SelectedConfigurationsBeatRandomOnes) {
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(808);
  auto pool = sample(s, 300, rng);
  auto qval = sample(s, 40, rng);
  const int K = 30;
  auto sel = select_configurations(s.model, pool, K);
  std::vector<Eigen::VectorXd> qsel;
  for (int i : sel.selected) qsel.push_back(pool[i]);
  auto js = candidate_jacobians(s.model, pool);
  auto scale = column_scale(js);
  double err_sel = 0, err_rand = 0, o1_rand = 0;
  const int trials = 6;
  for (int t = 0; t < trials; ++t) {
    std::vector<int> idx(pool.size());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = int(i);
    std::shuffle(idx.begin(), idx.end(), rng);
    idx.resize(K);
    std::vector<Eigen::VectorXd> qr;
    for (int i : idx) qr.push_back(pool[i]);
    o1_rand += identifiability(js, idx, scale).O1 / trials;
    Rng a(1000 + t), b(1000 + t);  // same true robot and noise for both sets
    err_sel += run_trial(s, qsel, qval, SimulationOptions{}, a).after.overall.rms_mm / trials;
    err_rand += run_trial(s, qr, qval, SimulationOptions{}, b).after.overall.rms_mm / trials;
  }
  EXPECT_GT(sel.index.O1, o1_rand);
  EXPECT_LT(err_sel, err_rand);
}

TEST(Integration, CompensationReachesTargetsOnTheCalibratedRobot) {
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(909);
  auto qcal = sample(s, 80, rng);
  SimulationOptions so;
  so.tracker_noise_m = 0;
  TrueRobot truth = make_true_robot(s.chain, s.markers, so, rng);
  auto res = identify(s.model, simulate_measurements(truth, qcal, so, rng));
  KinematicChain cal = calibrated_chain(s.model, res.values);
  // Targets = where the nominal controller believes it sends the tool.
  // Commands off the joint limits (compensation may need a little room) and
  // away from singularities (where no IK is well conditioned).
  std::vector<Eigen::VectorXd> qcmd;
  for (auto& q : sample(s, 60, rng)) {
    q = q.cwiseMax((s.chain.lower().array() + 0.05).matrix()).cwiseMin((s.chain.upper().array() - 0.05).matrix());
    if (singularity_measures(s.chain, q).sigma_min > 0.05 && qcmd.size() < 15) qcmd.push_back(q);
  }
  ASSERT_EQ(qcmd.size(), 15u);
  std::vector<Iso3> targets;
  for (auto& q : qcmd) targets.push_back(forward_kinematics(s.chain, q));
  auto out = compensate(cal, targets, qcmd, rng);
  const Iso3 T_tb = res.T_tracker_base(s.model);
  for (size_t i = 0; i < out.size(); ++i) {
    ASSERT_TRUE(out[i].ok) << i << " pos " << out[i].position_error_m << " rot " << out[i].rotation_error_rad
                           << " q " << out[i].q.transpose();
    EXPECT_LT(out[i].position_error_m, 1e-6);
    // Independent check on the *true* robot: a marker lands where the
    // calibrated model says, and the uncompensated command misses by mm.
    Observation after = true_observation(truth, out[i].q);
    const Vec3 want = T_tb * (targets[i] * s.model.markers(res.values)[0]);
    EXPECT_LT((after.markers[0] - want).norm(), 1e-5);
    Observation before = true_observation(truth, qcmd[i]);
    EXPECT_GT((before.markers[0] - want).norm(), 2e-4);
  }
}
