#pragma once
// A closed, non-spherical test object for the acoustic characterisation
// (header-only; links metrobot::acoustics): a 25 x 20 x 15 cm box with edges
// and corners rounded to 3 cm (the offset surface of a plain box, so its
// triangles are near-uniform), centred at `center`, with three sources
// inside it (a monopole, a point dipole, a second monopole out of phase by
// 90 degrees), all at least 4 cm from its surface.
#include <random>
#include <vector>

#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/acoustics/offset_mesh.hpp"
#include "metrobot/acoustics/sources.hpp"

namespace testutil {

inline metrobot::TriMesh plain_box(const metrobot::Vec3& half, const metrobot::Vec3& center) {
  metrobot::TriMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices_m.push_back(
        center + metrobot::Vec3((i & 1 ? 1 : -1) * half.x(), (i & 2 ? 1 : -1) * half.y(), (i & 4 ? 1 : -1) * half.z()));
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

/// The rounded box (outer size 0.25 x 0.20 x 0.15 m, edge radius 0.03 m) meshed at `edge_m`.
inline metrobot::TriMesh rounded_box(const metrobot::Vec3& center, double edge_m = 0.025) {
  metrobot::acoustics::OffsetMeshOptions o;
  o.distance_m = 0.03;
  o.target_edge_m = edge_m;
  return metrobot::acoustics::offset_mesh(plain_box(metrobot::Vec3(0.095, 0.07, 0.045), center), o).mesh;
}

inline std::vector<metrobot::acoustics::Source> rounded_box_sources(const metrobot::Vec3& center) {
  using metrobot::Vec3;
  using namespace metrobot::acoustics;
  std::vector<Source> s(3);
  s[0].kind = SourceKind::Monopole;
  s[0].position_m = center + Vec3(0.03, 0.02, 0.01);
  s[0].amplitude = 1.0;
  s[1].kind = SourceKind::PointDipole;
  s[1].position_m = center + Vec3(-0.04, -0.01, 0.0);
  s[1].axis = Vec3(0.0, 0.6, 0.8);
  s[1].amplitude = 0.02;
  s[2].kind = SourceKind::Monopole;
  s[2].position_m = center + Vec3(-0.01, -0.04, -0.02);
  s[2].amplitude = cd(0.0, 0.5);
  return s;
}

/// The mesh with every vertex moved by a Gaussian of `sigma_m` per axis (a scan's error).
inline metrobot::TriMesh perturbed(metrobot::TriMesh m, double sigma_m, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sigma_m);
  for (auto& v : m.vertices_m) v += metrobot::Vec3(n(rng), n(rng), n(rng));
  return m;
}

}  // namespace testutil
