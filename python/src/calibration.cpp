// metrobot.calibration: the kinematic calibration model, the simulated true
// robot and tracker, identification with its covariance, and verification.
// Observations are two arrays: q (n, N) and markers (n, M, 3) in the
// tracker frame (m), NaN where a marker was not seen.
#include <cmath>

#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "metrobot/calibration/identification.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/calibration/model.hpp"
#include "metrobot/calibration/simulation.hpp"

namespace py = pybind11;

namespace metrobot::python {

namespace {

using namespace metrobot::calib;

std::vector<Vec3> points_from(const Array& a, const std::string& what) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error(fmt::format("{}: expected an (M, 3) array", what));
  std::vector<Vec3> out;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out.emplace_back(a.at(i, 0), a.at(i, 1), a.at(i, 2));
  return out;
}

py::array_t<double> points_array(const std::vector<Vec3>& p) {
  py::array_t<double> out({py::ssize_t(p.size()), py::ssize_t(3)});
  auto o = out.mutable_unchecked<2>();
  for (size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) o(py::ssize_t(i), a) = p[i](a);
  return out;
}

/// A batch of configurations (n, N) of `chain` (the checks of configurations()).
std::vector<Eigen::VectorXd> configurations_from(const Array& q, const KinematicChain& chain, const char* what) {
  const Configurations cf = configurations(chain, q, what);
  if (!cf.batch)
    throw py::value_error(fmt::format("{}: expected an (n, {}) array of configurations", what, chain.dof()));
  std::vector<Eigen::VectorXd> out;
  for (long i = 0; i < cf.count; ++i)
    out.emplace_back(Eigen::Map<const Eigen::VectorXd>(cf.data + i * chain.dof(), chain.dof()));
  return out;
}

/// A parameter vector of the model (n_candidates entries, finite).
const Eigen::VectorXd& checked_values(const CalibrationModel& c, const Eigen::VectorXd& v) {
  if (v.size() != c.n_candidates())
    throw py::value_error(
        fmt::format("values: {} entries, but the model has {} candidate parameters (model.parameters)", v.size(),
                    c.n_candidates()));
  if (!v.allFinite()) throw py::value_error("values: not finite");
  return v;
}

/// One configuration of the model's chain (dof entries, finite).
const Eigen::VectorXd& checked_q(const CalibrationModel& c, const Eigen::VectorXd& q) {
  if (q.size() != c.dof())
    throw py::value_error(fmt::format("q: {} joint values, but the chain has {} joints", q.size(), c.dof()));
  if (!q.allFinite()) throw py::value_error("q: not finite");
  return q;
}

/// A result identified with this model (its values vector fits it).
const IdentificationResult& checked_result(const CalibrationModel& c, const IdentificationResult& r) {
  if (r.values.size() != c.n_candidates())
    throw py::value_error("result: identified with another model (its values do not fit this one)");
  return r;
}

/// q (n, N) and markers (n, M, 3) into observations.
std::vector<Observation> observations_from(const CalibrationModel& model, const Array& q, const Array& markers) {
  const auto qs = configurations_from(q, model.chain(), "q");
  const int M = model.kind() == MeasurementKind::Points ? model.n_markers() : 1;
  if (markers.ndim() != 3 || markers.shape(0) != py::ssize_t(qs.size()) || markers.shape(1) != M ||
      markers.shape(2) != 3)
    throw py::value_error(
        fmt::format("markers: expected an ({}, {}, 3) array (configurations, markers, xyz)", qs.size(), M));
  std::vector<Observation> out(qs.size());
  for (size_t i = 0; i < qs.size(); ++i) {
    out[i].q = qs[i];
    for (int k = 0; k < M; ++k)
      out[i].markers.emplace_back(markers.at(i, k, 0), markers.at(i, k, 1), markers.at(i, k, 2));
  }
  return out;
}

py::array_t<double> markers_of(const std::vector<Observation>& obs, int M) {
  py::array_t<double> out({py::ssize_t(obs.size()), py::ssize_t(M), py::ssize_t(3)});
  auto o = out.mutable_unchecked<3>();
  for (size_t i = 0; i < obs.size(); ++i)
    for (int k = 0; k < M; ++k)
      for (int a = 0; a < 3; ++a) o(py::ssize_t(i), k, a) = obs[i].markers[size_t(k)](a);
  return out;
}

void bind_model(py::module_& m) {
  py::enum_<MeasurementKind>(m, "MeasurementKind", "position markers (points) or a tracked rigid body (full pose)")
      .value("Points", MeasurementKind::Points)
      .value("FullPose", MeasurementKind::FullPose);
  py::class_<Parameter>(m, "Parameter", "One candidate parameter of the model (SI units).")
      .def_readonly("name", &Parameter::name)
      .def_readonly("owner", &Parameter::owner)
      .def_readonly("kind", &Parameter::kind)
      .def_readonly("unit", &Parameter::unit)
      .def_readonly("nominal", &Parameter::nominal)
      .def_readonly("free", &Parameter::free, "member of the minimal set")
      .def_readonly("reason", &Parameter::reason, "why it is not free")
      .def("__repr__", [](const Parameter& p) {
        return fmt::format("Parameter('{}', {} {}, {})", p.name, p.nominal, p.unit, p.free ? "free" : p.reason);
      });
  py::class_<CalibrationModel>(m, "CalibrationModel",
                               "The geometric calibration model of a chain: small errors on every movable\n"
                               "joint's origin and offset, reduced to a minimal identifiable set (4N + 3M for\n"
                               "points, 4N + 6 for a full pose).")
      .def_static(
          "build",
          [](const KinematicChain& chain, const Array& markers, MeasurementKind kind) {
            return CalibrationModel::build(chain, points_from(markers, "markers"), kind);
          },
          py::arg("chain"), py::arg("markers"), py::arg("kind") = MeasurementKind::Points,
          "The model for `chain` with nominal markers (M, 3) in the tool-link frame.")
      .def_property_readonly("dof", &CalibrationModel::dof)
      .def_property_readonly("n_markers", &CalibrationModel::n_markers)
      .def_property_readonly("parameters", &CalibrationModel::parameters)
      .def_property_readonly("n_free", &CalibrationModel::n_free)
      .def_property_readonly("free_indices", &CalibrationModel::free_indices)
      .def_property_readonly("nominal_values", &CalibrationModel::nominal_values)
      .def_property_readonly("rules_verified", &CalibrationModel::rules_verified)
      .def("index_of", &CalibrationModel::index_of, py::arg("name"))
      .def("describe", &CalibrationModel::describe)
      .def(
          "predict",
          [](const CalibrationModel& c, const Array& T, const Eigen::VectorXd& values, const Eigen::VectorXd& q) {
            std::vector<Vec3> pts;
            c.predict(pose_from(T, "T_tracker_base"), checked_values(c, values), checked_q(c, q), pts);
            return points_array(pts);
          },
          py::arg("T_tracker_base"), py::arg("values"), py::arg("q"),
          "Marker positions (M, 3) in the tracker frame for parameter values and one configuration.")
      .def(
          "markers", [](const CalibrationModel& c, const Eigen::VectorXd& v) { return points_array(c.markers(v)); },
          py::arg("values"), "Marker positions (M, 3) in the tool-link frame from a value vector.")
      .def("__repr__", [](const CalibrationModel& c) {
        return fmt::format("CalibrationModel('{}' -> '{}', {} markers, {} of {} parameters free)", c.chain().base_link,
                           c.chain().tip_link, c.n_markers(), c.n_free(), c.n_candidates());
      });
}

void bind_simulation(py::module_& m) {
  py::class_<SimulationOptions>(m, "SimulationOptions", "The simulated true robot's errors and the tracker (SI).")
      .def(py::init<>())
      .def_readwrite("origin_translation_sigma_m", &SimulationOptions::origin_translation_sigma_m)
      .def_readwrite("origin_rotation_sigma_rad", &SimulationOptions::origin_rotation_sigma_rad)
      .def_readwrite("joint_offset_sigma_rad", &SimulationOptions::joint_offset_sigma_rad)
      .def_readwrite("marker_sigma_m", &SimulationOptions::marker_sigma_m)
      .def_readwrite("tracker_noise_m", &SimulationOptions::tracker_noise_m)
      .def_readwrite("tracker_distance_m", &SimulationOptions::tracker_distance_m)
      .def_readwrite("occlusion_probability", &SimulationOptions::occlusion_probability)
      .def_readwrite("outlier_probability", &SimulationOptions::outlier_probability)
      .def_readwrite("outlier_magnitude_m", &SimulationOptions::outlier_magnitude_m);
  py::class_<TrueRobot>(m, "TrueRobot", "The simulated arm that really moves (truth: for scoring only).")
      .def_readonly("chain", &TrueRobot::chain)
      .def_readonly("joint_offsets", &TrueRobot::joint_offsets)
      .def_property_readonly("markers", [](const TrueRobot& t) { return points_array(t.markers); })
      .def_property_readonly("T_tracker_base", [](const TrueRobot& t) { return to_array(t.T_tracker_base); });
  m.def(
      "make_true_robot",
      [](const KinematicChain& nominal, const Array& markers, const SimulationOptions& o, unsigned seed) {
        o.validate();
        Rng rng(seed);
        return make_true_robot(nominal, points_from(markers, "markers"), o, rng);
      },
      py::arg("nominal"), py::arg("markers"), py::arg("options") = SimulationOptions{}, py::kw_only(), py::arg("seed"),
      "A true robot whose origins, offsets and markers differ from the nominal ones by seeded errors.");
  m.def(
      "simulate_measurements",
      [](const TrueRobot& robot, const Array& q, const SimulationOptions& o, unsigned seed) {
        o.validate();
        Rng rng(seed);
        std::vector<Observation> truth;
        const auto obs = simulate_measurements(robot, configurations_from(q, robot.chain, "q"), o, rng, &truth);
        const int M = int(robot.markers.size());
        return py::make_tuple(markers_of(obs, M), markers_of(truth, M));
      },
      py::arg("robot"), py::arg("q"), py::arg("options") = SimulationOptions{}, py::kw_only(), py::arg("seed"),
      "Tracker readings at q (n, N): (measured (n, M, 3) with noise, occlusions as NaN and outliers;\n"
      "the noise-free truth (n, M, 3)).");
}

void bind_identification(py::module_& m) {
  py::class_<IdentifyOptions>(m, "IdentifyOptions", "Levenberg-Marquardt options and the rank threshold.")
      .def(py::init<>())
      .def_readwrite("robust_loss", &IdentifyOptions::robust_loss)
      .def_readwrite("robust_scale_m", &IdentifyOptions::robust_scale_m)
      .def_readwrite("max_iterations", &IdentifyOptions::max_iterations)
      .def_readwrite("rank_tolerance", &IdentifyOptions::rank_tolerance)
      .def_readwrite("threads", &IdentifyOptions::threads);
  py::class_<IdentificationResult>(
      m, "IdentificationResult",
      "values: every candidate parameter (model order); covariance over `estimated`;\n"
      "stddev per candidate (0 when not estimated); values in m and rad, figures named *_mm in mm.")
      .def_property_readonly(
          "T_tracker_base_fit", [](const IdentificationResult& r) { return to_array(r.T_tracker_base_fit); },
          "the rigid point-set fit of the nominal model: the frame `values` are identified in\n"
          "(predict() and verify() take it with them)")
      .def_readonly("values", &IdentificationResult::values)
      .def_readonly("estimated", &IdentificationResult::estimated)
      .def_readonly("covariance", &IdentificationResult::covariance)
      .def_readonly("stddev", &IdentificationResult::stddev)
      .def_property_readonly(
          "unidentifiable",
          [](const IdentificationResult& r) {
            std::vector<std::pair<int, std::string>> out;
            for (const auto& h : r.unidentifiable) out.emplace_back(h.index, h.reason);
            return out;
          },
          "(parameter index, reason) of minimal-set members the data cannot identify")
      .def_readonly("sigma_m", &IdentificationResult::sigma_m, "residual std per coordinate")
      .def_readonly("n_observations", &IdentificationResult::n_observations)
      .def_readonly("iterations", &IdentificationResult::iterations)
      .def_readonly("converged", &IdentificationResult::converged)
      .def_readonly("termination", &IdentificationResult::termination)
      .def_readonly("time_s", &IdentificationResult::time_s)
      .def_readonly("initial_rms_mm", &IdentificationResult::initial_rms_mm)
      .def_readonly("final_rms_mm", &IdentificationResult::final_rms_mm)
      .def_readonly("condition", &IdentificationResult::condition)
      .def(
          "T_tracker_base",
          [](const IdentificationResult& r, const CalibrationModel& c) {
            return to_array(checked_result(c, r).T_tracker_base(c));
          },
          py::arg("model"),
          "The calibrated T_tracker_base (4 x 4): the fit with the first joint's axis error folded in, the\n"
          "base of the calibrated URDF (not the frame of `values`: use T_tracker_base_fit with them).")
      .def(
          "brief_report",
          [](const IdentificationResult& r, const CalibrationModel& c) { return checked_result(c, r).brief_report(c); },
          py::arg("model"))
      .def("__repr__", [](const IdentificationResult& r) {
        return fmt::format("IdentificationResult({} parameters, rms {:.4f} -> {:.4f} mm, condition {:.3g}, {})",
                           r.estimated.size(), r.initial_rms_mm, r.final_rms_mm, r.condition,
                           r.converged ? "converged" : "not converged");
      });
  m.def(
      "identify",
      [](const CalibrationModel& c, const Array& q, const Array& markers, const IdentifyOptions& o) {
        const auto obs = observations_from(c, q, markers);
        py::gil_scoped_release free;
        return identify(c, obs, o);
      },
      py::arg("model"), py::arg("q"), py::arg("markers"), py::arg("options") = IdentifyOptions{},
      "Identifies the model's parameters from q (n, N) and markers (n, M, 3), NaN = not seen.\n"
      "InputError when the data cannot define the base or hold too few independent equations.");
  py::class_<Adequacy>(m, "Adequacy",
                       "The residual against the stated tracker noise: chi2 = sum r^2 / sigma^2 on dof = n - p;\n"
                       "inadequate when p_value < 0.001 and ratio > 1.1; noise_overstated on the other tail.")
      .def_readonly("tested", &Adequacy::tested)
      .def_readonly("sigma_mm", &Adequacy::sigma_mm)
      .def_readonly("residual_rms_mm", &Adequacy::residual_rms_mm)
      .def_readonly("expected_rms_mm", &Adequacy::expected_rms_mm)
      .def_readonly("ratio", &Adequacy::ratio)
      .def_readonly("chi2", &Adequacy::chi2)
      .def_readonly("dof", &Adequacy::dof)
      .def_readonly("p_value", &Adequacy::p_value)
      .def_readonly("adequate", &Adequacy::adequate)
      .def_readonly("noise_overstated", &Adequacy::noise_overstated)
      .def("__repr__", [](const Adequacy& a) {
        return fmt::format("Adequacy(ratio={:.3f}, p_value={:.3g}, adequate={}, noise_overstated={})", a.ratio,
                           a.p_value, a.adequate ? "True" : "False", a.noise_overstated ? "True" : "False");
      });
  m.def(
      "assess_adequacy",
      [](const IdentificationResult& r, double noise_m) {
        if (!(noise_m > 0) || !std::isfinite(noise_m)) throw py::value_error("noise_m: a stated noise > 0 m per axis");
        return assess_adequacy(r, noise_m);
      },
      py::arg("result"), py::arg("noise_m"),
      "Does the model explain the data down to the stated tracker noise (m per axis)? As calibrate identify's\n"
      "--tracker-noise: when not adequate, its covariance understates the error by about ratio^2.");
  m.def(
      "verify",
      [](const CalibrationModel& c, const Array& T, const Eigen::VectorXd& values, const Array& q,
         const Array& markers) {
        const Verification v =
            verify(c, pose_from(T, "T_tracker_base"), checked_values(c, values), observations_from(c, q, markers));
        py::dict out;
        out["mean_mm"] = v.overall.mean_mm;
        out["rms_mm"] = v.overall.rms_mm;
        out["max_mm"] = v.overall.max_mm;
        out["count"] = v.overall.count;
        out["errors_mm"] = py::array_t<double>(py::ssize_t(v.errors_mm.size()), v.errors_mm.data());
        return out;
      },
      py::arg("model"), py::arg("T_tracker_base"), py::arg("values"), py::arg("q"), py::arg("markers"),
      "Distances between predicted and observed markers: a dict of mean_mm, rms_mm, max_mm, count, errors_mm.");
  m.def(
      "predicted_rms_error_mm",
      [](const CalibrationModel& c, const IdentificationResult& r, const Array& q) {
        return 1e3 * predicted_rms_error(c, checked_result(c, r), configurations_from(q, c.chain(), "q"));
      },
      py::arg("model"), py::arg("result"), py::arg("q"),
      "RMS marker error (mm) the covariance predicts at q (n, N), noise excluded.");
  m.def(
      "read_measurements",
      [](const py::object& path, const KinematicChain& chain, int n_markers) {
        const auto obs = read_measurements(path_text(path), chain, n_markers);
        py::array_t<double> q({py::ssize_t(obs.size()), py::ssize_t(chain.dof())});
        for (size_t i = 0; i < obs.size(); ++i)
          for (int j = 0; j < chain.dof(); ++j) q.mutable_at(py::ssize_t(i), j) = obs[i].q(j);
        return py::make_tuple(q, markers_of(obs, n_markers));
      },
      py::arg("path"), py::arg("chain"), py::arg("n_markers"),
      "Reads a measurement CSV (q1..qN, m1_x..mM_z): (q (n, N), markers (n, M, 3)). InputError naming\n"
      "the file, line and column on bad input.");
}

}  // namespace

void bind_calibration(py::module_& m) {
  m.doc() = "Kinematic calibration: model, simulated truth, identification, verification.";
  bind_model(m);
  bind_simulation(m);
  bind_identification(m);
}

}  // namespace metrobot::python
