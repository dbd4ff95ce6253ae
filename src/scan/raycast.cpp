#include "metrobot/scan/raycast.hpp"

#include <utility>

namespace metrobot::scan {

MeshBvh::MeshBvh(TriMesh mesh) : mesh_(std::move(mesh)), bvh_(mesh_.vertices_m, mesh_.triangles) {}

namespace {

TriMesh concatenate(const std::vector<TriMesh>& meshes) {
  TriMesh all;
  size_t nv = 0, nt = 0;
  for (const auto& m : meshes) {
    nv += m.vertices_m.size();
    nt += m.triangles.size();
  }
  all.vertices_m.reserve(nv);
  all.triangles.reserve(nt);
  for (const auto& m : meshes) {
    const int base = static_cast<int>(all.vertices_m.size());
    all.vertices_m.insert(all.vertices_m.end(), m.vertices_m.begin(), m.vertices_m.end());
    for (const auto& t : m.triangles) all.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  return all;
}

}  // namespace

MeshBvh::MeshBvh(const std::vector<TriMesh>& meshes) : MeshBvh(concatenate(meshes)) {}

}  // namespace metrobot::scan
