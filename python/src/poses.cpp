// Poses and configurations between NumPy and Eigen for the bindings (bindings.hpp).
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "bindings.hpp"
#include "metrobot/core/rotation.hpp"

namespace py = pybind11;

namespace metrobot::python {

namespace {

Iso3 pose_at(const double* p, const std::string& what) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      M(r, c) = p[4 * r + c];
      if (!std::isfinite(M(r, c))) throw py::value_error(fmt::format("{}: entry ({}, {}) is not finite", what, r, c));
    }
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12)
    throw py::value_error(fmt::format("{}: the last row must be (0, 0, 0, 1)", what));
  if (!is_rotation(M.topLeftCorner<3, 3>()))
    throw py::value_error(fmt::format("{}: the upper-left 3 x 3 block is not a rotation (orthonormal, det +1)", what));
  Iso3 T = Iso3::Identity();
  T.matrix() = M;
  return T;
}

}  // namespace

Iso3 pose_from(const Array& a, const std::string& what) {
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(fmt::format("{}: expected a (4, 4) array", what));
  return pose_at(a.data(), what);
}

std::vector<Iso3> poses_from(const Array& a, const std::string& what) {
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4)
    throw py::value_error(fmt::format("{}: expected an (n, 4, 4) array", what));
  std::vector<Iso3> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    out.push_back(pose_at(a.data() + 16 * i, fmt::format("{}[{}]", what, i)));
  return out;
}

Configurations configurations(const KinematicChain& c, const Array& q, const char* what) {
  if (q.ndim() != 1 && q.ndim() != 2)
    throw py::value_error(fmt::format("{}: q must have shape (N,) or (n, N), not {} dimensions", what, q.ndim()));
  const long cols = long(q.shape(q.ndim() - 1));
  if (cols != c.dof())
    throw py::value_error(
        fmt::format("{}: q has {} joint values per configuration but the chain {} -> {} has {} joints", what, cols,
                    c.base_link, c.tip_link, c.dof()));
  Configurations out{q.data(), q.ndim() == 2 ? long(q.shape(0)) : 1, q.ndim() == 2};
  for (long i = 0; i < out.count * cols; ++i)
    if (!std::isfinite(out.data[i]))
      throw py::value_error(fmt::format("{}: q[{}] is not finite ({})", what,
                                        out.batch ? fmt::format("{}, {}", i / cols, i % cols) : std::to_string(i),
                                        out.data[i]));
  return out;
}

py::array read_only(py::array a) {
  a.attr("flags").attr("writeable") = false;
  return a;
}

std::string path_text(const py::object& path) {
  const py::module_ os = py::module_::import("os");
  return os.attr("fsdecode")(os.attr("fspath")(path)).cast<std::string>();
}

py::array_t<double> to_array(const Iso3& T) {
  py::array_t<double> out({4, 4});
  auto o = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) o(r, c) = T.matrix()(r, c);
  return out;
}

py::array_t<double> to_array(const std::vector<Iso3>& T) {
  py::array_t<double> out({py::ssize_t(T.size()), py::ssize_t(4), py::ssize_t(4)});
  auto o = out.mutable_unchecked<3>();
  for (size_t i = 0; i < T.size(); ++i)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) o(py::ssize_t(i), r, c) = T[i].matrix()(r, c);
  return out;
}

}  // namespace metrobot::python
