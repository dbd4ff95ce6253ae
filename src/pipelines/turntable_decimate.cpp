// Decimation of a closed surface to an acoustic resolution (turntable_decimate.hpp).
#include "metrobot/pipelines/turntable_decimate.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iterator>
#include <queue>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>

#include "metrobot/core/error.hpp"
#include "metrobot/core/timing.hpp"
#include "metrobot/core/triangle_bvh.hpp"

namespace metrobot::pipelines {
namespace {

using Tri = std::array<int, 3>;
using Mat4 = Eigen::Matrix4d;

double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return l > 0 ? 2 * std::sqrt(3.0) * (b - a).cross(c - a).norm() / l : 0;
}

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const double s = n.norm();
  return s > 0 ? Vec3(n / s) : Vec3::Zero();
}

/// The mesh with vertex -> triangle adjacency, the quadrics and the checks
/// every operation needs. Triangles never change orientation.
class Surface {
 public:
  Surface(const TriMesh& m, const DecimateOptions& o) : o_(o), p_(m.vertices_m), t_(m.triangles) {
    const size_t nv = p_.size();
    vt_.assign(nv, {});
    q_.assign(nv, Mat4::Zero());
    w_.assign(nv, 0.0);
    version_.assign(nv, 0);
    alive_v_.assign(nv, 1);
    alive_t_.assign(t_.size(), 1);
    for (size_t i = 0; i < t_.size(); ++i) {
      const Tri& t = t_[i];
      const Vec3 n = unit_normal(p_[t[0]], p_[t[1]], p_[t[2]]);
      const double area = 0.5 * (p_[t[1]] - p_[t[0]]).cross(p_[t[2]] - p_[t[0]]).norm();
      Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(p_[t[0]]));
      const Mat4 k = area * plane * plane.transpose();
      for (int c : t) {
        vt_[size_t(c)].push_back(int(i));
        q_[size_t(c)] += k;
        w_[size_t(c)] += area;
      }
    }
  }

  int collapse_pass(double below_m);
  int flip_pass();
  void relax(const TriangleBvh& original);
  TriMesh result() const;

 private:
  std::vector<int> neighbours(int v) const {
    std::vector<int> n;
    for (int ti : vt_[size_t(v)])
      for (int c : t_[size_t(ti)])
        if (c != v) n.push_back(c);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }
  double error(int u, int v, const Vec3& p) const {
    const Eigen::Vector4d x(p.x(), p.y(), p.z(), 1.0);
    const double w = w_[size_t(u)] + w_[size_t(v)];
    return w > 0 ? std::max(0.0, x.dot((q_[size_t(u)] + q_[size_t(v)]) * x) / w) : 0.0;
  }
  bool topology_allows(int u, int v) const;
  bool geometry_allows(int u, int v, const Vec3& p) const;
  bool try_collapse(int u, int v);
  bool try_flip(int ti, int corner);
  void remove_from(int v, int ti) {
    auto& l = vt_[size_t(v)];
    l.erase(std::remove(l.begin(), l.end(), ti), l.end());
  }

  const DecimateOptions& o_;
  std::vector<Vec3> p_;
  std::vector<Tri> t_;
  std::vector<std::vector<int>> vt_;
  std::vector<Mat4> q_;
  std::vector<double> w_;
  std::vector<int> version_;
  std::vector<char> alive_v_, alive_t_;
};

// The link condition on a closed manifold: u and v share exactly the two
// vertices opposite their edge, both of valence > 3, and the merged vertex
// keeps valence >= 3.
bool Surface::topology_allows(int u, int v) const {
  std::vector<int> opposite;
  for (int ti : vt_[size_t(u)]) {
    const Tri& t = t_[size_t(ti)];
    if (t[0] != v && t[1] != v && t[2] != v) continue;
    for (int c : t)
      if (c != u && c != v) opposite.push_back(c);
  }
  if (opposite.size() != 2 || opposite[0] == opposite[1]) return false;
  const std::vector<int> nu = neighbours(u), nv = neighbours(v);
  std::vector<int> common;
  std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
  if (common.size() != 2) return false;
  for (int c : opposite)
    if (vt_[size_t(c)].size() <= 3) return false;
  return vt_[size_t(u)].size() + vt_[size_t(v)].size() >= 7;
}

