#pragma once
// Shared helpers of the metrobot Python module's bindings (python/src):
// poses as NumPy (4, 4) / (n, 4, 4) arrays, one bind_<module>() per library.
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "metrobot/core/geometry.hpp"
#include "metrobot/robot/robot_model.hpp"

namespace metrobot::python {

using Array = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;

/// A rigid transform from a (4, 4) array: ValueError naming `what` unless the
/// last row is (0, 0, 0, 1), the rotation orthonormal (1e-6) and every entry finite.
Iso3 pose_from(const Array& a, const std::string& what);
/// (n, 4, 4) -> n transforms (the same checks, naming what[i]).
std::vector<Iso3> poses_from(const Array& a, const std::string& what);
pybind11::array_t<double> to_array(const Iso3& T);
/// `a` marked read-only: a property's fresh copy that an in-place edit
/// would change without effect fails loudly instead.
pybind11::array read_only(pybind11::array a);
/// A path argument: str, bytes or os.PathLike (os.fspath, then os.fsdecode).
std::string path_text(const pybind11::object& path);
pybind11::array_t<double> to_array(const std::vector<Iso3>& T);

/// The configurations of `q` for `chain`: one (shape (N,)) or a batch
/// (shape (n, N)) of its N joints, every entry finite; ValueError naming
/// `what` otherwise. `data` points into q (row-major).
struct Configurations {
  const double* data = nullptr;
  long count = 0;
  bool batch = false;
};
Configurations configurations(const KinematicChain& chain, const Array& q, const char* what);

/// Binds metrobot::robot: RobotModel, KinematicChain (FK, Jacobians).
void bind_robot(pybind11::module_& m);
/// Binds metrobot::calib into the submodule `m` (metrobot.calibration).
void bind_calibration(pybind11::module_& m);
/// Binds metrobot::handeye into the submodule `m` (metrobot.handeye).
void bind_handeye(pybind11::module_& m);

}  // namespace metrobot::python
