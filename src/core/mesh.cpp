#include "metrobot/core/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "metrobot/core/error.hpp"
#include "metrobot/core/triangle_bvh.hpp"

namespace metrobot {

Vec3 mesh_min(const TriMesh& m) {
  Vec3 r = Vec3::Constant(INFINITY);
  for (const auto& v : m.vertices_m) r = r.cwiseMin(v);
  return r;
}

Vec3 mesh_max(const TriMesh& m) {
  Vec3 r = Vec3::Constant(-INFINITY);
  for (const auto& v : m.vertices_m) r = r.cwiseMax(v);
  return r;
}

TriMesh welded(const TriMesh& m, double rel_tol) {
  const int nv = static_cast<int>(m.vertices_m.size());
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (const auto& t : m.triangles)
    for (int k : t) {
      MB_DEMAND(k >= 0 && k < nv, "welded: triangle index out of range");
      lo = lo.cwiseMin(m.vertices_m[k]);
      hi = hi.cwiseMax(m.vertices_m[k]);
    }
  TriMesh r;
  if (m.triangles.empty()) return r;
  const double q = std::max(1e-12, rel_tol * (hi - lo).norm());
  std::map<std::array<long long, 3>, int> index;
  for (const auto& t : m.triangles) {
    std::array<int, 3> w{};
    for (int c = 0; c < 3; ++c) {
      const Vec3& v = m.vertices_m[t[c]];
      const std::array<long long, 3> key = {std::llround(v.x() / q), std::llround(v.y() / q), std::llround(v.z() / q)};
      auto [it, fresh] = index.emplace(key, static_cast<int>(r.vertices_m.size()));
      if (fresh) r.vertices_m.push_back(v);
      w[c] = it->second;
    }
    if (w[0] != w[1] && w[1] != w[2] && w[0] != w[2]) r.triangles.push_back(w);
  }
  return r;
}

bool is_closed_oriented(const TriMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) ++directed[{t[c], t[(c + 1) % 3]}];
  for (const auto& [e, count] : directed) {
    if (count != 1) return false;
    const auto back = directed.find({e.second, e.first});
    if (back == directed.end() || back->second != 1) return false;
  }
  return !mesh.triangles.empty();
}

std::optional<SelfIntersection> find_self_intersection(const TriMesh& mesh) {
  const TriangleBvh bvh(mesh.vertices_m, mesh.triangles);
  std::map<std::pair<int, int>, int> edges;  // undirected edge -> a triangle that has it
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.triangles[t][size_t(c)], b = mesh.triangles[t][size_t((c + 1) % 3)];
      edges.emplace(std::minmax(a, b), int(t));
    }
  auto shares = [&](int t, int a, int b) {
    for (int v : mesh.triangles[size_t(t)])
      if (v == a || v == b) return true;
    return false;
  };
  const double eps = 1e-7;
  for (const auto& [e, t] : edges) {
    const Vec3 &A = mesh.vertices_m[size_t(e.first)], &B = mesh.vertices_m[size_t(e.second)];
    double t_min = eps;
    for (int tries = 0; tries < 8; ++tries) {  // hits on a triangle at one of the edge's ends are skipped
      const auto hit = bvh.intersect(A, B - A, t_min, 1.0 - eps);
      if (!hit.hit) break;
      if (!shares(hit.triangle, e.first, e.second)) return SelfIntersection{t, hit.triangle, A + hit.t * (B - A)};
      t_min = hit.t + eps;
    }
  }
  return std::nullopt;
}

double enclosed_volume(const TriMesh& mesh) {
  double v = 0;
  for (const auto& t : mesh.triangles)
    v += mesh.vertices_m[size_t(t[0])].dot(mesh.vertices_m[size_t(t[1])].cross(mesh.vertices_m[size_t(t[2])])) / 6.0;
  return v;
}

}  // namespace metrobot
