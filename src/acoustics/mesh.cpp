// Geodesic spheres, mesh checks, measurement points and visiting order.
#include "metrobot/acoustics/mesh.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <tuple>

#include <fmt/format.h>

#include "metrobot/acoustics/bem.hpp"
#include "metrobot/core/error.hpp"

namespace metrobot::acoustics {

ElementKind parse_element_kind(const std::string& text, const std::string& field) {
  std::string t = text;
  for (auto& c : t) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (t == "P0") return ElementKind::P0;
  if (t == "P1") return ElementKind::P1;
  throw InputError("", 0, field, "element kind must be P0 or P1", text);
}

const char* to_string(ElementKind kind) { return kind == ElementKind::P0 ? "P0" : "P1"; }

void GeodesicSphereOptions::validate() const {
  if (!(std::isfinite(diameter_m) && diameter_m > 0))
    throw InputError("", 0, "diameter_m", "sphere diameter must be positive (m)", fmt::format("{}", diameter_m));
  if (!(std::isfinite(target_edge_m) && target_edge_m > 0))
    throw InputError("", 0, "target_edge_m", "target edge length must be positive (m)",
                     fmt::format("{}", target_edge_m));
  if (!center_m.allFinite()) throw InputError("", 0, "center_m", "sphere centre must be finite");
  if (geodesic_frequency(diameter_m, target_edge_m) > 200)
    throw InputError(
        "", 0, "target_edge_m",
        fmt::format("edge {} m on a {} m sphere needs more than 800,000 triangles", target_edge_m, diameter_m),
        fmt::format("{}", target_edge_m));
}

namespace {

struct Icosahedron {
  std::vector<Vec3> v;
  std::vector<std::array<int, 3>> f;
};

Icosahedron icosahedron() {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  Icosahedron ico;
  for (double a : {-1.0, 1.0})
    for (double b : {-p, p}) {
      ico.v.emplace_back(0, a, b);
      ico.v.emplace_back(a, b, 0);
      ico.v.emplace_back(b, 0, a);
    }
  for (auto& x : ico.v) x.normalize();
  double emin = 1e9;
  for (size_t i = 0; i < 12; ++i)
    for (size_t j = i + 1; j < 12; ++j) emin = std::min(emin, (ico.v[i] - ico.v[j]).norm());
  auto adj = [&](int i, int j) { return std::abs((ico.v[i] - ico.v[j]).norm() - emin) < 1e-9; };
  for (int i = 0; i < 12; ++i)
    for (int j = i + 1; j < 12; ++j)
      for (int k = j + 1; k < 12; ++k)
        if (adj(i, j) && adj(j, k) && adj(i, k)) {
          std::array<int, 3> t{i, j, k};
          if ((ico.v[j] - ico.v[i]).cross(ico.v[k] - ico.v[i]).dot(ico.v[i] + ico.v[j] + ico.v[k]) < 0)
            std::swap(t[1], t[2]);
          ico.f.push_back(t);
        }
  MB_DEMAND(ico.f.size() == 20, "icosahedron must have 20 faces");
  return ico;
}

/// Unit-sphere class-I subdivision with frequency nu. Shared nodes are keyed
/// canonically (corner id / edge (a<b, steps from a) / face interior) so that
/// faces agree on them exactly.
TriMesh unit_geodesic(int nu) {
  const Icosahedron ico = icosahedron();
  TriMesh m;
  std::map<std::tuple<int, int, int, int>, int> index;
  auto node = [&](int face, int i, int j) -> int {
    // barycentric integer weights on A, B, C of the face
    const auto& F = ico.f[face];
    const int w[3] = {nu - i - j, i, j};
    std::tuple<int, int, int, int> key;
    Vec3 pos;
    int nz = (w[0] > 0) + (w[1] > 0) + (w[2] > 0);
    if (nz == 1) {
      const int c = w[0] > 0 ? F[0] : (w[1] > 0 ? F[1] : F[2]);
      key = {0, c, 0, 0};
      pos = ico.v[c];
    } else if (nz == 2) {
      int a = -1, b = -1, wa = 0, wb = 0;
      for (int q = 0; q < 3; ++q)
        if (w[q] > 0) {
          if (a < 0) {
            a = F[q];
            wa = w[q];
          } else {
            b = F[q];
            wb = w[q];
          }
        }
      if (a > b) {
        std::swap(a, b);
        std::swap(wa, wb);
      }
      key = {1, a, b, wa};
      pos = ico.v[a] * (double(wa) / nu) + ico.v[b] * (double(wb) / nu);
    } else {
      key = {2, face, i, j};
      pos = ico.v[F[0]] * (double(w[0]) / nu) + ico.v[F[1]] * (double(w[1]) / nu) + ico.v[F[2]] * (double(w[2]) / nu);
    }
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    const int id = static_cast<int>(m.vertices_m.size());
    m.vertices_m.push_back(pos.normalized());
    index.emplace(key, id);
    return id;
  };
  for (int face = 0; face < 20; ++face)
    for (int i = 0; i < nu; ++i)
      for (int j = 0; i + j < nu; ++j) {
        m.triangles.push_back({node(face, i, j), node(face, i + 1, j), node(face, i, j + 1)});
        if (i + j < nu - 1)
          m.triangles.push_back({node(face, i + 1, j), node(face, i + 1, j + 1), node(face, i, j + 1)});
      }
  // Orientation follows the outward-wound faces (B-A, C-A with i along B, j along C).
  for (auto& t : m.triangles) {
    const Vec3 &a = m.vertices_m[t[0]], &b = m.vertices_m[t[1]], &c = m.vertices_m[t[2]];
    if ((b - a).cross(c - a).dot(a + b + c) < 0) std::swap(t[1], t[2]);
  }
  return m;
}

double unit_mean_edge(int nu) {
  // Mean edge of the unit subdivision, cached: it converges to c/nu quickly.
  static std::map<int, double> cache;
  auto it = cache.find(nu);
  if (it != cache.end()) return it->second;
  double e = edge_statistics(unit_geodesic(nu)).mean_m;
  cache.emplace(nu, e);
  return e;
}

}  // namespace

int geodesic_frequency(double diameter_m, double target_edge_m) {
  const double r = diameter_m / 2.0;
  // For large nu the mean edge is ~1.1 / nu on the unit sphere (asymptote checked below).
  const double est = 1.1 * r / target_edge_m;
  if (est > 400) return static_cast<int>(std::lround(est));
  int best = 1;
  double best_err = 1e300;
  const int lo = std::max(1, static_cast<int>(std::floor(est)) - 1), hi = static_cast<int>(std::ceil(est)) + 1;
  for (int nu = lo; nu <= hi; ++nu) {
    const double err = std::abs(r * unit_mean_edge(nu) - target_edge_m);
    if (err < best_err) {
      best_err = err;
      best = nu;
    }
  }
  return best;
}

TriMesh geodesic_sphere(const GeodesicSphereOptions& o, int* frequency_out) {
  o.validate();
  const int nu = geodesic_frequency(o.diameter_m, o.target_edge_m);
  TriMesh m = unit_geodesic(nu);
  const double r = o.diameter_m / 2.0;
  for (auto& v : m.vertices_m) v = o.center_m + r * v;
  if (frequency_out) *frequency_out = nu;
  return m;
}

EdgeStats edge_statistics(const TriMesh& mesh) {
  EdgeStats s;
  std::vector<std::pair<int, int>> edges;
  edges.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles)
    for (int q = 0; q < 3; ++q) edges.emplace_back(std::minmax(t[q], t[(q + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  if (edges.empty()) return s;
  s.min_m = 1e300;
  double sum = 0;
  for (auto [a, b] : edges) {
    const double l = (mesh.vertices_m[a] - mesh.vertices_m[b]).norm();
    sum += l;
    s.min_m = std::min(s.min_m, l);
    s.max_m = std::max(s.max_m, l);
  }
  s.count = static_cast<int>(edges.size());
  s.mean_m = sum / s.count;
  return s;
}

void check_mesh(const TriMesh& mesh, const std::string& source, double tol) {
  const int nv = static_cast<int>(mesh.vertices_m.size());
  if (mesh.triangles.empty()) throw InputError(source, 0, "triangles", "mesh has no triangles");
  for (int i = 0; i < nv; ++i)
    if (!mesh.vertices_m[i].allFinite())
      throw InputError(source, 0, "vertices", fmt::format("node {} has a non-finite coordinate", i + 1));
  std::vector<bool> used(nv, false);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& T = mesh.triangles[t];
    for (int q = 0; q < 3; ++q) {
      if (T[q] < 0 || T[q] >= nv)
        throw InputError(source, 0, "triangles",
                         fmt::format("triangle {} refers to node {} but there are {} nodes", t + 1, T[q] + 1, nv));
      used[T[q]] = true;
    }
    if (T[0] == T[1] || T[1] == T[2] || T[0] == T[2])
      throw InputError(source, 0, "triangles", fmt::format("triangle {} repeats a node", t + 1));
  }
  // Duplicate nodes: sort along x, compare within the tolerance window.
  std::vector<int> order(nv);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return mesh.vertices_m[a].x() < mesh.vertices_m[b].x(); });
  for (int i = 0; i < nv; ++i)
    for (int j = i + 1; j < nv && mesh.vertices_m[order[j]].x() - mesh.vertices_m[order[i]].x() <= tol; ++j)
      if ((mesh.vertices_m[order[i]] - mesh.vertices_m[order[j]]).norm() <= tol) {
        const int a = std::min(order[i], order[j]), b = std::max(order[i], order[j]);
        throw InputError(source, 0, "vertices",
                         fmt::format("duplicate nodes {} and {} (closer than {} m); merge them", a + 1, b + 1, tol));
      }
  // Watertight: every edge in exactly two triangles.
  std::map<std::pair<int, int>, int> count;
  for (const auto& T : mesh.triangles)
    for (int q = 0; q < 3; ++q) ++count[std::minmax(T[q], T[(q + 1) % 3])];
  int open = 0, over = 0;
  std::pair<int, int> first_open{-1, -1}, first_over{-1, -1};
  for (const auto& [e, c] : count) {
    if (c == 1 && open++ == 0) first_open = e;
    if (c > 2 && over++ == 0) first_over = e;
  }
  if (open)
    throw InputError(source, 0, "triangles",
                     fmt::format("mesh is not watertight: {} boundary edge(s), e.g. nodes {}-{} (a hole)", open,
                                 first_open.first + 1, first_open.second + 1));
  if (over)
    throw InputError(source, 0, "triangles",
                     fmt::format("mesh is not a 2-manifold: {} edge(s) shared by more than two triangles, e.g. nodes "
                                 "{}-{}",
                                 over, first_over.first + 1, first_over.second + 1));
  for (int i = 0; i < nv; ++i)
    if (!used[i]) throw InputError(source, 0, "vertices", fmt::format("node {} belongs to no triangle", i + 1));
}

bool fit_sphere(const std::vector<Vec3>& pts, Vec3& c, double& r, double rel_tol) {
  if (pts.size() < 4) return false;
  // |p|^2 = 2 c.p + (r^2 - |c|^2): linear in (c, d).
  Eigen::MatrixXd A(pts.size(), 4);
  Eigen::VectorXd b(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    A.row(i) << 2 * pts[i].x(), 2 * pts[i].y(), 2 * pts[i].z(), 1.0;
    b(i) = pts[i].squaredNorm();
  }
  Eigen::Vector4d s = A.colPivHouseholderQr().solve(b);
  c = s.head<3>();
  const double r2 = s(3) + c.squaredNorm();
  if (!(r2 > 0)) return false;
  r = std::sqrt(r2);
  for (const auto& p : pts)
    if (std::abs((p - c).norm() - r) > rel_tol * r) return false;
  return true;
}

Iso3 probe_pose(const Vec3& p, const Vec3& inward) {
  const Vec3 z = inward.normalized();
  // x along the azimuthal direction about the base z axis when defined.
  Vec3 x = Vec3::UnitZ().cross(z);
  if (x.norm() < 1e-9) x = any_orthogonal(z);
  return look_frame(p, z, x.normalized());
}

std::vector<MeasurementPoint> measurement_points(const TriMesh& mesh, ElementKind kind) {
  Vec3 c;
  double r = 0;
  const bool sphere = fit_sphere(mesh.vertices_m, c, r);
  if (!sphere) {
    c = Vec3::Zero();
    for (const auto& v : mesh.vertices_m) c += v;
    c /= std::max<size_t>(1, mesh.vertices_m.size());
  }
  std::vector<MeasurementPoint> pts;
  auto tri_normal = [&](const std::array<int, 3>& t) {  // area-weighted (length = 2 * area)
    const Vec3 &a = mesh.vertices_m[t[0]], &b = mesh.vertices_m[t[1]], &d = mesh.vertices_m[t[2]];
    return Vec3((b - a).cross(d - a));
  };
  if (kind == ElementKind::P0) {
    // Any other closed mesh: the BEM's curved (PN) elements define the
    // surface between the vertices, so measure at their centroids, where the
    // BEM collocates (a flat centroid lies off that surface by O(h^2)).
    std::unique_ptr<BemProblem> curved;
    if (!sphere) {
      try {
        BemProblemOptions bo;
        bo.elements = ElementKind::P0;
        bo.geometry = BemGeometry::Curved;
        curved = std::make_unique<BemProblem>(bem_problem(mesh, bo, "measurement mesh"));
      } catch (const InputError&) {
        curved.reset();  // not a closed, valid mesh: flat centroids
      }
    }
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const auto& T = mesh.triangles[t];
      Vec3 p = (mesh.vertices_m[T[0]] + mesh.vertices_m[T[1]] + mesh.vertices_m[T[2]]) / 3.0;
      Vec3 n = tri_normal(T).normalized();
      if (sphere) {
        n = (p - c).normalized();
        p = c + r * n;
      } else if (curved) {
        p = curved->collocation_m[t];
        n = curved->collocation_normal[t];
      }
      pts.push_back({p, -n, Iso3::Identity(), static_cast<int>(t)});
    }
  } else {
    std::vector<Vec3> vn(mesh.vertices_m.size(), Vec3::Zero());
    for (const auto& T : mesh.triangles)
      for (int q = 0; q < 3; ++q) vn[T[q]] += tri_normal(T);
    for (size_t i = 0; i < mesh.vertices_m.size(); ++i) {
      Vec3 n = sphere ? Vec3((mesh.vertices_m[i] - c).normalized()) : Vec3(vn[i].normalized());
      pts.push_back({mesh.vertices_m[i], -n, Iso3::Identity(), static_cast<int>(i)});
    }
  }
  // Visiting order: polar bands, serpentine azimuth.
  const double area = [&] {
    double a = 0;
    for (const auto& T : mesh.triangles) a += 0.5 * tri_normal(T).norm();
    return a;
  }();
  const double spacing = std::sqrt(area / std::max<size_t>(1, pts.size()));
  double rmean = 0;
  for (const auto& p : pts) rmean += (p.position_m - c).norm();
  rmean /= std::max<size_t>(1, pts.size());
  const int bands = std::max(1, static_cast<int>(std::lround(M_PI * rmean / std::max(spacing, 1e-12))));
  struct Key {
    int band;
    double az;
    int idx;
  };
  std::vector<Key> keys;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3 d = pts[i].position_m - c;
    const double theta = std::atan2(std::hypot(d.x(), d.y()), d.z());
    int band = std::min(bands - 1, static_cast<int>(theta / M_PI * bands));
    double az = std::atan2(d.y(), d.x());
    if (band % 2) az = -az;
    keys.push_back({band, az, static_cast<int>(i)});
  }
  std::sort(keys.begin(), keys.end(),
            [](const Key& a, const Key& b) { return std::tie(a.band, a.az, a.idx) < std::tie(b.band, b.az, b.idx); });
  std::vector<MeasurementPoint> ordered;
  ordered.reserve(pts.size());
  for (const auto& k : keys) {
    auto p = pts[k.idx];
    p.T_base_probe = probe_pose(p.position_m, p.inward_normal);
    ordered.push_back(p);
  }
  return ordered;
}

bool inside_closed_mesh(const TriMesh& mesh, const Vec3& x) {
  double omega = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices_m[t[0]] - x, b = mesh.vertices_m[t[1]] - x, c = mesh.vertices_m[t[2]] - x;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    omega += 2 * std::atan2(num, den);
  }
  return omega > 2 * M_PI;
}

}  // namespace metrobot::acoustics
