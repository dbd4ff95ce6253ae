#include "metrobot/calibration/model.hpp"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "metrobot/core/error.hpp"
#include "metrobot/robot/kinematics.hpp"

namespace metrobot::calib {

void ModelOptions::validate() const {
  if (!(parallel_tolerance > 0 && parallel_tolerance < 0.1))
    throw InputError("", 0, "parallel_tolerance", "must be in (0, 0.1)", std::to_string(parallel_tolerance));
  if (!(rank_tolerance > 0 && rank_tolerance < 1e-2))
    throw InputError("", 0, "rank_tolerance", "must be in (0, 1e-2)", std::to_string(rank_tolerance));
  if (check_configurations < 4)
    throw InputError("", 0, "check_configurations", "must be at least 4", std::to_string(check_configurations));
}

namespace {
int numeric_rank(const Eigen::MatrixXd& A, double tol) {
  if (A.cols() == 0) return 0;
  // Singular values of the small triangular factor equal those of A.
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::Index k = std::min(A.rows(), A.cols());
  Eigen::MatrixXd R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R);
  const auto& s = svd.singularValues();
  if (s.size() == 0 || s[0] <= 0) return 0;
  int r = 0;
  for (int i = 0; i < s.size(); ++i)
    if (s[i] > tol * s[0]) ++r;
  return r;
}
}  // namespace

template <class Visitor>
Iso3 CalibrationModel::walk(const Iso3& T0, const Eigen::VectorXd& values, const Eigen::VectorXd& q,
                            Visitor&& visit) const {
  Iso3 T = T0;
  for (const Factor& f : factors_) {
    visit(f, T);
    switch (f.type) {
      case Factor::Type::Fixed:
        T = T * f.fixed;
        break;
      case Factor::Type::Trans:
        T.translation() += T.linear() * (f.dir * values[f.param]);
        break;
      case Factor::Type::Rot:
        T.linear() = T.linear() * Eigen::AngleAxisd(values[f.param], f.dir).toRotationMatrix();
        break;
      case Factor::Type::RevoluteJoint:
        T.linear() = T.linear() * Eigen::AngleAxisd(q[f.q_index] + values[f.param], f.dir).toRotationMatrix();
        break;
      case Factor::Type::PrismaticJoint:
        T.translation() += T.linear() * (f.dir * (q[f.q_index] + values[f.param]));
        break;
    }
  }
  return T;
}

