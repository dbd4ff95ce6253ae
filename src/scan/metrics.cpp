#include "metrobot/scan/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <thread>

#include <fmt/format.h>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>
#include <Eigen/Cholesky>

#include "metrobot/core/error.hpp"
#include "metrobot/core/parallel.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/scan/objects.hpp"

namespace metrobot::scan {

namespace {

// Runs f(i) for i in [0, n) on two threads (one below 2000 items).
template <typename F>
void parallel_for(size_t n, F&& f) {
  metrobot::parallel_for(int(n), n < 2000 ? 1 : 2, [&](int i, int) { f(size_t(i)); });
}

double percentile_sorted(const std::vector<double>& s, double q) {
  if (s.empty()) return 0;
  const double pos = q * (s.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(i + 1, s.size() - 1);
  return s[i] + (pos - i) * (s[j] - s[i]);
}

class NearestPoints {
 public:
  explicit NearestPoints(const std::vector<Vec3>& pts) {
    cloud_.points_.reserve(pts.size());
    for (const auto& p : pts) cloud_.points_.emplace_back(p.x(), p.y(), p.z());
    tree_.SetGeometry(cloud_);
  }
  double distance(const Vec3& q) const {
    std::vector<int> idx(1);
    std::vector<double> d2(1);
    const Eigen::Vector3d qq(q.x(), q.y(), q.z());
    if (tree_.SearchKNN(qq, 1, idx, d2) < 1) return std::numeric_limits<double>::infinity();
    return std::sqrt(d2[0]);
  }

 private:
  open3d::geometry::PointCloud cloud_;
  open3d::geometry::KDTreeFlann tree_;
};

}  // namespace

void MetricsOptions::validate() const {
  if (thresholds_m.empty()) throw InputError("", 0, "thresholds_m", "at least one F-score threshold is needed");
  for (double t : thresholds_m)
    if (!(t > 0 && std::isfinite(t)))
      throw InputError("", 0, "thresholds_m", "thresholds must be positive", fmt::format("{}", t));
  if (reference_samples < 100 || reference_samples > 50000000)
    throw InputError("", 0, "reference_samples", "must be 100..5e7", std::to_string(reference_samples));
  if (!(align_max_distance_m > 0)) throw InputError("", 0, "align_max_distance_m", "must be positive");
  if (align_iterations < 1) throw InputError("", 0, "align_iterations", "must be >= 1");
  if (align_max_points < 100) throw InputError("", 0, "align_max_points", "must be >= 100");
  if (!(max_incidence_rad > 0 && max_incidence_rad <= M_PI / 2))
    throw InputError("", 0, "max_incidence_rad", "must be in (0, pi/2]", fmt::format("{}", max_incidence_rad));
  if (!(visibility_tolerance_m > 0)) throw InputError("", 0, "visibility_tolerance_m", "must be positive");
}

DistanceStats distance_stats(std::vector<double> d) {
  DistanceStats s;
  s.count = d.size();
  if (d.empty()) return s;
  std::sort(d.begin(), d.end());
  double sum = 0, sum2 = 0;
  for (double x : d) {
    sum += x;
    sum2 += x * x;
  }
  s.mean_m = sum / d.size();
  s.rms_m = std::sqrt(sum2 / d.size());
  s.median_m = percentile_sorted(d, 0.5);
  s.p95_m = percentile_sorted(d, 0.95);
  s.max_m = d.back();
  return s;
}

QualityMetrics quality_from_distances(const std::vector<double>& acc, const std::vector<double>& comp,
                                      const std::vector<double>& thresholds) {
  QualityMetrics q;
  q.accuracy = distance_stats(acc);
  q.completeness = distance_stats(comp);
  q.chamfer_m = 0.5 * (q.accuracy.mean_m + q.completeness.mean_m);
  q.hausdorff95_m = std::max(q.accuracy.p95_m, q.completeness.p95_m);
  for (double t : thresholds) {
    FScore f;
    f.threshold_m = t;
    const size_t np = std::count_if(acc.begin(), acc.end(), [t](double x) { return x < t; });
    const size_t nr = std::count_if(comp.begin(), comp.end(), [t](double x) { return x < t; });
    f.precision = acc.empty() ? 0.0 : double(np) / acc.size();
    f.recall = comp.empty() ? 0.0 : double(nr) / comp.size();
    f.fscore = (f.precision + f.recall) > 0 ? 2 * f.precision * f.recall / (f.precision + f.recall) : 0.0;
    q.fscores.push_back(f);
  }
  return q;
}

SurfaceSamples sample_surface(const TriMesh& m, int n, Rng& rng) {
  SurfaceSamples s;
  std::vector<double> cum(m.triangles.size());
  double total = 0;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tr = m.triangles[t];
    total += 0.5 * (m.vertices_m[tr[1]] - m.vertices_m[tr[0]]).cross(m.vertices_m[tr[2]] - m.vertices_m[tr[0]]).norm();
    cum[t] = total;
  }
  MB_DEMAND(total > 0, "sample_surface needs a mesh with positive area");
  std::uniform_real_distribution<double> U(0.0, 1.0);
  s.points_m.reserve(n);
  s.normals.reserve(n);
  s.triangle.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double r = U(rng) * total;
    const int t =
        static_cast<int>(std::min<size_t>(std::upper_bound(cum.begin(), cum.end(), r) - cum.begin(), cum.size() - 1));
    const auto& tr = m.triangles[t];
    double a = U(rng), b = U(rng);
    if (a + b > 1) {
      a = 1 - a;
      b = 1 - b;
    }
    const Vec3 &p0 = m.vertices_m[tr[0]], &p1 = m.vertices_m[tr[1]], &p2 = m.vertices_m[tr[2]];
    s.points_m.push_back(p0 + a * (p1 - p0) + b * (p2 - p0));
    const Vec3 nn = (p1 - p0).cross(p2 - p0);
    s.normals.push_back(nn.norm() > 0 ? Vec3(nn.normalized()) : Vec3::UnitZ());
    s.triangle.push_back(t);
  }
  return s;
}

