#include <gtest/gtest.h>

#include <cmath>

#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/integration.hpp"
#include "metrobot/calibration/sampling.hpp"
#include "metrobot/calibration/selection.hpp"
#include "metrobot/calibration/simulation.hpp"
#include "metrobot/core/error.hpp"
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
  robust.robust_loss = RobustLoss::Cauchy;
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
    ASSERT_TRUE(out[i].ok) << i << " pos " << out[i].position_error_m << " rot " << out[i].rotation_error_rad << " q "
                           << out[i].q.transpose();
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

// --- Trust: refuse what cannot be identified, flag what must not be used ---

TEST(Identification, FewerEquationsThanParametersAreRefused) {
  // Each configuration gives at most 6 independent equations (the pose of
  // the rigid marker body) plus 3M - 6 once for its shape: 3 UR10e
  // configurations give 6*3 + 15 = 33 for 45 parameters. The old code
  // "identified 33 of 45" and wrote a model that only looked fitted.
  Rig ur = load("ur10e.urdf", "tool0");
  Rig panda = load("panda.urdf", "panda_link8");
  EXPECT_EQ(min_configurations(ur.model), 5);     // (45 - 15) / 6
  EXPECT_EQ(min_configurations(panda.model), 6);  // ceil((49 - 15) / 6)
  Rng rng(111);
  SimulationOptions so;
  TrueRobot truth = make_true_robot(ur.chain, ur.markers, so, rng);
  auto three = simulate_measurements(truth, sample(ur, 3, rng), so, rng);
  EXPECT_EQ(max_independent_equations(ur.model, three), 33);
  try {
    identify(ur.model, three);
    FAIL() << "3 configurations for 45 parameters were not refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "measurements");
    EXPECT_NE(std::string(e.what()).find("at least 5 configurations"), std::string::npos) << e.what();
  }
  // Occluded markers count less: 2 seen markers give 6, 1 gives 3.
  three[0].markers[0] = Vec3::Constant(NAN);
  for (int m = 1; m < 7; ++m) three[1].markers[m] = Vec3::Constant(NAN);
  EXPECT_EQ(max_independent_equations(ur.model, three), 6 + 3 + 6 + 15);
  // The bound is not the refusal's only use: enough configurations pass.
  so.tracker_noise_m = 0;
  auto many = simulate_measurements(truth, sample(ur, 30, rng), so, rng);
  EXPECT_NO_THROW(identify(ur.model, many));
}

TEST(Identification, NoiseFloorMatchesSampledTrackerNoise) {
  // Independent check of the chi-3 formulas by sampling.
  Rng rng(112);
  std::normal_distribution<double> N(0.0, 0.2e-3);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double d = 1e3 * Vec3(N(rng), N(rng), N(rng)).norm();
    s += d;
    s2 += d * d;
  }
  const ErrorStats f = noise_floor(0.2e-3);
  EXPECT_NEAR(f.mean_mm, s / n, 0.002);
  EXPECT_NEAR(f.rms_mm, std::sqrt(s2 / n), 0.002);
  EXPECT_NEAR(f.rms_mm, 0.3464, 1e-4);
}

