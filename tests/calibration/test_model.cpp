#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "metrobot/calibration/model.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/robot/kinematics.hpp"

using namespace metrobot;
using namespace metrobot::calib;

namespace {
const std::string kData = METROBOT_DATA_DIR;

struct Case {
  const char* urdf;
  const char* tip;
  int points_count;  // 4N + 3*7
  int pose_count;    // 4N + 6
};
const Case kCases[] = {{"panda.urdf", "panda_link8", 49, 34}, {"ur10e.urdf", "tool0", 45, 30}};

Eigen::VectorXd random_q(const KinematicChain& c, Rng& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  Eigen::VectorXd q(c.dof());
  for (int i = 0; i < c.dof(); ++i) q[i] = c.lower()[i] + U(rng) * (c.upper()[i] - c.lower()[i]);
  return q;
}

int rank_of(Eigen::MatrixXd A) {
  for (int c = 0; c < A.cols(); ++c) A.col(c).normalize();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A);
  auto s = svd.singularValues();
  int r = 0;
  for (int i = 0; i < s.size(); ++i) r += s[i] > 1e-9 * s[0];
  return r;
}

Eigen::MatrixXd stacked(const CalibrationModel& m, const std::vector<int>& cols, unsigned seed, int n) {
  Rng rng(seed);
  Eigen::MatrixXd A(m.residual_rows() * n, cols.size());
  Eigen::VectorXd v = m.nominal_values();
  for (int i = 0; i < n; ++i) {
    Eigen::MatrixXd J;
    m.jacobian(Iso3::Identity(), v, random_q(m.chain(), rng), cols, J);
    A.middleRows(i * m.residual_rows(), m.residual_rows()) = J;
  }
  return A;
}
}  // namespace

TEST(CalibrationModel, MinimalCountsFollow4NPlus3MAnd4NPlus6) {
  auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  ASSERT_EQ(markers.size(), 7u);
  for (const Case& c : kCases) {
    auto robot = RobotModel::from_urdf_file(kData + "/robots/" + c.urdf);
    auto chain = robot.chain(c.tip);
    auto pm = CalibrationModel::build(chain, markers, MeasurementKind::Points);
    EXPECT_EQ(pm.n_free(), c.points_count) << c.urdf << "\n" << pm.describe();
    EXPECT_EQ(pm.expected_minimal_count(), c.points_count);
    EXPECT_TRUE(pm.rules_verified()) << pm.describe();
    auto fm = CalibrationModel::build(chain, {}, MeasurementKind::FullPose);
    EXPECT_EQ(fm.n_free(), c.pose_count) << c.urdf << "\n" << fm.describe();
    EXPECT_TRUE(fm.rules_verified());
  }
}

TEST(CalibrationModel, MinimalSetIsFullRankAndComplete) {
  // Independent of the model's own check: other random configurations, and
  // every candidate parameter (the full redundant set) as the reference rank.
  auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  for (const Case& c : kCases) {
    auto robot = RobotModel::from_urdf_file(kData + "/robots/" + c.urdf);
    for (auto kind : {MeasurementKind::Points, MeasurementKind::FullPose}) {
      auto m = CalibrationModel::build(robot.chain(c.tip), markers, kind);
      std::vector<int> all(m.n_candidates());
      for (int i = 0; i < m.n_candidates(); ++i) all[i] = i;
      const int r_free = rank_of(stacked(m, m.free_indices(), 1234, 40));
      const int r_all = rank_of(stacked(m, all, 1234, 40));
      EXPECT_EQ(r_free, m.n_free()) << c.urdf;
      EXPECT_EQ(r_all, m.n_free()) << c.urdf << ": a dropped parameter carries information";
      // Minimal: removing any free parameter loses rank.
      auto fr = m.free_indices();
      for (size_t k = 0; k < fr.size(); k += 5) {
        auto less = fr;
        less.erase(less.begin() + k);
        EXPECT_LT(rank_of(stacked(m, less, 99, 40)) + 0, r_all + 0) << m.parameters()[fr[k]].name;
      }
    }
  }
}

