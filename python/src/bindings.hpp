#pragma once
// Shared helpers of the metrobot Python module's bindings (python/src).
#include <pybind11/pybind11.h>

namespace metrobot::python {

/// Binds metrobot::robot: RobotModel, KinematicChain (FK, Jacobians).
void bind_robot(pybind11::module_& m);

}  // namespace metrobot::python