std::vector<bool> observability_mask(const SurfaceSamples& s, const MeshBvh& scene, const ViewSet& views,
                                     const MetricsOptions& opt) {
  const auto& K = views.intrinsics;
  const double cos_max = std::cos(opt.max_incidence_rad);
  std::vector<char> vis(s.points_m.size(), 0);
  std::vector<Iso3> T_cam_base;
  for (const auto& T : views.T_base_camera) T_cam_base.push_back(T.inverse());
  parallel_for(s.points_m.size(), [&](size_t i) {
    const Vec3& p = s.points_m[i];
    for (size_t v = 0; v < T_cam_base.size() && !vis[i]; ++v) {
      const Vec3 pc = T_cam_base[v] * p;
      if (pc.z() < K.min_range_m || pc.z() > K.max_range_m) continue;
      const double u = K.fx * pc.x() / pc.z() + K.cx, w = K.fy * pc.y() / pc.z() + K.cy;
      if (u < -0.5 || u > K.width - 0.5 || w < -0.5 || w > K.height - 0.5) continue;
      const Vec3 c = views.T_base_camera[v].translation();
      const Vec3 d = p - c;
      const double len = d.norm();
      if (!(len > opt.visibility_tolerance_m)) continue;
      if (-s.normals[i].dot(d) / len < cos_max) continue;  // back-facing or too grazing
      if (scene.occluded(c, d, 0.0, 1.0 - opt.visibility_tolerance_m / len)) continue;
      vis[i] = 1;
    }
  });
  return std::vector<bool>(vis.begin(), vis.end());
}