TEST(CalibrationModel, AnalyticJacobianMatchesFiniteDifferences) {
  auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  for (const Case& c : kCases) {
    auto robot = RobotModel::from_urdf_file(kData + "/robots/" + c.urdf);
    for (auto kind : {MeasurementKind::Points, MeasurementKind::FullPose}) {
      auto m = CalibrationModel::build(robot.chain(c.tip), markers, kind);
      Rng rng(77);
      std::vector<int> all(m.n_candidates());
      for (int i = 0; i < m.n_candidates(); ++i) all[i] = i;
      for (int t = 0; t < 5; ++t) {
        Eigen::VectorXd v = m.nominal_values();
        std::normal_distribution<double> N(0, 0.01);
        for (int i = 0; i < v.size(); ++i) v[i] += N(rng);  // away from nominal
        Iso3 Tb = make_transform(Vec3(1, 2, 0.5), Vec3(0.3, -0.2, 1.0));
        Eigen::VectorXd q = random_q(m.chain(), rng);
        Eigen::MatrixXd J;
        m.jacobian(Tb, v, q, all, J);
        const double h = 1e-6;
        for (int i = 0; i < m.n_candidates(); ++i) {
          Eigen::VectorXd vp = v, vm = v;
          vp[i] += h;
          vm[i] -= h;
          std::vector<Vec3> pp, pmn;
          Iso3 Tp, Tm;
          m.predict(Tb, vp, q, pp, &Tp);
          m.predict(Tb, vm, q, pmn, &Tm);
          Eigen::VectorXd num(m.residual_rows());
          if (kind == MeasurementKind::Points) {
            for (size_t k = 0; k < pp.size(); ++k) num.segment<3>(3 * k) = (pp[k] - pmn[k]) / (2 * h);
          } else {
            num.head<3>() = (pp[0] - pmn[0]) / (2 * h);
            num.tail<3>() = rotation_log(Tp.linear() * Tm.linear().transpose()) / (2 * h);
          }
          EXPECT_LT((J.col(i) - num).norm(), 1e-6) << m.parameters()[i].name;
        }
        // Joint Jacobian too.
        Eigen::MatrixXd Jq = m.joint_jacobian(Tb, v, q);
        for (int i = 0; i < m.dof(); ++i) {
          Eigen::VectorXd qp = q, qm = q;
          qp[i] += h;
          qm[i] -= h;
          std::vector<Vec3> pp, pmn;
          m.predict(Tb, v, qp, pp);
          m.predict(Tb, v, qm, pmn);
          EXPECT_LT(((pp[0] - pmn[0]) / (2 * h) - Jq.block<3, 1>(0, i)).norm(), 1e-6);
        }
      }
    }
  }
}

TEST(CalibrationModel, CorrectedOriginsReproduceTheModel) {
  // Export round trip: the chain rebuilt from corrected origins, placed at
  // T_tracker_base * base_correction, predicts the same markers.
  auto markers = read_point_list_yaml(kData + "/tools/markers7.yaml", "markers");
  for (const Case& c : kCases) {
    auto robot = RobotModel::from_urdf_file(kData + "/robots/" + c.urdf);
    auto m = CalibrationModel::build(robot.chain(c.tip), markers, MeasurementKind::Points);
    Rng rng(5);
    Eigen::VectorXd v = m.nominal_values();
    std::normal_distribution<double> N(0, 0.003);
    for (int i : m.free_indices()) v[i] += N(rng);
    KinematicChain cal = m.chain();
    for (size_t k = 0; k < cal.joints.size(); ++k) cal.joints[k].origin = m.corrected_origin(int(k), v);
    Iso3 Tb = make_transform(Vec3(1, 2, 0.5), Vec3(0.3, -0.2, 1.0));
    Iso3 Tb_cal = Tb * m.base_correction(v);
    auto mk = m.markers(v);
    for (int t = 0; t < 20; ++t) {
      Eigen::VectorXd q = random_q(m.chain(), rng);
      std::vector<Vec3> pts;
      m.predict(Tb, v, q, pts);
      Iso3 F = Tb_cal * forward_kinematics(cal, q);
      for (size_t k = 0; k < pts.size(); ++k) EXPECT_LT((F * mk[k] - pts[k]).norm(), 1e-12);
    }
  }
}
