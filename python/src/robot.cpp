// metrobot.RobotModel and metrobot.KinematicChain: URDF models, forward
// kinematics and Jacobians on NumPy arrays (one configuration or a batch).
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/robot/kinematics.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace py = pybind11;

namespace metrobot::python {

namespace {

/// Row-major copy of an Eigen matrix into `out`.
template <class M>
void put(const M& a, double* out) {
  for (long r = 0; r < a.rows(); ++r)
    for (long k = 0; k < a.cols(); ++k) *out++ = a(r, k);
}

py::array forward(const KinematicChain& c, const Array& q) {
  const Configurations cf = configurations(c, q, "forward");
  Array out(cf.batch ? std::vector<py::ssize_t>{cf.count, 4, 4} : std::vector<py::ssize_t>{4, 4});
  double* o = out.mutable_data();
  {
    py::gil_scoped_release free;
    const long n = c.dof();
    for (long i = 0; i < cf.count; ++i)
      put(forward_kinematics(c, Eigen::Map<const Eigen::VectorXd>(cf.data + i * n, n)).matrix(), o + 16 * i);
  }
  return out;
}

py::array jacobian(const KinematicChain& c, const Array& q, const Vec3& point) {
  const Configurations cf = configurations(c, q, "jacobian");
  const long n = c.dof();
  Array out(cf.batch ? std::vector<py::ssize_t>{cf.count, 6, n} : std::vector<py::ssize_t>{6, n});
  double* o = out.mutable_data();
  {
    py::gil_scoped_release free;
    for (long i = 0; i < cf.count; ++i)
      put(geometric_jacobian(c, Eigen::Map<const Eigen::VectorXd>(cf.data + i * n, n), point), o + 6 * n * i);
  }
  return out;
}

Eigen::VectorXd one(const KinematicChain& c, const Array& q, const char* what) {
  const Configurations cf = configurations(c, q, what);
  if (cf.batch) throw py::value_error(fmt::format("{}: q must be one configuration, shape (N,)", what));
  return Eigen::Map<const Eigen::VectorXd>(cf.data, c.dof());
}

void bind_chain(py::module_& m) {
  py::class_<SingularityMeasures>(m, "SingularityMeasures",
                                  "Singularity measures of the Jacobian at q: the smallest singular values of its\n"
                                  "translation and rotation blocks and of the whole 6 x N matrix, and Yoshikawa's\n"
                                  "manipulability of the two blocks.")
      .def_readonly("sigma_min_translation", &SingularityMeasures::sigma_min_translation)
      .def_readonly("sigma_min_rotation", &SingularityMeasures::sigma_min_rotation)
      .def_readonly("manipulability_translation", &SingularityMeasures::manipulability_translation)
      .def_readonly("manipulability_rotation", &SingularityMeasures::manipulability_rotation)
      .def_readonly("sigma_min", &SingularityMeasures::sigma_min)
      .def("__repr__", [](const SingularityMeasures& s) {
        return fmt::format(
            "SingularityMeasures(sigma_min={:.4g}, sigma_min_translation={:.4g}, sigma_min_rotation={:.4g}, "
            "manipulability_translation={:.4g}, manipulability_rotation={:.4g})",
            s.sigma_min, s.sigma_min_translation, s.sigma_min_rotation, s.manipulability_translation,
            s.manipulability_rotation);
      });

  py::class_<KinematicChain>(m, "KinematicChain",
                             "A serial chain from base_link to tip_link of a RobotModel. Frames are in the\n"
                             "base link's frame; q in rad (revolute) or m (prismatic), one entry per movable\n"
                             "joint, in chain order (joint_names).")
      .def_readonly("base_link", &KinematicChain::base_link)
      .def_readonly("tip_link", &KinematicChain::tip_link)
      .def_property_readonly("dof", &KinematicChain::dof, "Number of movable joints (the length of q).")
      .def_property_readonly("joint_names", &KinematicChain::active_joint_names, "The movable joints, in q order.")
      .def_property_readonly(
          "lower", [](const KinematicChain& c) { return read_only(py::cast(c.lower())); },
          "Lower joint limits (rad or m; a read-only copy).")
      .def_property_readonly(
          "upper", [](const KinematicChain& c) { return read_only(py::cast(c.upper())); },
          "Upper joint limits (rad or m; a read-only copy).")
      .def("forward", &forward, py::arg("q"),
           "T_base_tip(q): the tip link's pose in the base frame as a 4 x 4 homogeneous matrix.\n"
           "q of shape (N,) gives (4, 4); a batch of shape (n, N) gives (n, 4, 4) in one call.")
      .def("jacobian", &jacobian, py::arg("q"), py::arg("point") = Vec3::Zero(),
           "Geometric Jacobian (6 x N) of `point` (given in the tip frame, default its origin) and of the\n"
           "tip's orientation: rows 0-2 the point's linear velocity, rows 3-5 the angular velocity, both\n"
           "in the base frame; column i is q[i]. A batch (n, N) gives (n, 6, N).")
      .def(
          "link_frames",
          [](const KinematicChain& c, const Array& q) {
            const auto frames = link_frames(c, one(c, q, "link_frames"));
            Array out({py::ssize_t(frames.size()), py::ssize_t(4), py::ssize_t(4)});
            for (size_t i = 0; i < frames.size(); ++i) put(frames[i].matrix(), out.mutable_data() + 16 * i);
            return out;
          },
          py::arg("q"), "T_base_link (J, 4, 4) of the child link of every joint of the chain (fixed ones too).")
      .def(
          "within_limits",
          [](const KinematicChain& c, const Array& q, double tol) {
            return c.within_limits(one(c, q, "within_limits"), tol);
          },
          py::arg("q"), py::arg("tol") = 1e-9, "True when every joint of q lies within its limits (tolerance tol).")
      .def(
          "singularity",
          [](const KinematicChain& c, const Array& q) { return singularity_measures(c, one(c, q, "singularity")); },
          py::arg("q"), "Singularity measures of the Jacobian at q (SingularityMeasures).")
      .def("__repr__", [](const KinematicChain& c) {
        return fmt::format("KinematicChain('{}' -> '{}', dof={})", c.base_link, c.tip_link, c.dof());
      });
}

}  // namespace

void bind_robot(py::module_& m) {
  bind_chain(m);
  py::class_<RobotModel>(m, "RobotModel", "A robot parsed from a URDF: its links, joints and collision shapes.")
      .def_static(
          "from_urdf",
          [](const py::object& path) { return RobotModel::from_urdf_file(jobs::resolve_robot(path_text(path))); },
          py::arg("path"),
          "Parses a URDF file (a path, or a shipped robot's name: 'panda', 'ur10e'). InputError naming\n"
          "the file, line and element when it is not XML, not a <robot>, or urdfdom rejects it.")
      .def_static("from_urdf_string", &RobotModel::from_urdf_string, py::arg("xml"), py::arg("source") = "<string>",
                  "Parses URDF text; `source` names it in errors.")
      .def_property_readonly("name", &RobotModel::name)
      .def_property_readonly("root_link", &RobotModel::root_link)
      .def_property_readonly("source", &RobotModel::source, "The file (or source name) it was read from.")
      .def_property_readonly("links", &RobotModel::links)
      .def_property_readonly("urdf_text", &RobotModel::urdf_text)
      .def_property_readonly(
          "joint_names",
          [](const RobotModel& r) {
            std::vector<std::string> names;
            for (const Joint& j : r.joints()) names.push_back(j.name);
            return names;
          },
          "Every joint of the URDF (fixed ones too).")
      .def("has_link", &RobotModel::has_link, py::arg("link"))
      .def(
          "chain",
          [](const RobotModel& r, const std::string& tip, const std::string& base) {
            return r.chain(tip, base, "tip_link");
          },
          py::arg("tip_link"), py::arg("base_link") = "",
          "The chain from base_link (default: the root link) to tip_link. InputError (field 'tip_link')\n"
          "when a link is unknown or tip_link is not below base_link.")
      .def("__repr__", [](const RobotModel& r) {
        return fmt::format("RobotModel('{}', {} links, {} joints, from '{}')", r.name(), r.links().size(),
                           r.joints().size(), r.source());
      });
}

}  // namespace metrobot::python