CalibrationModel CalibrationModel::build(const KinematicChain& chain, const std::vector<Vec3>& markers,
                                         MeasurementKind kind, const ModelOptions& options) {
  options.validate();
  CalibrationModel m;
  m.chain_ = chain;
  m.kind_ = kind;
  m.n_markers_ = kind == MeasurementKind::Points ? static_cast<int>(markers.size()) : 0;
  if (kind == MeasurementKind::Points && markers.empty())
    throw InputError("", 0, "markers", "at least one marker is needed for a point model");

  bool rules_apply = true;
  Iso3 T = Iso3::Identity();  // nominal frame at q = 0, base frame
  bool have_prev = false;
  Vec3 prev_axis_w = Vec3::Zero(), prev_origin_w = Vec3::Zero();
  int last_offset_param = -1;
  int qi = 0;
  m.joint_first_factor_.assign(chain.joints.size(), -1);
  auto add_param = [&](const std::string& owner, const std::string& kind_s, const std::string& unit, int joint_q,
                       double nominal = 0.0) {
    Parameter p;
    p.owner = owner;
    p.kind = kind_s;
    p.name = owner + "." + kind_s;
    p.unit = unit;
    p.nominal = nominal;
    p.free = true;
    p.joint_q = joint_q;
    m.params_.push_back(p);
    return static_cast<int>(m.params_.size()) - 1;
  };
  auto drop = [&](int idx, const std::string& why) {
    m.params_[idx].free = false;
    m.params_[idx].reason = why;
  };

  for (size_t k = 0; k < chain.joints.size(); ++k) {
    const Joint& j = chain.joints[k];
    m.joint_first_factor_[k] = static_cast<int>(m.factors_.size());
    Factor fo;
    fo.type = Factor::Type::Fixed;
    fo.fixed = j.origin;
    m.factors_.push_back(fo);
    T = T * j.origin;
    if (!j.movable()) continue;
    if (m.first_movable_ < 0) m.first_movable_ = static_cast<int>(k);
    const Vec3 a = j.axis;
    Vec3 u, v;
    enum { First, Oblique, Parallel, Coincident } rel = First;
    if (have_prev) {
      const Vec3 b = T.linear().transpose() * prev_axis_w;
      const Vec3 c = T.inverse() * prev_origin_w;
      const Vec3 b_perp = b - b.dot(a) * a;
      const Vec3 c_perp = c - c.dot(a) * a;
      // Both drops are exact when their coefficient is non-zero: the rotation
      // about the previous axis direction has weight |b_perp|, the translation
      // orthogonal to the common normal |c_perp| (per metre of reach). Pick
      // the better conditioned one, so that nearly parallel axes (a UR's
      // calibrated joints 2-4) do not leave a near-null direction.
      const bool nearly_parallel =
          b_perp.norm() <= options.parallel_tolerance || (b_perp.norm() < 1e-2 && c_perp.norm() > b_perp.norm());
      if (!nearly_parallel) {
        rel = Oblique;
        u = b_perp.normalized();
      } else {
        if (c_perp.norm() > 1e-9) {
          rel = Parallel;
          u = c_perp.normalized();
        } else {
          rel = Coincident;
          u = any_orthogonal(a);
        }
      }
    } else {
      u = any_orthogonal(a);
    }
    v = a.cross(u).normalized();
    const bool prismatic = j.type == JointType::Prismatic;
    if (prismatic) rules_apply = false;
    const std::string unit_q = prismatic ? "m" : "rad";
    const int p_tu = add_param(j.name, "tu", "m", qi);
    const int p_tv = add_param(j.name, "tv", "m", qi);
    const int p_ta = add_param(j.name, "ta", "m", qi);
    const int p_ru = add_param(j.name, "ru", "rad", qi);
    const int p_rv = add_param(j.name, "rv", "rad", qi);
    const int p_ra = add_param(j.name, "ra", "rad", qi);
    const int p_off = add_param(j.name, "offset", unit_q, qi);
    auto push = [&](Factor::Type t, const Vec3& d, int p) {
      Factor f;
      f.type = t;
      f.dir = d;
      f.param = p;
      m.factors_.push_back(f);
    };
    push(Factor::Type::Trans, u, p_tu);
    push(Factor::Type::Trans, v, p_tv);
    push(Factor::Type::Trans, a, p_ta);
    push(Factor::Type::Rot, u, p_ru);
    push(Factor::Type::Rot, v, p_rv);
    push(Factor::Type::Rot, a, p_ra);
    Factor fj;
    fj.type = prismatic ? Factor::Type::PrismaticJoint : Factor::Type::RevoluteJoint;
    fj.dir = a;
    fj.param = p_off;
    fj.q_index = qi;
    m.factors_.push_back(fj);

    if (!prismatic) {
      drop(p_ta, "translation along the joint's own axis commutes with the joint: absorbed downstream");
      drop(p_ra, "rotation about the joint's own axis is the joint offset");
      switch (rel) {
        case First:
          break;  // base simplification: this joint's axis line and offset carry the base
        case Oblique:
          drop(p_ru,
               "axis not parallel to the previous one: rotation about the previous axis direction "
               "duplicates the previous joint offset");
          break;
        case Parallel:
          drop(p_tv,
               "axis parallel to the previous one: translation orthogonal to the common axis and "
               "to the common normal duplicates the previous joint offset");
          break;
        case Coincident:
          drop(p_off, "axis coincident with the previous one: its offset duplicates the previous offset");
          break;
      }
    }
    last_offset_param = p_off;
    prev_axis_w = T.linear() * a;
    prev_origin_w = T.translation();
    have_prev = true;
    T = T * joint_motion(j, 0.0);
    ++qi;
  }
  if (rules_apply && last_offset_param >= 0 && m.params_[last_offset_param].free)
    drop(last_offset_param,
         "tool simplification: a rotation of the last link is absorbed by the "
         "tool / marker parameters");

  if (kind == MeasurementKind::Points) {
    m.marker_param0_ = static_cast<int>(m.params_.size());
    for (int i = 0; i < m.n_markers_; ++i) {
      const std::string owner = fmt::format("marker{}", i + 1);
      add_param(owner, "x", "m", -1, markers[i].x());
      add_param(owner, "y", "m", -1, markers[i].y());
      add_param(owner, "z", "m", -1, markers[i].z());
    }
  } else {
    const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
    const char* tn[3] = {"tx", "ty", "tz"};
    const char* rn[3] = {"rx", "ry", "rz"};
    for (int i = 0; i < 3; ++i) {
      Factor f;
      f.type = Factor::Type::Trans;
      f.dir = axes[i];
      f.param = add_param("tool", tn[i], "m", -1);
      m.factors_.push_back(f);
    }
    for (int i = 0; i < 3; ++i) {
      Factor f;
      f.type = Factor::Type::Rot;
      f.dir = axes[i];
      f.param = add_param("tool", rn[i], "rad", -1);
      m.factors_.push_back(f);
    }
  }
  m.rules_verified_ = rules_apply;
  m.numeric_check(options);
  return m;
}

