// Conformal offset meshes by shrink-wrapping a geodesic sphere onto the
// distance level set (see offset_mesh.hpp).
#include "metrobot/acoustics/offset_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/triangle_bvh.hpp"

namespace metrobot::acoustics {

void OffsetMeshOptions::validate() const {
  if (!(std::isfinite(distance_m) && distance_m > 0))
    throw InputError("", 0, "distance_m", "offset distance must be positive (m)", fmt::format("{}", distance_m));
  if (!(std::isfinite(target_edge_m) && target_edge_m > 0))
    throw InputError("", 0, "target_edge_m", "target edge length must be positive (m)",
                     fmt::format("{}", target_edge_m));
  if (smoothing_iterations < 0 || smoothing_iterations > 1000)
    throw InputError("", 0, "smoothing_iterations", "smoothing iterations must be in [0, 1000]",
                     fmt::format("{}", smoothing_iterations));
  if (!(std::isfinite(tolerance_m) && tolerance_m > 0))
    throw InputError("", 0, "tolerance_m", "tolerance must be positive (m)", fmt::format("{}", tolerance_m));
}

namespace {

double min_triangle_angle_deg(const TriMesh& m) {
  double amin = 180;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Vec3 u = m.vertices_m[t[(k + 1) % 3]] - m.vertices_m[t[k]];
      const Vec3 v = m.vertices_m[t[(k + 2) % 3]] - m.vertices_m[t[k]];
      const double c = u.dot(v) / std::max(1e-300, u.norm() * v.norm());
      amin = std::min(amin, std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI);
    }
  return amin;
}

}  // namespace

double distance_to_mesh(const TriMesh& mesh, const Vec3& x, Vec3* closest) {
  // One query: a linear pass is cheaper than building a TriangleBvh for it.
  double best2 = std::numeric_limits<double>::infinity();
  Vec3 best_q = Vec3::Zero();
  for (const auto& t : mesh.triangles) {
    const Vec3 q = closest_point_on_triangle(x, mesh.vertices_m[t[0]], mesh.vertices_m[t[1]], mesh.vertices_m[t[2]]);
    const double d2 = (q - x).squaredNorm();
    if (d2 < best2) {
      best2 = d2;
      best_q = q;
    }
  }
  if (closest) *closest = best_q;
  return std::sqrt(best2);
}