namespace {
struct Assessed {
  IdentificationResult result;
  Verification before, after, truth_after;
  double predicted_rms_m = 0;
  Reliability reliability;
};
Assessed assess(const Rig& s, const std::vector<Eigen::VectorXd>& qcal, const std::vector<Eigen::VectorXd>& qval,
                const SimulationOptions& so, Rng& rng, ReliabilityOptions ro = {}) {
  TrueRobot truth = make_true_robot(s.chain, s.markers, so, rng);
  auto cal = simulate_measurements(truth, qcal, so, rng);
  std::vector<Observation> val_truth;
  auto val = simulate_measurements(truth, qval, so, rng, &val_truth);
  Assessed a;
  a.result = identify(s.model, cal);
  a.before = verify(s.model, a.result.T_tracker_base_fit, s.model.nominal_values(), val);
  a.after = verify(s.model, a.result.T_tracker_base_fit, a.result.values, val);
  a.truth_after = verify(s.model, a.result.T_tracker_base_fit, a.result.values, val_truth);
  a.predicted_rms_m = predicted_rms_error(s.model, a.result, qval);
  a.reliability = assess_reliability(s.model, a.result, &a.before, &a.after, a.predicted_rms_m, ro);
  return a;
}
bool mentions(const Reliability& r, const std::string& what) {
  for (const auto& i : r.issues)
    if (i.find(what) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST(Reliability, WellConditionedCalibrationIsReliable) {
  for (auto [urdf, tip] : {std::pair{"panda.urdf", "panda_link8"}, std::pair{"ur10e.urdf", "tool0"}}) {
    Rig s = load(urdf, tip);
    Rng rng(113);
    auto qcal = sample(s, 80, rng), qval = sample(s, 30, rng);
    ReliabilityOptions ro;
    ro.noise_m = 0.2e-3;  // the simulated noise
    Assessed a = assess(s, qcal, qval, SimulationOptions{}, rng, ro);
    EXPECT_TRUE(a.reliability.reliable) << urdf << ": "
                                        << (a.reliability.issues.empty() ? "" : a.reliability.issues[0]);
    EXPECT_LT(a.result.condition, ro.max_condition) << urdf;
    EXPECT_LT(a.truth_after.overall.mean_mm, 0.1) << urdf;
  }
}

TEST(Reliability, ScanOnlyDataAreIllConditionedAndFlagged) {
  // The tool always looking at one point from a half-sphere: some parameter
  // combinations are barely excited (the issue: condition 1.85e7, exit 0).
  // Selection sees the condition at the nominal model; identification of a
  // UR10e on such data cannot fix a marker coordinate and holds it at
  // nominal, which leaves a millimetre error on validation: unreliable.
  Rig s = load("ur10e.urdf", "tool0");
  Rng rng(114);
  SamplingOptions so;
  so.sampler = Sampler::Scan;
  auto qcal = sample_configurations(s.robot, s.chain, s.markers, 40, so, rng).configurations;
  auto js = candidate_jacobians(s.model, qcal);
  std::vector<int> all(qcal.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  EXPECT_GT(identifiability(js, all, column_scale(js)).condition, ReliabilityOptions{}.max_condition);
  auto qval = sample_configurations(s.robot, s.chain, s.markers, 30, so, rng).configurations;
  Assessed a = assess(s, qcal, qval, SimulationOptions{}, rng);
  EXPECT_FALSE(a.result.unidentifiable.empty());
  EXPECT_FALSE(a.reliability.reliable);
  EXPECT_TRUE(mentions(a.reliability, "held at nominal"));
  // Well-spread configurations are five orders of magnitude better.
  auto qr = sample(s, 40, rng);
  auto jr = candidate_jacobians(s.model, qr);
  EXPECT_LT(identifiability(jr, all, column_scale(jr)).condition, 100.0);
}

TEST(Reliability, ValidationFarBeyondNoiseAndUncertaintyIsFlagged) {
  // Holding a parameter the truth needs (marker 1 x, 4 mm off in the
  // simulation) leaves an error neither noise nor covariance explains.
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(118);
  auto qcal = sample(s, 60, rng), qval = sample(s, 30, rng);
  SimulationOptions so;
  TrueRobot truth = make_true_robot(s.chain, s.markers, so, rng);
  truth.markers[0].x() += 4e-3;
  Rng r2(119);
  auto cal = simulate_measurements(truth, qcal, so, r2);
  auto val = simulate_measurements(truth, qval, so, r2);
  IdentificationResult res = identify(s.model, cal);
  const Verification before = verify(s.model, res.T_tracker_base_fit, s.model.nominal_values(), val);
  const double pred = predicted_rms_error(s.model, res, qval);
  Verification after = verify(s.model, res.T_tracker_base_fit, res.values, val);
  EXPECT_TRUE(assess_reliability(s.model, res, &before, &after, pred).reliable);
  // Now the same identification with marker1.x forced back to nominal.
  res.values[s.model.index_of("marker1.x")] = s.model.parameters()[s.model.index_of("marker1.x")].nominal;
  after = verify(s.model, res.T_tracker_base_fit, res.values, val);
  Reliability r = assess_reliability(s.model, res, &before, &after, pred);
  EXPECT_FALSE(r.reliable);
  EXPECT_TRUE(mentions(r, "times what tracker noise and parameter uncertainty predict"));
}

TEST(Reliability, ResidualFarBeyondTheStatedNoiseIsFlagged) {
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(115);
  auto qcal = sample(s, 60, rng), qval = sample(s, 20, rng);
  ReliabilityOptions ro;
  ro.noise_m = 0.02e-3;  // the user claims a tracker 10x better than the 0.2 mm simulated
  Assessed a = assess(s, qcal, qval, SimulationOptions{}, rng, ro);
  EXPECT_FALSE(a.reliability.reliable);
  EXPECT_TRUE(mentions(a.reliability, "times the stated tracker noise"));
  ro.noise_m = 0.2e-3;  // the true noise: no such issue
  EXPECT_TRUE(assess_reliability(s.model, a.result, &a.before, &a.after, a.predicted_rms_m, ro).reliable);
}

TEST(Reliability, WorseThanNominalOnValidationIsFlagged) {
  // A nearly nominal robot and a calibration that came out wrong by 3 mrad on
  // a joint offset: on validation it is worse than no calibration at all.
  Rig s = load("panda.urdf", "panda_link8");
  Rng rng(116);
  auto qval = sample(s, 20, rng);
  SimulationOptions so;
  so.origin_translation_sigma_m = 0.05e-3;
  so.origin_rotation_sigma_rad = 0.05e-3;
  so.joint_offset_sigma_rad = 0.05e-3;
  so.marker_sigma_m = 0.05e-3;
  TrueRobot truth = make_true_robot(s.chain, s.markers, so, rng);
  auto val = simulate_measurements(truth, qval, so, rng);
  IdentificationResult bad;
  bad.values = s.model.nominal_values();
  bad.values[s.model.index_of("panda_joint2.offset")] += 3e-3;
  ASSERT_TRUE(fit_base(s.model, s.model.nominal_values(), val, bad.T_tracker_base_fit));
  const Verification before = verify(s.model, bad.T_tracker_base_fit, s.model.nominal_values(), val);
  const Verification after = verify(s.model, bad.T_tracker_base_fit, bad.values, val);
  ASSERT_GT(after.overall.rms_mm, before.overall.rms_mm);
  ReliabilityOptions ro;
  ro.noise_m = so.tracker_noise_m;
  Reliability r = assess_reliability(s.model, bad, &before, &after, 0.0, ro);
  EXPECT_FALSE(r.reliable);
  EXPECT_TRUE(mentions(r, "worse than the nominal"));
  // The same numbers the other way round raise nothing.
  EXPECT_TRUE(assess_reliability(s.model, bad, &after, &before, 0.0, ro).reliable);
}

TEST(Integration, CompensationOfNominalCommandsStaysOnTheTaughtBranch) {
  // Nominal commands on a robot calibrated from simulated tracker data: the
  // compensated command must reach the pose the nominal model gives the
  // command (the user's intent) with a few-mrad change, never a
  // reconfiguration. The old compensation (multi-start IK with a null-space
  // pull to mid-range) moved Panda joints by up to 2.17 rad.
  for (auto [urdf, tip] : {std::pair{"panda.urdf", "panda_link8"}, std::pair{"ur10e.urdf", "tool0"}}) {
    Rig s = load(urdf, tip);
    Rng rng(918);
    SimulationOptions so;  // 0.2 mm tracker noise
    TrueRobot truth = make_true_robot(s.chain, s.markers, so, rng);
    auto res = identify(s.model, simulate_measurements(truth, sample(s, 80, rng), so, rng));
    KinematicChain cal = calibrated_chain(s.model, res.values);
    std::vector<Eigen::VectorXd> qcmd;
    for (auto& q : sample(s, 60, rng)) {
      // Room for the correction at the limits, and away from singularities
      // (near one, any correction needs large joint changes: 0.09 rad at a
      // UR10e command with sigma_min 0.07).
      q = q.cwiseMax((s.chain.lower().array() + 0.05).matrix()).cwiseMin((s.chain.upper().array() - 0.05).matrix());
      if (singularity_measures(s.chain, q).sigma_min > 0.1 && qcmd.size() < 20) qcmd.push_back(q);
    }
    ASSERT_EQ(qcmd.size(), 20u) << urdf;
    std::vector<Iso3> targets;
    for (auto& q : qcmd) targets.push_back(forward_kinematics(s.chain, q));
    auto out = compensate(cal, targets, qcmd, rng);
    double worst_dq = 0;
    for (size_t i = 0; i < out.size(); ++i) {
      ASSERT_TRUE(out[i].ok) << urdf << " target " << i << ": " << out[i].reason;
      const double dq = (out[i].q - qcmd[i]).cwiseAbs().maxCoeff();
      EXPECT_NEAR(out[i].max_joint_change_rad, dq, 1e-15);
      worst_dq = std::max(worst_dq, dq);
      // Independent check of the reached pose: calibrated FK at the command.
      const Iso3 T = forward_kinematics(cal, out[i].q);
      EXPECT_LT((T.translation() - targets[i].translation()).norm(), 1e-6) << urdf << " " << i;  // 1e-3 mm
      EXPECT_LT(rotation_angle(T.linear(), targets[i].linear()), 1e-6) << urdf << " " << i;
    }
    EXPECT_LT(worst_dq, 0.05) << urdf;
    EXPECT_GT(worst_dq, 1e-4) << urdf << ": the calibration should need some correction";
  }
}

TEST(Integration, CompensationRefusesATargetOnAnotherBranch) {
  // A UR10e pose taught with one elbow configuration, asked for from a seed
  // half a radian away: reaching it means reconfiguring, which is refused.
  Rig s = load("ur10e.urdf", "tool0");
  Eigen::VectorXd qa(6), seed(6);
  qa << 0.3, -1.2, 1.4, -1.6, -1.5, 0.2;
  seed = qa;
  seed[1] += 0.5;
  seed[2] -= 0.6;
  Rng rng(919);
  auto out = compensate(s.chain, {forward_kinematics(s.chain, qa)}, {seed}, rng);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(out[0].ok);
  EXPECT_GT(out[0].max_joint_change_rad, 0.1);
  EXPECT_NE(out[0].reason.find("joint change"), std::string::npos) << out[0].reason;
  // With the bound raised the same solve is accepted and reaches the pose.
  CompensationOptions wide;
  wide.max_joint_change_rad = 3.0;
  auto ok = compensate(s.chain, {forward_kinematics(s.chain, qa)}, {seed}, rng, wide);
  EXPECT_TRUE(ok[0].ok) << ok[0].reason;
  EXPECT_LT(ok[0].position_error_m, 1e-6);
}

TEST(Integration, CompensationRefusesASolutionBeyondTheWristSingularity) {
  // Seed with the UR10e wrist slightly bent one way (q5 = +0.03 rad), target
  // taught with it bent the other way (q5 = -0.03): the joint change is only
  // 0.06 rad, under the 0.1 rad bound, but the wrist passes through its
  // singularity (q5 = 0) and the Jacobian determinant changes sign: another
  // wrist branch, refused. The same small change that keeps the sign
  // (q5 = +0.09) is accepted.
  Rig s = load("ur10e.urdf", "tool0");
  Eigen::VectorXd seed(6);
  seed << 0.3, -1.2, 1.4, -1.6, 0.03, 0.2;
  auto det = [&](const Eigen::VectorXd& q) { return Eigen::MatrixXd(geometric_jacobian(s.chain, q)).determinant(); };
  Eigen::VectorXd flipped = seed, same = seed;
  flipped[4] = -0.03;
  same[4] = 0.09;
  ASSERT_LT(det(seed) * det(flipped), 0);  // independent check of the premise
  ASSERT_GT(det(seed) * det(same), 0);
  Rng rng(920);
  auto out =
      compensate(s.chain, {forward_kinematics(s.chain, flipped), forward_kinematics(s.chain, same)}, {seed, seed}, rng);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FALSE(out[0].ok);
  EXPECT_LT(out[0].max_joint_change_rad, 0.1) << "the bound alone would have accepted it";
  EXPECT_LT(out[0].position_error_m, 1e-6) << "the pose itself was reached";
  EXPECT_LT(det(seed) * det(out[0].q), 0);
  EXPECT_NE(out[0].reason.find("determinant"), std::string::npos) << out[0].reason;
  EXPECT_TRUE(out[1].ok) << out[1].reason;
  EXPECT_NEAR(out[1].max_joint_change_rad, 0.06, 1e-6);
}

TEST(Sampling, ClearanceDecidesWhichConfigurationsAreAccepted) {
  Rig s = load("panda.urdf", "panda_link8");
  auto lowest_marker = [&](const std::vector<Eigen::VectorXd>& qs) {
    double zmin = INFINITY;
    for (const auto& q : qs) {
      const Iso3 T = forward_kinematics(s.chain, q);
      for (const Vec3& m : s.markers) zmin = std::min(zmin, (T * m).z());
    }
    return zmin;
  };
  SamplingOptions def, high;
  high.clearance_m = 0.30;
  Rng a(120), b(120);
  auto rd = sample_configurations(s.robot, s.chain, s.markers, 40, def, a);
  auto rh = sample_configurations(s.robot, s.chain, s.markers, 40, high, b);
  EXPECT_GE(lowest_marker(rd.configurations), 0.05);
  EXPECT_LT(lowest_marker(rd.configurations), 0.30);  // the default accepts markers below 0.3 m ...
  EXPECT_GE(lowest_marker(rh.configurations), 0.30);  // ... the raised clearance does not
  EXPECT_GT(rh.rejected_table, rd.rejected_table);
  // A table 0.2 m up with the default clearance: everything above 0.25 m.
  SamplingOptions table;
  table.table_height_m = 0.2;
  Rng c(120);
  EXPECT_GE(lowest_marker(sample_configurations(s.robot, s.chain, s.markers, 20, table, c).configurations), 0.25);
}

TEST(Sampling, ScanCenterAndRadiusPlaceTheTool) {
  Rig s = load("panda.urdf", "panda_link8");
  SamplingOptions so;
  so.sampler = Sampler::Scan;
  so.scan_center_m = Vec3(0.35, 0.25, 0.25);
  so.scan_radius_m = 0.3;
  Rng rng(121);
  for (const auto& q : sample_configurations(s.robot, s.chain, s.markers, 10, so, rng).configurations) {
    const Iso3 T = forward_kinematics(s.chain, q);
    const Vec3 to_center = so.scan_center_m - T.translation();
    EXPECT_NEAR(to_center.norm(), 0.3, 1e-5);
    EXPECT_NEAR(T.linear().col(2).dot(to_center.normalized()), 1.0, 1e-6);  // tool z looks at the centre
  }
  so.scan_radius_m = 0.01;
  EXPECT_THROW(
      {
        try {
          so.validate();
        } catch (const InputError& e) {
          EXPECT_EQ(e.field(), "scan_radius_m");
          throw;
        }
      },
      InputError);
}