void CalibrationModel::numeric_check(const ModelOptions& o) {
  Rng rng(o.check_seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Eigen::VectorXd lo = chain_.lower(), hi = chain_.upper();
  // The rules are structural: check them with a generic (non-degenerate)
  // marker layout, so that a degenerate real layout is reported by the
  // data-driven identifiability test instead of silently changing the model.
  Eigen::VectorXd values = nominal_values();
  for (int i = 0; i < n_markers_; ++i)
    values.segment<3>(marker_param0_ + 3 * i) = Vec3(0.1 * std::cos(2.4 * i), 0.1 * std::sin(2.4 * i), 0.05 + 0.03 * i);
  std::vector<int> all(params_.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const int rows = residual_rows();
  Eigen::MatrixXd Jall(rows * o.check_configurations, all.size());
  for (int c = 0; c < o.check_configurations; ++c) {
    Eigen::VectorXd q(dof());
    for (int i = 0; i < dof(); ++i) q[i] = lo[i] + U(rng) * (hi[i] - lo[i]);
    Eigen::MatrixXd J;
    jacobian(Iso3::Identity(), values, q, all, J);
    Jall.middleRows(c * rows, rows) = J;
  }
  for (int c = 0; c < Jall.cols(); ++c) {
    double n = Jall.col(c).norm();
    if (n > 0) Jall.col(c) /= n;
  }
  const int rank_all = numeric_rank(Jall, o.rank_tolerance);
  std::vector<int> fr = free_indices();
  Eigen::MatrixXd Jf(Jall.rows(), fr.size());
  for (size_t i = 0; i < fr.size(); ++i) Jf.col(i) = Jall.col(fr[i]);
  const int rank_free = numeric_rank(Jf, o.rank_tolerance);
  if (rules_verified_ && rank_free == static_cast<int>(fr.size()) && rank_all == rank_free) return;

  // The rules did not give a minimal complete set: greedy rank-revealing
  // elimination, preferring the rule-kept parameters, then model order.
  rules_verified_ = false;
  std::vector<int> order = fr;
  for (size_t i = 0; i < params_.size(); ++i)
    if (!params_[i].free) order.push_back(static_cast<int>(i));
  std::vector<int> kept;
  Eigen::MatrixXd K(Jall.rows(), 0);
  for (int idx : order) {
    Eigen::MatrixXd K2(Jall.rows(), K.cols() + 1);
    K2 << K, Jall.col(idx);
    if (numeric_rank(K2, o.rank_tolerance) == K2.cols()) {
      K = K2;
      kept.push_back(idx);
    }
  }
  for (auto& p : params_) {
    p.free = false;
    if (p.reason.empty()) p.reason = "numerically redundant (greedy rank test on the identification Jacobian)";
  }
  for (int idx : kept) {
    params_[idx].free = true;
    params_[idx].reason.clear();
  }
}

std::vector<int> CalibrationModel::free_indices() const {
  std::vector<int> out;
  for (size_t i = 0; i < params_.size(); ++i)
    if (params_[i].free) out.push_back(static_cast<int>(i));
  return out;
}

int CalibrationModel::n_free() const { return static_cast<int>(free_indices().size()); }

int CalibrationModel::expected_minimal_count() const {
  int r = 0, p = 0;
  for (int i : chain_.active) (chain_.joints[i].type == JointType::Prismatic ? p : r)++;
  return 4 * r + 2 * p + (kind_ == MeasurementKind::Points ? 3 * n_markers_ : 6);
}

Eigen::VectorXd CalibrationModel::nominal_values() const {
  Eigen::VectorXd v(params_.size());
  for (size_t i = 0; i < params_.size(); ++i) v[i] = params_[i].nominal;
  return v;
}

int CalibrationModel::index_of(const std::string& name) const {
  for (size_t i = 0; i < params_.size(); ++i)
    if (params_[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<Vec3> CalibrationModel::markers(const Eigen::VectorXd& values) const {
  std::vector<Vec3> out;
  for (int i = 0; i < n_markers_; ++i) out.push_back(values.segment<3>(marker_param0_ + 3 * i));
  return out;
}

void CalibrationModel::predict(const Iso3& T_tb, const Eigen::VectorXd& values, const Eigen::VectorXd& q,
                               std::vector<Vec3>& points, Iso3* T_tool) const {
  const Iso3 T = walk(T_tb, values, q, [](const Factor&, const Iso3&) {});
  if (T_tool) *T_tool = T;
  points.clear();
  if (kind_ == MeasurementKind::Points) {
    for (int i = 0; i < n_markers_; ++i) points.push_back(T * Vec3(values.segment<3>(marker_param0_ + 3 * i)));
  } else {
    points.push_back(T.translation());
  }
}

void CalibrationModel::jacobian(const Iso3& T_tb, const Eigen::VectorXd& values, const Eigen::VectorXd& q,
                                const std::vector<int>& cols, Eigen::MatrixXd& J, std::vector<Vec3>* points_out,
                                Iso3* T_tool, int only_marker) const {
  std::vector<int> colmap(params_.size(), -1);
  for (size_t c = 0; c < cols.size(); ++c) colmap[cols[c]] = static_cast<int>(c);
  struct Rec {
    bool rot;
    Vec3 w, o;
    int col;
  };
  std::vector<Rec> recs;
  recs.reserve(factors_.size());
  const Iso3 T = walk(T_tb, values, q, [&](const Factor& f, const Iso3& Tb) {
    if (f.param < 0 || colmap[f.param] < 0) return;
    const bool rot = f.type == Factor::Type::Rot || f.type == Factor::Type::RevoluteJoint;
    recs.push_back({rot, Tb.linear() * f.dir, Tb.translation(), colmap[f.param]});
  });
  if (T_tool) *T_tool = T;
  const bool one = kind_ == MeasurementKind::Points && only_marker >= 0;
  const int rows = one ? 3 : residual_rows();
  J.setZero(rows, static_cast<Eigen::Index>(cols.size()));
  std::vector<Vec3> pts;
  if (kind_ == MeasurementKind::Points) {
    const int m0 = one ? only_marker : 0, m1 = one ? only_marker + 1 : n_markers_;
    for (int mi = m0; mi < m1; ++mi) {
      const int row = 3 * (mi - m0);
      const Vec3 p = T * Vec3(values.segment<3>(marker_param0_ + 3 * mi));
      pts.push_back(p);
      for (const Rec& r : recs) J.block<3, 1>(row, r.col) = r.rot ? Vec3(r.w.cross(p - r.o)) : r.w;
      for (int ax = 0; ax < 3; ++ax) {
        const int c = colmap[marker_param0_ + 3 * mi + ax];
        if (c >= 0) J.block<3, 1>(row, c) = T.linear().col(ax);
      }
    }
  } else {
    const Vec3 p = T.translation();
    pts.push_back(p);
    for (const Rec& r : recs) {
      if (r.rot) {
        J.block<3, 1>(0, r.col) = r.w.cross(p - r.o);
        J.block<3, 1>(3, r.col) = r.w;
      } else {
        J.block<3, 1>(0, r.col) = r.w;
      }
    }
  }
  if (points_out) *points_out = std::move(pts);
}

Eigen::MatrixXd CalibrationModel::joint_jacobian(const Iso3& T_tb, const Eigen::VectorXd& values,
                                                 const Eigen::VectorXd& q) const {
  struct Rec {
    bool rot;
    Vec3 w, o;
    int qi;
  };
  std::vector<Rec> recs;
  const Iso3 T = walk(T_tb, values, q, [&](const Factor& f, const Iso3& Tb) {
    if (f.type == Factor::Type::RevoluteJoint || f.type == Factor::Type::PrismaticJoint)
      recs.push_back({f.type == Factor::Type::RevoluteJoint, Tb.linear() * f.dir, Tb.translation(), f.q_index});
  });
  const int rows = residual_rows();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, dof());
  if (kind_ == MeasurementKind::Points) {
    for (int mi = 0; mi < n_markers_; ++mi) {
      const Vec3 p = T * Vec3(values.segment<3>(marker_param0_ + 3 * mi));
      for (const Rec& r : recs) J.block<3, 1>(3 * mi, r.qi) = r.rot ? Vec3(r.w.cross(p - r.o)) : r.w;
    }
  } else {
    const Vec3 p = T.translation();
    for (const Rec& r : recs) {
      J.block<3, 1>(0, r.qi) = r.rot ? Vec3(r.w.cross(p - r.o)) : r.w;
      if (r.rot) J.block<3, 1>(3, r.qi) = r.w;
    }
  }
  return J;
}

Iso3 CalibrationModel::corrected_origin(int k, const Eigen::VectorXd& values) const {
  const Joint& j = chain_.joints[k];
  if (!j.movable()) return j.origin;
  Iso3 T = Iso3::Identity();
  const int f0 = joint_first_factor_[k];
  Eigen::VectorXd qz = Eigen::VectorXd::Zero(dof());
  // Factors of joint k: Fixed(origin), 6 error factors, joint factor.
  for (int fi = f0; fi < f0 + 8; ++fi) {
    const Factor& f = factors_[fi];
    const bool first = k == first_movable_;
    switch (f.type) {
      case Factor::Type::Fixed:
        T = T * f.fixed;
        break;
      case Factor::Type::Trans:
        if (!first) T.translation() += T.linear() * (f.dir * values[f.param]);
        break;
      case Factor::Type::Rot:
        if (!first) T.linear() = T.linear() * Eigen::AngleAxisd(values[f.param], f.dir).toRotationMatrix();
        break;
      case Factor::Type::RevoluteJoint:
        T.linear() = T.linear() * Eigen::AngleAxisd(values[f.param], f.dir).toRotationMatrix();
        break;
      case Factor::Type::PrismaticJoint:
        T.translation() += T.linear() * (f.dir * values[f.param]);
        break;
    }
  }
  return T;
}

Iso3 CalibrationModel::base_correction(const Eigen::VectorXd& values) const {
  // T_base_pre: nominal frame just before the first joint's motion.
  Iso3 pre = Iso3::Identity();
  for (int k = 0; k <= first_movable_; ++k) pre = pre * chain_.joints[k].origin;
  Iso3 dT = Iso3::Identity();
  const int f0 = joint_first_factor_[first_movable_];
  for (int fi = f0 + 1; fi < f0 + 7; ++fi) {
    const Factor& f = factors_[fi];
    if (f.type == Factor::Type::Trans)
      dT.translation() += dT.linear() * (f.dir * values[f.param]);
    else
      dT.linear() = dT.linear() * Eigen::AngleAxisd(values[f.param], f.dir).toRotationMatrix();
  }
  return pre * dT * pre.inverse();
}

std::string CalibrationModel::describe() const {
  std::string s =
      fmt::format("{} candidate parameters, {} in the minimal set (expected {}: 4R + 2P + {}), {}\n", n_candidates(),
                  n_free(), expected_minimal_count(), kind_ == MeasurementKind::Points ? "3M" : "6",
                  rules_verified_ ? "redundancy rules verified numerically" : "chosen by greedy rank elimination");
  for (const auto& p : params_)
    if (!p.free) s += fmt::format("  dropped {:<28} {}\n", p.name, p.reason);
  return s;
}

}  // namespace metrobot::calib
