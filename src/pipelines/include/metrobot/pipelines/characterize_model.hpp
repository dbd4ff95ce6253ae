#pragma once
// The reconstructed acoustic model of `characterize` as files, and the
// prediction `metrobot acoustic predict --model DIR` makes from them:
//   DIR/model.json  {"format": "metrobot-holography-model/1", "mesh": "object.ply",
//                    "elements", "geometry", "layer", "eta_factor", "quadrature_tolerance", "sound_speed_m_s",
//                    "density_kg_m3", "convention", "frequencies": [{"frequency_hz",
//                    "density_re": [...], "density_im": [...]}]}
//   DIR/object.ply  the believed (scanned) closed surface, base frame, metres
// The model is the holography's single-layer density on that surface at each
// frequency; the pressure at x outside the object is its single-layer
// potential (p(t) = Re{P e^{+iwt}}). Units m, Hz, Pa.
#include <string>
#include <vector>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/pipelines/characterize_acoustics.hpp"

namespace metrobot::pipelines {

inline constexpr const char* kHolographyModelFormat = "metrobot-holography-model/1";

/// model.json's text for the result (the mesh is result.object, written by
/// the caller as `mesh_name` beside it).
std::string holography_model_json(const CharacterizeAcousticsResult& result,
                                  const std::string& mesh_name = "object.ply");

/// A model read back from DIR.
struct HolographyModelFile {
  std::string dir;
  acoustics::TriMesh mesh;
  acoustics::HolographyOptions options;
  std::vector<double> frequencies_hz;
  std::vector<Eigen::VectorXcd> densities;
};
/// InputError naming DIR/model.json and the key (a missing or malformed key,
/// another format, a density whose length is not the mesh's unknowns), or the
/// mesh file.
HolographyModelFile read_holography_model(const std::string& dir);

/// Rows x,y,z,frequency,re,im, target-major (every frequency of a target,
/// then the next). InputError naming targets[i] for a target inside the
/// object. Under mpirun (core/mpi.hpp) the frequencies are shared out over
/// the ranks and gathered at rank 0, which gets every row (the same values
/// as one process); the other ranks get none.
std::vector<acoustics::PressureSample> predict_holography_model(const HolographyModelFile& model,
                                                                const std::vector<Vec3>& targets_m);

}  // namespace metrobot::pipelines
