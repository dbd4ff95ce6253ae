#include "metrobot/report/scan_mesh_view.hpp"

#include <array>
#include <cmath>
#include <map>
#include <utility>

namespace metrobot::report {

std::vector<Facet> clustered_facets(const TriMesh& M, const std::vector<double>& vertex_values, double cell) {
  std::map<std::array<long, 3>, int> cluster_of;
  std::vector<Vec3> csum;
  std::vector<double> cerr;
  std::vector<int> ccount, vcluster(M.vertices_m.size());
  for (size_t i = 0; i < M.vertices_m.size(); ++i) {
    const Vec3& p = M.vertices_m[i];
    const std::array<long, 3> key{std::lround(p.x() / cell), std::lround(p.y() / cell), std::lround(p.z() / cell)};
    auto [it, fresh] = cluster_of.try_emplace(key, static_cast<int>(csum.size()));
    if (fresh) {
      csum.push_back(Vec3::Zero());
      cerr.push_back(0);
      ccount.push_back(0);
    }
    const int c = it->second;
    vcluster[i] = c;
    csum[c] += p;
    cerr[c] += vertex_values[i];
    ++ccount[c];
  }
  Vec3 mesh_center = Vec3::Zero();
  for (size_t c = 0; c < csum.size(); ++c) {
    csum[c] /= ccount[c];
    cerr[c] /= ccount[c];
    mesh_center += csum[c];
  }
  mesh_center /= std::max<size_t>(1, csum.size());
  std::vector<Facet> facets;
  double outward = 0;
  for (const auto& t : M.triangles) {
    const int a = vcluster[t[0]], b = vcluster[t[1]], c = vcluster[t[2]];
    if (a == b || b == c || a == c) continue;
    Facet f;
    f.corners = {P3{csum[a].x(), csum[a].y(), csum[a].z()}, P3{csum[b].x(), csum[b].y(), csum[b].z()},
                 P3{csum[c].x(), csum[c].y(), csum[c].z()}};
    f.value = (cerr[a] + cerr[b] + cerr[c]) / 3;
    outward += (csum[b] - csum[a]).cross(csum[c] - csum[a]).dot((csum[a] + csum[b] + csum[c]) / 3 - mesh_center);
    facets.push_back(f);
  }
  if (outward < 0)  // the mesh is wound inwards: flip so that back faces are culled
    for (auto& f : facets) std::swap(f.corners[1], f.corners[2]);
  return facets;
}

}  // namespace metrobot::report
