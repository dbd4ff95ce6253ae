#pragma once
// Geometric calibration model of a serial chain (seed, section 2: full-pose
// and partial-pose models).
//
//   P_m(q, pi) = T_tracker_base * prod_k [ Origin_k * dT_k(pi_k) * Joint_k(q_k + dq_k) ] * m_m
//
// dT_k = Tr(u t_u) Tr(v t_v) Tr(a t_a) Rot(u, r_u) Rot(v, r_v) Rot(a, r_a) is a
// small, continuous (non-DH) error on the URDF origin of movable joint k,
// expressed in a basis (u, v, a) of the joint frame with a the joint axis.
// The candidate set (7 per joint + 3 per marker, or + 6 for a full-pose tool)
// is reduced to a minimal set by the redundancy rules of the seed (after
// Khalil & Dombre, Modeling, Identification and Control of Robots, ch. 11):
//   - own axis: t_a commutes with the joint (absorbed downstream), r_a is dq;
//   - consecutive axes not parallel: drop the rotation about the previous
//     axis direction (it equals the previous joint offset); u is chosen
//     along the component of the previous axis orthogonal to a;
//   - consecutive axes parallel: drop the translation orthogonal to the
//     common axis and to the common normal (it equals the previous offset);
//   - base: T_tracker_base is held at the rigid point-set fit, its 6 dof are
//     carried by the first joint (axis line, offset) and downstream terms;
//   - tool: the last joint offset is absorbed by the marker positions.
// The result has 4N + 3M parameters (points) or 4N + 6 (full pose) for N
// revolute joints, and is verified numerically (full column rank of the
// column-scaled identification Jacobian, and no rank lost by the drops);
// where the rules do not apply (prismatic joints, unusual geometry) a greedy
// rank-revealing elimination decides instead and says so.
#include <string>
#include <vector>

#include "metrobot/robot/robot_model.hpp"

namespace metrobot::calib {

enum class MeasurementKind { Points, FullPose };

struct Parameter {
  std::string name;    ///< "<joint>.tu", "<joint>.offset", "marker3.x", "tool.rz", ...
  std::string owner;   ///< joint name, "markerN" or "tool"
  std::string kind;    ///< tu tv ta ru rv ra offset | x y z | tx ty tz rx ry rz
  std::string unit;    ///< "m" or "rad"
  double nominal = 0;  ///< nominal value (markers: nominal coordinate)
  bool free = false;   ///< member of the minimal set
  std::string reason;  ///< why it is not free (empty if free)
  int joint_q = -1;    ///< q index of the joint it belongs to (-1: tool/markers)
};

struct ModelOptions {
  /// |sin| of the angle below which two consecutive axes count as parallel.
  double parallel_tolerance = 1e-6;
  /// Relative singular-value threshold of the numeric rank checks.
  double rank_tolerance = 1e-9;
  /// Random configurations used by the numeric check.
  int check_configurations = 24;
  unsigned check_seed = 7;
  void validate() const;
};

class CalibrationModel {
 public:
  /// Builds the model for `chain` with M = markers.size() position markers
  /// (kind Points) or a full-pose tool (kind FullPose, markers ignored).
  static CalibrationModel build(const KinematicChain& chain, const std::vector<Vec3>& markers, MeasurementKind kind,
                                const ModelOptions& options = {});

  const KinematicChain& chain() const { return chain_; }
  MeasurementKind kind() const { return kind_; }
  int n_markers() const { return n_markers_; }
  int dof() const { return chain_.dof(); }
  /// 3M for points, 6 for full pose.
  int residual_rows() const { return kind_ == MeasurementKind::Points ? 3 * n_markers_ : 6; }
  const std::vector<Parameter>& parameters() const { return params_; }
  int n_candidates() const { return static_cast<int>(params_.size()); }
  std::vector<int> free_indices() const;
  int n_free() const;
  /// Expected minimal count 4R + 2P + (3M or 6) (Everett-Hayati-Roth count).
  int expected_minimal_count() const;
  bool rules_verified() const { return rules_verified_; }
  /// Nominal parameter vector (size n_candidates()).
  Eigen::VectorXd nominal_values() const;
  /// Index of a parameter by name, -1 if absent.
  int index_of(const std::string& name) const;

  /// Marker positions in the tracker frame (Points) or tool frame origin
  /// (FullPose, points has one entry) and the tool-link pose T_tracker_tool.
  void predict(const Iso3& T_tracker_base, const Eigen::VectorXd& values, const Eigen::VectorXd& q,
               std::vector<Vec3>& points, Iso3* T_tracker_tool = nullptr) const;

  /// Identification Jacobian d(residual rows)/d(values[cols[j]]), rows as in
  /// residual_rows() (points stacked; full pose: position then rotation in
  /// the tracker frame). Analytic; checked against finite differences in tests.
  /// With `only_marker` >= 0 (Points), J has the 3 rows of that marker only.
  void jacobian(const Iso3& T_tracker_base, const Eigen::VectorXd& values, const Eigen::VectorXd& q,
                const std::vector<int>& cols, Eigen::MatrixXd& J, std::vector<Vec3>* points = nullptr,
                Iso3* T_tracker_tool = nullptr, int only_marker = -1) const;
  /// Jacobian of the marker points with respect to q (3M x N).
  Eigen::MatrixXd joint_jacobian(const Iso3& T_tracker_base, const Eigen::VectorXd& values,
                                 const Eigen::VectorXd& q) const;

  /// Calibrated origin of chain joint k (T_parent_joint including dT_k and the
  /// joint offset folded in), for export. The first movable joint keeps its
  /// nominal origin: its error is folded into base_correction().
  Iso3 corrected_origin(int chain_joint_index, const Eigen::VectorXd& values) const;
  /// T_base_newbase: the calibrated base frame in the nominal base frame
  /// (first-joint axis error folded into the base).
  Iso3 base_correction(const Eigen::VectorXd& values) const;
  /// Marker positions in the tool-link frame from a value vector.
  std::vector<Vec3> markers(const Eigen::VectorXd& values) const;

  /// Human-readable list of the rules applied.
  std::string describe() const;

 private:
  struct Factor {
    enum class Type { Fixed, Trans, Rot, RevoluteJoint, PrismaticJoint } type = Type::Fixed;
    Iso3 fixed = Iso3::Identity();
    Vec3 dir = Vec3::UnitZ();
    int param = -1;    // candidate index (Trans/Rot/joint offset)
    int q_index = -1;  // joints
  };
  template <class Visitor>
  Iso3 walk(const Iso3& T_tracker_base, const Eigen::VectorXd& values, const Eigen::VectorXd& q, Visitor&& visit) const;
  void numeric_check(const ModelOptions& options);

  KinematicChain chain_;
  MeasurementKind kind_ = MeasurementKind::Points;
  int n_markers_ = 0;
  std::vector<Parameter> params_;
  std::vector<Factor> factors_;
  std::vector<int> joint_first_factor_;  // per chain joint: index of its Fixed(origin) factor
  int marker_param0_ = -1;               // index of marker1.x (Points)
  int first_movable_ = -1;               // chain index of the first movable joint
  bool rules_verified_ = false;
};

}  // namespace metrobot::calib