// Every triangle that remains around u and v, with the merged vertex at p:
// normal turned by less than the limit, quality above the floor, edges not
// too long.
bool Surface::geometry_allows(int u, int v, const Vec3& p) const {
  const double cos_max = std::cos(o_.max_normal_change_rad), max_edge = o_.max_edge_factor * o_.target_edge_m;
  // The quality floor: the option's, or the worst triangle replaced when that is worse (slivers may go).
  double floor = o_.min_quality;
  for (int w : {u, v})
    for (int ti : vt_[size_t(w)]) {
      const Tri& t = t_[size_t(ti)];
      floor = std::min(floor, quality(p_[t[0]], p_[t[1]], p_[t[2]]));
    }
  for (int w : {u, v})
    for (int ti : vt_[size_t(w)]) {
      const Tri& t = t_[size_t(ti)];
      const bool has_u = t[0] == u || t[1] == u || t[2] == u, has_v = t[0] == v || t[1] == v || t[2] == v;
      if (has_u && has_v) continue;  // removed by the collapse
      std::array<Vec3, 3> c;
      for (int k = 0; k < 3; ++k) c[size_t(k)] = (t[size_t(k)] == w) ? p : p_[size_t(t[size_t(k)])];
      const Vec3 n0 = unit_normal(p_[t[0]], p_[t[1]], p_[t[2]]), n1 = unit_normal(c[0], c[1], c[2]);
      if (n1.dot(n0) < cos_max || quality(c[0], c[1], c[2]) < floor) return false;
      for (int k = 0; k < 3; ++k)
        if (t[size_t(k)] != w && (p_[size_t(t[size_t(k)])] - p).norm() > max_edge) return false;
    }
  return true;
}

bool Surface::try_collapse(int u, int v) {
  if (!topology_allows(u, v)) return false;
  std::array<Vec3, 3> candidates = {p_[size_t(u)], p_[size_t(v)], 0.5 * (p_[size_t(u)] + p_[size_t(v)])};
  std::sort(candidates.begin(), candidates.end(),
            [&](const Vec3& a, const Vec3& b) { return error(u, v, a) < error(u, v, b); });
  const double max_err2 = o_.max_error_m * o_.max_error_m;
  for (const Vec3& p : candidates) {
    if (error(u, v, p) > max_err2) return false;
    if (!geometry_allows(u, v, p)) continue;
    const std::vector<int> around_v = vt_[size_t(v)];
    for (int ti : around_v) {
      Tri& t = t_[size_t(ti)];
      if (t[0] == u || t[1] == u || t[2] == u) {
        alive_t_[size_t(ti)] = 0;
        for (int c : t) remove_from(c, ti);
      } else {
        for (int& c : t)
          if (c == v) c = u;
        vt_[size_t(u)].push_back(ti);
      }
    }
    vt_[size_t(v)].clear();
    alive_v_[size_t(v)] = 0;
    p_[size_t(u)] = p;
    q_[size_t(u)] += q_[size_t(v)];
    w_[size_t(u)] += w_[size_t(v)];
    ++version_[size_t(u)];
    return true;
  }
  return false;
}

using Edge = std::tuple<double, int, int, int, int>;  // length, u, v, version u, version v
using EdgeQueue = std::priority_queue<Edge, std::vector<Edge>, std::greater<>>;

int Surface::collapse_pass(double below_m) {
  EdgeQueue queue;
  auto push_of = [&](int u) {
    for (int w : neighbours(u)) {
      const double l = (p_[size_t(u)] - p_[size_t(w)]).norm();
      if (l < below_m) queue.emplace(l, u, w, version_[size_t(u)], version_[size_t(w)]);
    }
  };
  for (size_t v = 0; v < p_.size(); ++v)
    if (alive_v_[v]) push_of(int(v));
  int done = 0;
  while (!queue.empty()) {
    const auto [l, u, v, vu, vv] = queue.top();
    queue.pop();
    if (!alive_v_[size_t(u)] || !alive_v_[size_t(v)] || version_[size_t(u)] != vu || version_[size_t(v)] != vv)
      continue;
    if (!try_collapse(u, v)) continue;
    ++done;
    push_of(u);
  }
  return done;
}