OffsetMeshResult offset_mesh(const TriMesh& object, const OffsetMeshOptions& o, const std::string& source) {
  o.validate();
  if (object.triangles.empty() || object.vertices_m.empty())
    throw InputError(source, 0, "triangles", "the object mesh has no triangles");
  for (const auto& t : object.triangles)
    for (int k : t)
      if (k < 0 || k >= static_cast<int>(object.vertices_m.size()))
        throw InputError(source, 0, "triangles", "vertex index out of range", fmt::format("{}", k));
  Eigen::AlignedBox3d box;
  for (const auto& v : object.vertices_m) {
    if (!v.allFinite()) throw InputError(source, 0, "vertices", "non-finite vertex coordinate");
    box.extend(v);
  }
  const double extent = (box.max() - box.min()).norm();
  if (!(extent > 0)) throw InputError(source, 0, "vertices", "the object mesh is a single point");

  const TriangleBvh bvh(object.vertices_m, object.triangles);
  // Distance from x to the object surface; its closest point in *q when q is given.
  auto closest = [&bvh](const Vec3& x, Vec3* q) {
    const TriangleBvh::ClosestPoint cp = bvh.closest_point(x);
    if (q) *q = cp.point;
    return cp.distance_m;
  };
  const double d = o.distance_m;
  OffsetMeshResult r;
  r.center_m = box.center();
  const Vec3 c = r.center_m;
  double rmax = 0;
  for (const auto& v : object.vertices_m) rmax = std::max(rmax, (v - c).norm());
  const double r_out = rmax + d * 1.5 + o.target_edge_m;  // surely outside the level set

  GeodesicSphereOptions so;
  so.center_m = c;
  so.diameter_m = 2 * (rmax + d);
  so.target_edge_m = o.target_edge_m;
  so.validate();

  // Outermost crossing of dist = d along the ray c + s u, s from r_out inwards.
  const double step = std::min(o.target_edge_m, d) / 4.0;
  auto project_radial = [&](const Vec3& u, Vec3& out) {
    double s = r_out;
    double dist = closest(c + s * u, nullptr);
    while (s > 0) {
      // Sphere tracing (dist is 1-Lipschitz, so a step of dist - d cannot
      // jump over the level set), at least `step` so grazing rays progress;
      // a crossing inside a minimum step is then found by bisection.
      const double s_next = s - std::max(dist - d, step);
      dist = closest(c + s_next * u, nullptr);
      if (dist <= d) {
        double lo = s_next, hi = s;  // dist(lo) <= d < dist(hi)
        for (int it = 0; it < 60 && hi - lo > 1e-12; ++it) {
          const double mid = 0.5 * (lo + hi);
          (closest(c + mid * u, nullptr) <= d ? lo : hi) = mid;
        }
        out = c + hi * u;
        return true;
      }
      s = s_next;
    }
    return false;  // the ray never comes within d of the object (cannot happen from the centre of its box...)
  };
  auto radial_all = [&](TriMesh& mesh) {
    for (auto& v : mesh.vertices_m) {
      const Vec3 u = (v - c).normalized();
      if (!project_radial(u, v))
        throw InputError(source, 0, "distance_m",
                         "a ray from the object's centre never comes within the offset distance of the object "
                         "(the object does not enclose its bounding-box centre); use a larger distance");
    }
  };
  // A coarse wrap estimates the offset surface's area; the fine sphere is
  // then the one of equal area, so its edges keep about the target length
  // once projected (radial projection does not depend on the radius).
  {
    GeodesicSphereOptions coarse = so;
    coarse.target_edge_m = so.diameter_m / 6.0;
    TriMesh cm = geodesic_sphere(coarse);
    radial_all(cm);
    double area = 0;
    for (const auto& t : cm.triangles)
      area += 0.5 * (cm.vertices_m[t[1]] - cm.vertices_m[t[0]]).cross(cm.vertices_m[t[2]] - cm.vertices_m[t[0]]).norm();
    so.diameter_m = std::sqrt(area / M_PI);
    so.validate();
  }
  TriMesh m = geodesic_sphere(so);
  radial_all(m);

  // Neighbours for the tangential relaxation.
  std::vector<std::vector<int>> nb(m.vertices_m.size());
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      nb[t[k]].push_back(t[(k + 1) % 3]);
      nb[t[k]].push_back(t[(k + 2) % 3]);
    }
  for (auto& n : nb) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  // Level-set projection along the distance gradient (Newton on dist - d).
  auto project_level = [&](Vec3& v) {
    for (int it = 0; it < 30; ++it) {
      Vec3 q;
      const double dist = closest(v, &q);
      const double e = dist - d;
      if (std::abs(e) < 0.1 * o.tolerance_m || dist < 1e-12) break;
      v -= e * (v - q) / dist;
    }
  };
  for (int iter = 0; iter < o.smoothing_iterations; ++iter) {
    std::vector<Vec3> next = m.vertices_m;
    for (size_t i = 0; i < m.vertices_m.size(); ++i) {
      Vec3 avg = Vec3::Zero();
      for (int j : nb[i]) avg += m.vertices_m[j];
      avg /= static_cast<double>(nb[i].size());
      Vec3 q;
      const double dist = closest(m.vertices_m[i], &q);
      const Vec3 n = dist > 1e-12 ? Vec3((m.vertices_m[i] - q) / dist) : Vec3((m.vertices_m[i] - c).normalized());
      Vec3 delta = avg - m.vertices_m[i];
      delta -= delta.dot(n) * n;  // tangential only
      next[i] = m.vertices_m[i] + 0.5 * delta;
    }
    for (auto& v : next) project_level(v);
    m.vertices_m = std::move(next);
  }

  // Checks: on the level set, outward-facing triangles (star-shaped), valid mesh.
  for (const auto& v : m.vertices_m)
    r.max_level_error_m = std::max(r.max_level_error_m, std::abs(closest(v, nullptr) - d));
  if (r.max_level_error_m > o.tolerance_m)
    throw InputError(
        source, 0, "distance_m",
        fmt::format("the offset surface could not be meshed within {} m of the level set (worst {:.3g} m); "
                    "try a finer `target_edge_m` or a larger `distance_m`",
                    o.tolerance_m, r.max_level_error_m));
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& T = m.triangles[t];
    const Vec3 &a = m.vertices_m[T[0]], &b = m.vertices_m[T[1]], &e = m.vertices_m[T[2]];
    const Vec3 n = (b - a).cross(e - a);
    if (n.dot((a + b + e) / 3.0 - c) <= 0)
      throw InputError(source, 0, "distance_m",
                       fmt::format("the offset surface at {} m is not star-shaped about the object's centre "
                                   "(triangle {} folds over); use a larger `distance_m`",
                                   d, t));
  }
  check_mesh(m, source + " (offset)");
  r.edges = edge_statistics(m);
  r.min_angle_deg = min_triangle_angle_deg(m);
  r.mesh = std::move(m);
  return r;
}

}  // namespace metrobot::acoustics
