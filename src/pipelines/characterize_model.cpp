#include "metrobot/pipelines/characterize_model.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/mpi.hpp"

namespace metrobot::pipelines {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace metrobot::acoustics;

std::string holography_model_json(const CharacterizeAcousticsResult& r, const std::string& mesh_name) {
  const HolographyOptions& o = r.holography_options;
  json fr = json::array();
  for (const auto& f : r.frequencies) {
    json re = json::array(), im = json::array();
    for (const cd& d : f.holography->density) re.push_back(d.real()), im.push_back(d.imag());
    fr.push_back({{"frequency_hz", f.frequency_hz}, {"density_re", re}, {"density_im", im}});
  }
  const json j = {{"format", kHolographyModelFormat},
                  {"what", "single-layer density on the scanned surface (near-field acoustic holography)"},
                  {"convention", "p(t) = Re{P e^{+i w t}}; base frame, turntable at angle 0; m, Hz, Pa"},
                  {"mesh", mesh_name},
                  {"elements", to_string(o.surface.elements)},
                  {"geometry", to_string(o.surface.geometry)},
                  {"layer", to_string(o.layer)},
                  {"eta_factor", o.eta_factor},
                  {"quadrature_tolerance", o.quadrature_tolerance},
                  {"sound_speed_m_s", o.medium.sound_speed_m_s},
                  {"density_kg_m3", o.medium.density_kg_m3},
                  {"frequencies", fr}};
  return j.dump(1) + "\n";
}

HolographyModelFile read_holography_model(const std::string& dir) {
  const std::string path = (fs::path(dir) / "model.json").string();
  if (!fs::exists(path))
    throw InputError(dir, 0, "model", "holds no acoustic model (no model.json; written by metrobot characterize)");
  json j;
  try {
    j = json::parse(read_text_file(path));
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", std::string("not JSON: ") + e.what());
  }
  HolographyModelFile m;
  m.dir = dir;
  std::string key = "format";
  try {
    if (j.at("format").get<std::string>() != kHolographyModelFormat)
      throw InputError(path, 0, "format", "not a holography model", j.at("format").get<std::string>());
    key = "mesh";
    const std::string mesh = (fs::path(dir) / j.at("mesh").get<std::string>()).string();
    m.mesh = read_mesh(mesh);
    key = "elements";
    m.options.surface.elements = parse_element_kind(j.at("elements").get<std::string>(), "elements");
    key = "geometry";
    m.options.surface.geometry = bem_geometry_from_string(j.at("geometry").get<std::string>(), "geometry");
    key = "layer";
    m.options.layer = holography_layer_from_string(j.value("layer", std::string("single")), "layer");
    key = "eta_factor";
    m.options.eta_factor = j.value("eta_factor", 4.0);
    key = "quadrature_tolerance";
    m.options.quadrature_tolerance = j.at("quadrature_tolerance").get<double>();
    key = "sound_speed_m_s";
    m.options.medium.sound_speed_m_s = j.at("sound_speed_m_s").get<double>();
    key = "density_kg_m3";
    m.options.medium.density_kg_m3 = j.at("density_kg_m3").get<double>();
    m.options.medium.validate();
    key = "frequencies";
    for (const auto& f : j.at("frequencies")) {
      const auto& re = f.at("density_re");
      const auto& im = f.at("density_im");
      if (re.size() != im.size()) throw InputError(path, 0, key, "density_re and density_im differ in length");
      Eigen::VectorXcd d(long(re.size()));
      for (size_t i = 0; i < re.size(); ++i) d(long(i)) = cd(re[i].get<double>(), im[i].get<double>());
      m.frequencies_hz.push_back(f.at("frequency_hz").get<double>());
      m.densities.push_back(std::move(d));
    }
  } catch (const json::exception& e) {
    throw InputError(path, 0, key, std::string("missing or of the wrong type (") + e.what() + ")");
  } catch (const InputError& e) {
    if (!e.file().empty()) throw;
    throw InputError(path, 0, key, e.message(), e.value());
  }
  if (m.frequencies_hz.empty()) throw InputError(path, 0, "frequencies", "the model has no frequency");
  return m;
}

std::vector<PressureSample> predict_holography_model(const HolographyModelFile& m, const std::vector<Vec3>& targets) {
  require_outside_object(m.mesh, targets);
  const BemProblem P = bem_problem(m.mesh, m.options.surface, m.dir + "/model.json mesh");
  BemSolveOptions so;
  so.quadrature_tolerance = m.options.quadrature_tolerance;
  so.medium = m.options.medium;
  so.progress = false;
  const size_t nf = m.frequencies_hz.size();
  for (size_t f = 0; f < nf; ++f)
    if (m.densities[f].size() != P.unknowns())
      throw InputError(m.dir + "/model.json", 0, fmt::format("frequencies[{}].density_re", f),
                       fmt::format("{} values for the mesh's {} unknowns", m.densities[f].size(), P.unknowns()));
  // Every frequency costs the same (the same targets and unknowns): shared out evenly.
  std::vector<double> packed;  // per frequency: its index, then the targets' re, im
  for (int k : mpi::share(std::vector<double>(nf, 1.0), mpi::size(), mpi::rank())) {
    const size_t f = size_t(k);
    BemSolution s;
    const bool combined = m.options.layer == HolographyLayer::Combined;
    s.formulation = combined ? BemFormulation::Combined : BemFormulation::Single;
    s.frequency_hz = m.frequencies_hz[f];
    s.wavenumber = 2 * M_PI * s.frequency_hz / m.options.medium.sound_speed_m_s;
    s.eta = combined ? m.options.eta_factor * s.wavenumber : 0.0;  // holography_model's coupling
    s.density = m.densities[f];
    packed.push_back(double(f));
    for (const cd& p : bem_predict(P, s, targets, so)) packed.push_back(p.real()), packed.push_back(p.imag());
  }
  const std::vector<std::vector<double>> all = mpi::gather(packed);
  std::vector<PressureSample> rows;
  if (!mpi::is_root()) return rows;
  rows.resize(targets.size() * nf);
  const size_t stride = 1 + 2 * targets.size();
  for (const auto& part : all)
    for (size_t at = 0; at + stride <= part.size(); at += stride) {
      const size_t f = size_t(part[at]);
      for (size_t i = 0; i < targets.size(); ++i)
        rows[i * nf + f] = {targets[i], m.frequencies_hz[f], cd(part[at + 1 + 2 * i], part[at + 2 + 2 * i])};
    }
  return rows;
}

}  // namespace metrobot::pipelines