// Flips the edge of triangle ti starting at `corner` when the two triangles
// are nearly coplanar and the four vertices' valences get closer to 6.
bool Surface::try_flip(int ti, int corner) {
  const Tri t1 = t_[size_t(ti)];
  const int a = t1[size_t(corner)], b = t1[size_t((corner + 1) % 3)], c = t1[size_t((corner + 2) % 3)];
  int tj = -1, d = -1;
  for (int s : vt_[size_t(b)]) {
    const Tri& t = t_[size_t(s)];
    for (int k = 0; k < 3; ++k)
      if (s != ti && t[size_t(k)] == b && t[size_t((k + 1) % 3)] == a) tj = s, d = t[size_t((k + 2) % 3)];
  }
  if (tj < 0 || c == d || (p_[size_t(c)] - p_[size_t(d)]).norm() > o_.max_edge_factor * o_.target_edge_m) return false;
  const std::vector<int> nc = neighbours(c);
  if (std::binary_search(nc.begin(), nc.end(), d)) return false;  // c-d is already an edge
  auto val = [&](int x) { return int(vt_[size_t(x)].size()); };
  auto dev = [](int x) { return (x - 6) * (x - 6); };
  const int before = dev(val(a)) + dev(val(b)) + dev(val(c)) + dev(val(d));
  const int after = dev(val(a) - 1) + dev(val(b) - 1) + dev(val(c) + 1) + dev(val(d) + 1);
  if (after >= before || val(a) <= 3 || val(b) <= 3) return false;
  const Vec3 n1 = unit_normal(p_[a], p_[b], p_[c]), n2 = unit_normal(p_[b], p_[a], p_[d]);
  const double cos_flat = std::cos(0.25);
  if (n1.dot(n2) < cos_flat) return false;
  const Vec3 m1 = unit_normal(p_[a], p_[d], p_[c]), m2 = unit_normal(p_[d], p_[b], p_[c]);
  if (m1.dot(n1) < cos_flat || m2.dot(n1) < cos_flat || m1.dot(n2) < cos_flat || m2.dot(n2) < cos_flat) return false;
  const double floor = std::min(o_.min_quality, std::min(quality(p_[a], p_[b], p_[c]), quality(p_[b], p_[a], p_[d])));
  if (std::min(quality(p_[a], p_[d], p_[c]), quality(p_[d], p_[b], p_[c])) < floor) return false;
  t_[size_t(ti)] = {a, d, c};
  t_[size_t(tj)] = {d, b, c};
  remove_from(b, ti);
  vt_[size_t(d)].push_back(ti);
  remove_from(a, tj);
  vt_[size_t(c)].push_back(tj);
  return true;
}

int Surface::flip_pass() {
  int done = 0;
  for (size_t ti = 0; ti < t_.size(); ++ti)
    if (alive_t_[ti])
      for (int k = 0; k < 3; ++k)
        if (try_flip(int(ti), k)) {
          ++done;
          break;
        }
  return done;
}

// Each vertex off a feature moves half-way towards its neighbours' mean in
// its tangent plane, then onto the original surface; a move that would turn
// a triangle's normal by more than the collapse limit, make one below the
// quality floor or an edge too long is not made.
void Surface::relax(const TriangleBvh& original) {
  const double cos_feature = std::cos(o_.feature_angle_rad), cos_max = std::cos(o_.max_normal_change_rad);
  const double max_edge = o_.max_edge_factor * o_.target_edge_m;
  for (size_t v = 0; v < p_.size(); ++v) {
    if (!alive_v_[v]) continue;
    std::vector<Vec3> normals;
    Vec3 n = Vec3::Zero();
    for (int ti : vt_[v]) {
      const Tri& t = t_[size_t(ti)];
      normals.push_back(unit_normal(p_[t[0]], p_[t[1]], p_[t[2]]));
      n += normals.back();
    }
    bool feature = n.norm() == 0;
    for (size_t i = 0; i < normals.size() && !feature; ++i)
      for (size_t j = i + 1; j < normals.size() && !feature; ++j) feature = normals[i].dot(normals[j]) < cos_feature;
    if (feature) continue;
    n.normalize();
    Vec3 mean = Vec3::Zero();
    const std::vector<int> nb = neighbours(int(v));
    for (int w : nb) mean += p_[size_t(w)];
    mean /= double(nb.size());
    Vec3 d = 0.5 * (mean - p_[v]);
    d -= n * n.dot(d);
    const Vec3 old = p_[v];
    p_[v] = original.closest_point(old + d).point;
    bool ok = true;
    for (size_t i = 0; i < vt_[v].size() && ok; ++i) {
      const Tri& t = t_[size_t(vt_[v][i])];
      ok = unit_normal(p_[t[0]], p_[t[1]], p_[t[2]]).dot(normals[i]) >= cos_max &&
           quality(p_[t[0]], p_[t[1]], p_[t[2]]) >= o_.min_quality;
    }
    for (size_t i = 0; i < nb.size() && ok; ++i) ok = (p_[size_t(nb[i])] - p_[v]).norm() <= max_edge;
    if (!ok) p_[v] = old;
  }
}

