#include "metrobot/scan/camera.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/parallel.hpp"

namespace metrobot::scan {

DepthIntrinsics intrinsics_from_hfov(int width, int height, double hfov_rad, double min_range_m, double max_range_m) {
  DepthIntrinsics K;
  K.width = width;
  K.height = height;
  K.fx = K.fy = 0.5 * width / std::tan(0.5 * hfov_rad);
  K.cx = 0.5 * (width - 1);
  K.cy = 0.5 * (height - 1);
  K.min_range_m = min_range_m;
  K.max_range_m = max_range_m;
  return K;
}

DepthCameraModel DepthCameraModel::d435() {
  DepthCameraModel m;
  m.name = "d435";
  m.intrinsics = intrinsics_from_hfov(848, 480, 87.0 * M_PI / 180.0, 0.11, 3.0);
  m.baseline_m = 0.050;
  m.subpixel_px = 0.08;
  return m;
}

DepthCameraModel DepthCameraModel::d405() {
  DepthCameraModel m;
  m.name = "d405";
  m.intrinsics = intrinsics_from_hfov(1280, 720, 87.0 * M_PI / 180.0, 0.07, 0.50);
  m.baseline_m = 0.018;
  m.subpixel_px = 0.08;
  m.edge_jump_m = 0.003;
  return m;
}

DepthCameraModel DepthCameraModel::preset(const std::string& name, const std::string& field) {
  if (name == "d435") return d435();
  if (name == "d405") return d405();
  throw InputError("", 0, field, "unknown depth camera (expected d435 or d405)", name);
}

double DepthCameraModel::sigma_z(double z) const { return z * z * subpixel_px / (intrinsics.fx * baseline_m); }

void DepthCameraModel::validate() const {
  const auto& K = intrinsics;
  auto bad = [](const char* f, const std::string& m, double v) { throw InputError("", 0, f, m, fmt::format("{}", v)); };
  if (K.width < 1 || K.width > 20000) bad("intrinsics.width", "must be 1..20000 px", K.width);
  if (K.height < 1 || K.height > 20000) bad("intrinsics.height", "must be 1..20000 px", K.height);
  if (!(K.fx > 0 && std::isfinite(K.fx))) bad("intrinsics.fx", "must be positive", K.fx);
  if (!(K.fy > 0 && std::isfinite(K.fy))) bad("intrinsics.fy", "must be positive", K.fy);
  if (!std::isfinite(K.cx)) bad("intrinsics.cx", "must be finite", K.cx);
  if (!std::isfinite(K.cy)) bad("intrinsics.cy", "must be finite", K.cy);
  if (!(K.min_range_m >= 0)) bad("intrinsics.min_range_m", "must be >= 0", K.min_range_m);
  if (!(K.max_range_m > K.min_range_m && std::isfinite(K.max_range_m)))
    bad("intrinsics.max_range_m", "must be finite and above min_range_m", K.max_range_m);
  if (!(baseline_m > 0)) bad("baseline_m", "must be positive", baseline_m);
  if (!(subpixel_px >= 0)) bad("subpixel_px", "must be >= 0", subpixel_px);
  if (!(grazing_start_rad >= 0 && grazing_start_rad < M_PI / 2))
    bad("grazing_start_rad", "must be in [0, pi/2)", grazing_start_rad);
  if (!(grazing_exponent > 0)) bad("grazing_exponent", "must be positive", grazing_exponent);
  if (!(edge_jump_m > 0)) bad("edge_jump_m", "must be positive", edge_jump_m);
  if (!(flying_pixel_probability >= 0 && flying_pixel_probability <= 1))
    bad("flying_pixel_probability", "must be in [0, 1]", flying_pixel_probability);
  if (!(random_dropout >= 0 && random_dropout <= 1)) bad("random_dropout", "must be in [0, 1]", random_dropout);
}

Vec3 pixel_ray(const DepthIntrinsics& K, double u, double v) {
  return Vec3((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0).normalized();
}

Cloud back_project(const DepthFrame& f) {
  const auto& K = f.intrinsics;
  MB_DEMAND(f.depth_m.size() == static_cast<size_t>(K.width) * K.height, "depth image size does not match intrinsics");
  Cloud c;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const double z = f.depth_m[static_cast<size_t>(v) * K.width + u];
      if (z > 0 && std::isfinite(z)) c.points_m.emplace_back((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
    }
  return c;
}

DepthFrame render(const DepthCameraModel& model, const MeshBvh& scene, const Iso3& T_base_camera, Rng& rng,
                  int threads) {
  model.validate();
  const DepthIntrinsics& K = model.intrinsics;
  const int W = K.width, H = K.height;
  const size_t N = static_cast<size_t>(W) * H;
  std::vector<double> z(N, 0.0), cos_inc(N, 0.0);
  const Mat3 R = T_base_camera.linear();
  const Vec3 o = T_base_camera.translation();
  auto rows = [&](int r0, int r1) {
    for (int v = r0; v < r1; ++v)
      for (int u = 0; u < W; ++u) {
        const Vec3 dc((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);  // z component 1: t = depth
        const Vec3 db = R * dc;
        const RayHit h = scene.intersect(o, db, 0.0, K.max_range_m * (1 + 1e-9));
        if (!h.hit) continue;
        const size_t i = static_cast<size_t>(v) * W + u;
        z[i] = h.t;
        cos_inc[i] = std::abs(scene.triangle_normal(h.triangle).dot(db)) / db.norm();
      }
  };
  parallel_for(H, std::max(1, threads), [&](int v, int) { rows(v, v + 1); });
  for (size_t i = 0; i < N; ++i)
    if (z[i] < K.min_range_m || z[i] > K.max_range_m) z[i] = 0;

  DepthFrame f;
  f.intrinsics = K;
  f.depth_m.assign(N, 0.0f);
  if (!model.noise) {
    for (size_t i = 0; i < N; ++i) f.depth_m[i] = static_cast<float>(z[i]);
    return f;
  }
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> G(0.0, 1.0);
  const double span = M_PI / 2 - model.grazing_start_rad;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = static_cast<size_t>(v) * W + u;
      double zi = z[i];
      if (!(zi > 0)) continue;
      // 3. grazing incidence
      const double theta = std::acos(std::clamp(cos_inc[i], 0.0, 1.0));
      if (theta > model.grazing_start_rad) {
        const double p = std::pow(std::min(1.0, (theta - model.grazing_start_rad) / span), model.grazing_exponent);
        if (U(rng) < p) continue;
      }
      // 4. flying pixels at depth discontinuities (against the clean neighbours)
      double zn = 0;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
        const double zk = z[static_cast<size_t>(vv) * W + uu];
        if (zk > 0 && std::abs(zk - zi) > model.edge_jump_m && (zn == 0 || std::abs(zk - zi) > std::abs(zn - zi)))
          zn = zk;
      }
      if (zn > 0 && U(rng) < model.flying_pixel_probability) zi += U(rng) * (zn - zi);
      // 5. stereo noise
      zi += model.sigma_z(zi) * G(rng);
      // 6. random dropout
      if (model.random_dropout > 0 && U(rng) < model.random_dropout) continue;
      if (zi < K.min_range_m || zi > K.max_range_m) continue;
      f.depth_m[i] = static_cast<float>(zi);
    }
  return f;
}

}  // namespace metrobot::scan
