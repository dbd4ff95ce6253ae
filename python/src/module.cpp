// The `metrobot._metrobot` extension module: pybind11 bindings over the C++
// libraries (issue 16). `metrobot/__init__.py` re-exports its names.
#include <exception>

#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/robust_loss.hpp"

namespace py = pybind11;

namespace {

/// metrobot.InputError, a ValueError carrying the C++ InputError's file,
/// line, field, value and message as attributes.
py::handle input_error_type;

void bind_input_error(py::module_& m) {
  // Never destroyed: a static py::object would be released after the interpreter is gone.
  auto& type = *new py::exception<metrobot::InputError>(m, "InputError", PyExc_ValueError);
  type.doc() =
      "Bad user input (a malformed file, an unknown link, a value out of range).\n\n"
      "Attributes: file (may be empty), line (1-based, 0 when not applicable), field (the offending\n"
      "key, column or argument), value (the offending text), message (what is wrong).";
  input_error_type = type;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const metrobot::InputError& e) {
      py::object err = py::reinterpret_borrow<py::object>(input_error_type)(e.what());
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      err.attr("field") = e.field();
      err.attr("value") = e.value();
      err.attr("message") = e.message();
      PyErr_SetObject(input_error_type.ptr(), err.ptr());
    }
  });
}

}  // namespace

PYBIND11_MODULE(_metrobot, m) {
  m.doc() = "metrobot: robotized metrology (kinematic calibration, cells, scans, acoustics) from Python.";
  bind_input_error(m);
  py::enum_<metrobot::RobustLoss>(m, "RobustLoss", "robust loss on whitened residuals (none, Huber, Cauchy)")
      .value("NoLoss", metrobot::RobustLoss::None)
      .value("Huber", metrobot::RobustLoss::Huber)
      .value("Cauchy", metrobot::RobustLoss::Cauchy);
  metrobot::python::bind_robot(m);
  auto calibration = m.def_submodule("calibration", "Kinematic calibration.");
  metrobot::python::bind_calibration(calibration);
  auto handeye = m.def_submodule("handeye", "Hand-eye calibration (AX = XB, AX = ZB, ML refinement).");
  metrobot::python::bind_handeye(handeye);
}