TriMesh Surface::result() const {
  TriMesh m;
  std::vector<int> map(p_.size(), -1);
  for (size_t ti = 0; ti < t_.size(); ++ti) {
    if (!alive_t_[ti]) continue;
    Tri out;
    for (int k = 0; k < 3; ++k) {
      int& id = map[size_t(t_[ti][size_t(k)])];
      if (id < 0) {
        id = int(m.vertices_m.size());
        m.vertices_m.push_back(p_[size_t(t_[ti][size_t(k)])]);
      }
      out[size_t(k)] = id;
    }
    m.triangles.push_back(out);
  }
  return m;
}

void require(bool ok, const char* field, const std::string& what, double value) {
  if (!ok) throw InputError("", 0, field, what, fmt::format("{}", value));
}

}  // namespace

void DecimateOptions::validate() const {
  require(std::isfinite(target_edge_m) && target_edge_m > 0, "target_edge_m", "must be positive (m)", target_edge_m);
  require(std::isfinite(collapse_factor) && collapse_factor > 0 && collapse_factor <= 1, "collapse_factor",
          "must be in (0, 1]", collapse_factor);
  require(std::isfinite(max_edge_factor) && max_edge_factor >= 1, "max_edge_factor", "must be at least 1",
          max_edge_factor);
  require(std::isfinite(max_error_m) && max_error_m >= 0, "max_error_m", "must be non-negative (m)", max_error_m);
  require(std::isfinite(max_normal_change_rad) && max_normal_change_rad > 0 && max_normal_change_rad < M_PI / 2,
          "max_normal_change_rad", "must be in (0, pi/2) (rad)", max_normal_change_rad);
  require(std::isfinite(min_quality) && min_quality >= 0 && min_quality < 1, "min_quality", "must be in [0, 1)",
          min_quality);
  require(std::isfinite(feature_angle_rad) && feature_angle_rad > 0, "feature_angle_rad", "must be positive (rad)",
          feature_angle_rad);
  require(relax_iterations >= 0, "relax_iterations", "must be non-negative", relax_iterations);
}

DecimationResult decimate_closed_surface(const TriMesh& mesh, const DecimateOptions& o, const std::string& source) {
  o.validate();
  if (!is_closed_oriented(mesh))
    throw InputError(source, 0, "mesh", "is not a closed, consistently oriented surface: it cannot be decimated");
  const auto t0 = std::chrono::steady_clock::now();
  DecimationResult r;
  Surface s(mesh, o);
  for (int pass = 0; pass < 4; ++pass) {
    const int n = s.collapse_pass(o.collapse_factor * o.target_edge_m);
    r.collapses += n;
    if (n == 0) break;
  }
  const TriangleBvh original(mesh.vertices_m, mesh.triangles);
  for (int it = 0; it < o.relax_iterations + 1; ++it) {
    r.flips += s.flip_pass();
    if (it < o.relax_iterations) s.relax(original);
  }
  r.collapses += s.collapse_pass(o.collapse_factor * o.target_edge_m);
  r.mesh = s.result();
  MB_DEMAND(is_closed_oriented(r.mesh), "a decimation step broke the surface");
  double sum = 0;
  int count = 0;
  r.min_quality = 1;
  for (const Tri& t : r.mesh.triangles) {
    const Vec3 &a = r.mesh.vertices_m[size_t(t[0])], &b = r.mesh.vertices_m[size_t(t[1])],
               &c = r.mesh.vertices_m[size_t(t[2])];
    for (const double l : {(b - a).norm(), (c - b).norm(), (a - c).norm()}) {
      sum += l;
      ++count;
      r.max_edge_m = std::max(r.max_edge_m, l);
    }
    r.min_quality = std::min(r.min_quality, quality(a, b, c));
  }
  r.mean_edge_m = count ? sum / count : 0;
  r.time_s = seconds_since(t0);
  return r;
}

}  // namespace metrobot::pipelines