Iso3 align_to_mesh(const std::vector<Vec3>& pts, const MeshBvh& ref, double max_d, int iterations, double* rmse,
                   int* done) {
  Iso3 T = Iso3::Identity();
  const size_t n = pts.size();
  std::vector<Vec3> q(n), nrm(n);
  std::vector<char> ok(n);
  int it = 0;
  double last_rmse = 0;
  for (; it < iterations; ++it) {
    parallel_for(n, [&](size_t i) {
      const Vec3 p = T * pts[i];
      const ClosestPoint c = ref.closest_point(p, max_d);
      ok[i] = c.triangle >= 0;
      if (ok[i]) {
        q[i] = c.point;
        nrm[i] = ref.triangle_normal(c.triangle);
      }
    });
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    double sse = 0;
    size_t m = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!ok[i]) continue;
      const Vec3 p = T * pts[i];
      const double r = (p - q[i]).dot(nrm[i]);
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = p.cross(nrm[i]);
      J.tail<3>() = nrm[i];
      H += J * J.transpose();
      g += J * r;
      sse += r * r;
      ++m;
    }
    if (m < 6) break;
    last_rmse = std::sqrt(sse / m);
    // Small Levenberg damping: rotations about a symmetry axis are unobservable.
    const double lambda = 1e-9 * H.trace() / 6 + 1e-18;
    H.diagonal().array() += lambda;
    const Eigen::Matrix<double, 6, 1> x = -H.ldlt().solve(g);
    if (!x.allFinite()) break;
    Iso3 D = Iso3::Identity();
    const Vec3 w = x.head<3>();
    if (w.norm() > 0) D.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    D.translation() = x.tail<3>();
    T = D * T;
    if (x.head<3>().norm() < 1e-9 && x.tail<3>().norm() < 1e-10) {
      ++it;
      break;
    }
  }
  if (rmse) *rmse = last_rmse;
  if (done) *done = it;
  return T;
}

EvaluationResult evaluate_reconstruction(const std::vector<Vec3>& pts, const TriMesh& ref, const MetricsOptions& opt,
                                         const ViewSet* views) {
  opt.validate();
  if (pts.empty()) throw InputError("", 0, "reconstruction", "the reconstruction has no points");
  for (size_t i = 0; i < pts.size(); ++i)
    if (!pts[i].allFinite())
      throw InputError("", 0, "reconstruction", fmt::format("point {} is not finite", i),
                       fmt::format("{} {} {}", pts[i].x(), pts[i].y(), pts[i].z()));
  check_mesh(ref, "reference", "reference");
  EvaluationResult res;
  res.reconstruction_points = pts.size();
  // Steps: mask, absolute metrics, alignment, aligned metrics (a line every 2 s at most).
  Progress progress("evaluation against the reference", opt.align ? 4 : 2, true, 2.0);
  const MeshBvh bvh(ref);
  Rng rng(opt.seed);
  SurfaceSamples samples = sample_surface(ref, opt.reference_samples, rng);
  res.reference_samples = samples.points_m.size();
  for (size_t t = 0; t < ref.triangles.size(); ++t) res.reference_area_m2 += bvh.triangle_area(static_cast<int>(t));
  std::vector<Vec3> used;  // observable samples
  if (views && !views->T_base_camera.empty()) {
    res.masked = true;
    const auto mask = observability_mask(samples, bvh, *views, opt);
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) used.push_back(samples.points_m[i]);
  } else {
    used = samples.points_m;
  }
  progress.update(1);
  res.observed_samples = used.size();
  res.observed_area_m2 = res.reference_area_m2 * double(used.size()) / std::max<size_t>(1, samples.points_m.size());
  if (used.empty())
    throw InputError("", 0, "views", "no part of the reference surface is observable from the views given");

  const NearestPoints nearest(pts);
  auto metrics_for = [&](const Iso3& T) {
    std::vector<double> acc(pts.size()), comp(used.size());
    parallel_for(pts.size(), [&](size_t i) { acc[i] = bvh.closest_point(T * pts[i]).distance_m; });
    const Iso3 Ti = T.inverse();
    parallel_for(used.size(), [&](size_t i) { comp[i] = nearest.distance(Ti * used[i]); });
    return quality_from_distances(acc, comp, opt.thresholds_m);
  };
  res.absolute = metrics_for(Iso3::Identity());
  progress.update(2);
  if (opt.align) {
    std::vector<Vec3> subset;
    const size_t stride = (pts.size() + opt.align_max_points - 1) / opt.align_max_points;
    for (size_t i = 0; i < pts.size(); i += std::max<size_t>(1, stride)) subset.push_back(pts[i]);
    res.T_reference_reconstruction = align_to_mesh(subset, bvh, opt.align_max_distance_m, opt.align_iterations,
                                                   &res.alignment_rmse_m, &res.alignment_iterations);
    progress.update(3);
    res.aligned = metrics_for(res.T_reference_reconstruction);
    res.has_aligned = true;
  }
  progress.finish();
  return res;
}

