// metrobot.handeye: hand-eye calibration (AX = XB closed forms, AX = ZB, the
// maximum-likelihood refinement with its covariance) and the half-sphere
// simulation, poses as (n, 4, 4) arrays.
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "metrobot/handeye/handeye.hpp"
#include "metrobot/handeye/simulation.hpp"

namespace py = pybind11;

namespace metrobot::python {

namespace {

using namespace metrobot::handeye;

void bind_enums(py::module_& m) {
  py::enum_<Mode>(m, "Mode", "eye-in-hand (camera on the flange) or eye-to-hand (camera fixed in the cell)")
      .value("EyeInHand", Mode::EyeInHand)
      .value("EyeToHand", Mode::EyeToHand);
  py::enum_<Method>(m, "Method", "park | daniilidis | shah (closed forms) | refined (the ML refinement)")
      .value("Park", Method::Park)
      .value("Daniilidis", Method::Daniilidis)
      .value("Shah", Method::Shah)
      .value("Refined", Method::Refined);
}

void bind_options(py::module_& m) {
  py::class_<NoiseModel>(m, "NoiseModel", "Per-axis standard deviations of the measured poses (rad, m).")
      .def(py::init<>())
      .def_readwrite("camera_rotation_rad", &NoiseModel::camera_rotation_rad)
      .def_readwrite("camera_translation_m", &NoiseModel::camera_translation_m)
      .def_readwrite("robot_rotation_rad", &NoiseModel::robot_rotation_rad)
      .def_readwrite("robot_translation_m", &NoiseModel::robot_translation_m);
  py::class_<SolveOptions>(m, "SolveOptions", "How solve() works: mode, method, noise model, loss, degeneracy tests.")
      .def(py::init<>())
      .def_readwrite("mode", &SolveOptions::mode)
      .def_readwrite("method", &SolveOptions::method)
      .def_readwrite("noise", &SolveOptions::noise)
      .def_readwrite("loss", &SolveOptions::loss)
      .def_readwrite("loss_scale", &SolveOptions::loss_scale, "in units of the pose's own sigma")
      .def_readwrite("max_iterations", &SolveOptions::max_iterations)
      .def_readwrite("min_rotation_rad", &SolveOptions::min_rotation_rad)
      .def_readwrite("min_axis_spread_rad", &SolveOptions::min_axis_spread_rad)
      .def_readwrite("max_pair_angle_rad", &SolveOptions::max_pair_angle_rad)
      .def_readwrite("max_rotation_mismatch_rad", &SolveOptions::max_rotation_mismatch_rad)
      .def_readwrite("max_sigma0", &SolveOptions::max_sigma0, "residuals beyond this many sigmas are refused");
  py::class_<SimulationOptions>(m, "SimulationOptions",
                                "Camera stations on a half-sphere around the target, every camera looking at it.")
      .def(py::init<>())
      .def_readwrite("mode", &SimulationOptions::mode)
      .def_property(
          "latitudes_rad", [](const SimulationOptions& o) { return py::tuple(py::cast(o.latitudes_rad)); },
          [](SimulationOptions& o, const std::vector<double>& v) { o.latitudes_rad = v; },
          "station latitudes (rad; a tuple: assign a new sequence to change them)")
      .def_readwrite("azimuths", &SimulationOptions::azimuths)
      .def_readwrite("azimuth_offset_rad", &SimulationOptions::azimuth_offset_rad)
      .def_readwrite("radius_m", &SimulationOptions::radius_m)
      .def_property(
          "rolls_rad", [](const SimulationOptions& o) { return py::tuple(py::cast(o.rolls_rad)); },
          [](SimulationOptions& o, const std::vector<double>& v) { o.rolls_rad = v; },
          "rolls about the optical axis (rad; a tuple: assign a new sequence to change them)")
      .def_readwrite("cycle_rolls", &SimulationOptions::cycle_rolls)
      .def_readwrite("tilt_rad", &SimulationOptions::tilt_rad)
      .def_property(
          "X", [](const SimulationOptions& o) { return read_only(to_array(o.X)); },
          [](SimulationOptions& o, const Array& a) { o.X = pose_from(a, "X"); },
          "the true X (4 x 4; a read-only copy: assign a new array to change it)")
      .def_property(
          "Z", [](const SimulationOptions& o) { return read_only(to_array(o.Z)); },
          [](SimulationOptions& o, const Array& a) { o.Z = pose_from(a, "Z"); },
          "the true Z (4 x 4; a read-only copy: assign a new array to change it)")
      .def_readwrite("noise", &SimulationOptions::noise, "noise added to the measured poses (zero allowed)");
}

void bind_result(py::module_& m) {
  py::class_<ResidualStats>(m, "ResidualStats")
      .def_readonly("count", &ResidualStats::count)
      .def_readonly("rotation_rms_mrad", &ResidualStats::rotation_rms_mrad)
      .def_readonly("rotation_max_mrad", &ResidualStats::rotation_max_mrad)
      .def_readonly("translation_rms_mm", &ResidualStats::translation_rms_mm)
      .def_readonly("translation_max_mm", &ResidualStats::translation_max_mm);
  py::class_<HandEyeResult>(m, "HandEyeResult",
                            "X = T_flange_camera (eye-in-hand) or T_base_camera; Z = T_base_target or\n"
                            "T_flange_target. covariance of [dw_X, dt_X, dw_Z, dt_Z] (refined only), scaled by\n"
                            "variance_factor = max(1, sigma0^2), as std_X and std_Z are.")
      .def_property_readonly("X", [](const HandEyeResult& r) { return to_array(r.X); })
      .def_property_readonly("Z", [](const HandEyeResult& r) { return to_array(r.Z); })
      .def_readonly("mode", &HandEyeResult::mode)
      .def_readonly("method", &HandEyeResult::method)
      .def_readonly("initial_method", &HandEyeResult::initial_method)
      .def_readonly("has_covariance", &HandEyeResult::has_covariance)
      .def_readonly("variance_factor", &HandEyeResult::variance_factor)
      .def_readonly("covariance", &HandEyeResult::covariance)
      .def_readonly("std_X", &HandEyeResult::std_X, "rotation x, y, z (rad); translation x, y, z (m)")
      .def_readonly("std_Z", &HandEyeResult::std_Z)
      .def_readonly("pose_residuals", &HandEyeResult::pose_residuals)
      .def_readonly("motion_consistency", &HandEyeResult::motion_consistency)
      .def_readonly("chi2", &HandEyeResult::chi2)
      .def_readonly("dof", &HandEyeResult::dof)
      .def_readonly("sigma0", &HandEyeResult::sigma0, "about 1 when the noise model fits")
      .def_readonly("iterations", &HandEyeResult::iterations)
      .def_readonly("converged", &HandEyeResult::converged)
      .def_readonly("time_s", &HandEyeResult::time_s)
      .def("brief_report", &HandEyeResult::brief_report)
      .def("__repr__", [](const HandEyeResult& r) {
        return fmt::format("HandEyeResult(method='{}', poses={}, sigma0={:.3g}, converged={})", r.method,
                           r.conditioning.n_poses, r.sigma0, r.converged ? "True" : "False");
      });
}

}  // namespace

void bind_handeye(py::module_& m) {
  m.doc() =
      "Hand-eye calibration: P_i X C_i = Z with P_i the robot poses (T_base_flange, inverted\n"
      "eye-to-hand) and C_i = T_camera_target_i; metres and radians.";
  bind_enums(m);
  bind_options(m);
  bind_result(m);
  m.def(
      "solve",
      [](const Array& robot_poses, const Array& camera_poses, const SolveOptions& o) {
        PoseData d;
        d.T_base_flange = poses_from(robot_poses, "robot_poses");
        d.T_camera_target = poses_from(camera_poses, "camera_poses");
        if (d.T_base_flange.size() != d.T_camera_target.size())
          throw py::value_error(fmt::format("solve: {} robot poses but {} camera poses", d.T_base_flange.size(),
                                            d.T_camera_target.size()));
        py::gil_scoped_release free;
        return solve_hand_eye(d, o);
      },
      py::arg("robot_poses"), py::arg("camera_poses"), py::arg("options") = SolveOptions{},
      "Hand-eye calibration from (n, 4, 4) robot poses T_base_flange and camera poses T_camera_target.\n"
      "InputError for degenerate data (fewer than 3 poses, too little rotation, parallel axes,\n"
      "residuals far beyond the noise model).");
  m.def(
      "simulate_half_sphere",
      [](const SimulationOptions& o, unsigned seed) {
        Rng rng(seed);
        const SimulatedData s = simulate_half_sphere(o, rng);
        py::dict out;
        out["robot_poses"] = to_array(s.measured.T_base_flange);
        out["camera_poses"] = to_array(s.measured.T_camera_target);
        out["true_robot_poses"] = to_array(s.truth.T_base_flange);
        out["true_camera_poses"] = to_array(s.truth.T_camera_target);
        out["X"] = to_array(s.X);
        out["Z"] = to_array(s.Z);
        return out;
      },
      py::arg("options") = SimulationOptions{}, py::kw_only(), py::arg("seed"),
      "Simulated stations with noise drawn from `seed`: a dict of robot_poses, camera_poses (measured),\n"
      "true_robot_poses, true_camera_poses, X and Z.");
  m.def(
      "pose_error",
      [](const Array& estimate, const Array& truth) {
        const PoseError e = pose_error(pose_from(estimate, "estimate"), pose_from(truth, "truth"));
        return py::make_tuple(e.rotation_rad, e.translation_m);
      },
      py::arg("estimate"), py::arg("truth"), "(rotation angle in rad, translation distance in m) between two poses.");
}

}  // namespace metrobot::python