std::string EvaluationResult::brief_report() const {
  std::string s =
      fmt::format("reconstruction {} points; reference {} samples, {} observable{} ({:.1f} of {:.1f} cm^2)\n",
                  reconstruction_points, reference_samples, observed_samples,
                  masked ? " (mask from the views)" : " (no mask)", observed_area_m2 * 1e4, reference_area_m2 * 1e4);
  s += fmt::format("{:<24} {:>12} {:>12}\n", "metric (mm)", "absolute", has_aligned ? "aligned" : "");
  auto row = [&](const std::string& name, double a, double b) {
    s += has_aligned ? fmt::format("{:<24} {:>12.4f} {:>12.4f}\n", name, a, b)
                     : fmt::format("{:<24} {:>12.4f}\n", name, a);
  };
  const QualityMetrics& A = absolute;
  const QualityMetrics& B = has_aligned ? aligned : absolute;
  row("accuracy mean", 1e3 * A.accuracy.mean_m, 1e3 * B.accuracy.mean_m);
  row("accuracy median", 1e3 * A.accuracy.median_m, 1e3 * B.accuracy.median_m);
  row("accuracy 95%", 1e3 * A.accuracy.p95_m, 1e3 * B.accuracy.p95_m);
  row("completeness mean", 1e3 * A.completeness.mean_m, 1e3 * B.completeness.mean_m);
  row("completeness median", 1e3 * A.completeness.median_m, 1e3 * B.completeness.median_m);
  row("completeness 95%", 1e3 * A.completeness.p95_m, 1e3 * B.completeness.p95_m);
  row("Chamfer", 1e3 * A.chamfer_m, 1e3 * B.chamfer_m);
  row("Hausdorff 95%", 1e3 * A.hausdorff95_m, 1e3 * B.hausdorff95_m);
  for (size_t k = 0; k < A.fscores.size(); ++k) {
    const double t = A.fscores[k].threshold_m * 1e3;
    s += has_aligned ? fmt::format("{:<24} {:>12.4f} {:>12.4f}\n", fmt::format("F-score @ {:g} mm", t),
                                   A.fscores[k].fscore, B.fscores[k].fscore)
                     : fmt::format("{:<24} {:>12.4f}\n", fmt::format("F-score @ {:g} mm", t), A.fscores[k].fscore);
    row("  precision", A.fscores[k].precision, B.fscores[k].precision);
    row("  recall", A.fscores[k].recall, B.fscores[k].recall);
  }
  if (has_aligned) {
    const Vec3 t = T_reference_reconstruction.translation();
    const double ang = Eigen::AngleAxisd(T_reference_reconstruction.linear()).angle();
    s += fmt::format(
        "alignment: translation ({:.4f}, {:.4f}, {:.4f}) mm, |t| {:.4f} mm, rotation {:.4f} mrad, "
        "{} iterations, point-to-plane RMS {:.4f} mm\n",
        1e3 * t.x(), 1e3 * t.y(), 1e3 * t.z(), 1e3 * t.norm(), 1e3 * ang, alignment_iterations, 1e3 * alignment_rmse_m);
  }
  return s;
}

}  // namespace metrobot::scan
