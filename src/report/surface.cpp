// Surface maps and directivity balloons as SVG (see surface.hpp).
#include "metrobot/report/surface.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>

#include "metrobot/report/svg.hpp"

namespace metrobot::report {
namespace {

// Viridis, 9 anchors (matplotlib's colormap, sampled).
const double kViridis[9][3] = {{68, 1, 84},    {71, 44, 122}, {59, 81, 139},  {44, 113, 142}, {33, 144, 141},
                               {39, 173, 129}, {92, 200, 99}, {170, 220, 50}, {253, 231, 37}};
// Cyclic: blue -> white -> red -> black -> blue (phase wheel readable in print).
const double kCyclic[5][3] = {{40, 80, 200}, {235, 235, 235}, {200, 40, 40}, {30, 30, 30}, {40, 80, 200}};

std::string lerp_color(const double (*anchors)[3], int n, double t) {
  const double x = t * (n - 1);
  const int i = std::clamp(static_cast<int>(std::floor(x)), 0, n - 2);
  const double f = std::clamp(x - i, 0.0, 1.0);
  int c[3];
  for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::lround(anchors[i][k] * (1 - f) + anchors[i + 1][k] * f));
  return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
}

std::string svg_open(int w, int h, const std::string& title) {
  return fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"Helvetica,Arial,sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/>\n<text x=\"{2}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" "
      "font-weight=\"bold\">{3}</text>\n",
      w, h, w / 2, escape(title));
}

std::string tick(double v) {
  const double a = std::abs(v);
  if (a != 0 && (a >= 1e4 || a < 1e-2)) return fmt::format("{:.2e}", v);
  return fmt::format("{:.3g}", v);
}

/// Vertical colour bar at x, from y0 (top, vmax) to y1 (bottom, vmin).
std::string color_bar(double x, double y0, double y1, double vmin, double vmax, ColorMap map,
                      const std::string& label) {
  std::string s;
  const int n = 40;
  for (int i = 0; i < n; ++i) {
    const double t = 1.0 - (i + 0.5) / n;
    s += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"14\" height=\"{:.2f}\" fill=\"{}\"/>\n", x,
                     y0 + i * (y1 - y0) / n, (y1 - y0) / n + 0.5, color_of(t, map));
  }
  s += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"14\" height=\"{:.1f}\" fill=\"none\" stroke=\"#333\"/>\n",
                   x, y0, y1 - y0);
  for (int i = 0; i <= 4; ++i) {
    const double v = vmax - i * (vmax - vmin) / 4;
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\">{}</text>\n", x + 18, y0 + i * (y1 - y0) / 4 + 4,
                     tick(v));
  }
  s += fmt::format(
      "<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"11\" text-anchor=\"middle\" transform=\"rotate(-90 {:.1f} "
      "{:.1f})\">{}</text>\n",
      x + 62, (y0 + y1) / 2, x + 62, (y0 + y1) / 2, escape(label));
  return s;
}

void value_range(const std::vector<Facet>& facets, bool symmetric, double vmin_in, double vmax_in, double& vmin,
                 double& vmax) {
  if (vmin_in < vmax_in) {
    vmin = vmin_in;
    vmax = vmax_in;
    return;
  }
  vmin = std::numeric_limits<double>::infinity();
  vmax = -vmin;
  for (const auto& f : facets)
    if (std::isfinite(f.value)) {
      vmin = std::min(vmin, f.value);
      vmax = std::max(vmax, f.value);
    }
  if (!std::isfinite(vmin)) vmin = 0, vmax = 1;
  if (symmetric) {
    const double m = std::max(std::abs(vmin), std::abs(vmax));
    vmin = -m;
    vmax = m;
  }
  if (!(vmax > vmin)) vmax = vmin + 1;
}

}  // namespace

std::string color_of(double t, ColorMap map) {
  if (!std::isfinite(t)) return "#bbbbbb";
  if (map == ColorMap::Cyclic) {
    t = t - std::floor(t);
    return lerp_color(kCyclic, 5, t);
  }
  return lerp_color(kViridis, 9, std::clamp(t, 0.0, 1.0));
}

std::string surface_map(const std::vector<Facet>& facets, const SurfaceMapOptions& o) {
  const int L = 50, R = 100, T = 40, B = 45;
  const double W = o.width - L - R, H = o.height - T - B;
  auto dir = [&](const P3& p, double& az, double& el) {
    const double x = p[0] - o.center[0], y = p[1] - o.center[1], z = p[2] - o.center[2];
    az = std::atan2(y, x) * 180 / M_PI;
    el = std::atan2(z, std::hypot(x, y)) * 180 / M_PI;
  };
  auto px = [&](double az) { return L + (az + 180) / 360 * W; };
  auto py = [&](double el) { return T + (90 - el) / 180 * H; };
  double vmin, vmax;
  value_range(facets, o.symmetric_range, o.vmin, o.vmax, vmin, vmax);
  std::string s = svg_open(o.width, o.height, o.title);
  s += fmt::format("<clipPath id=\"mapclip\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n", L, T,
                   W, H);
  s += "<g clip-path=\"url(#mapclip)\">\n";
  for (const auto& f : facets) {
    double az[3], el[3];
    for (int k = 0; k < 3; ++k) dir(f.corners[k], az[k], el[k]);
    // Unwrap the azimuths around the first corner; near the poles use the
    // facet's mean azimuth for the pole corner.
    for (int k = 1; k < 3; ++k) {
      while (az[k] - az[0] > 180) az[k] -= 360;
      while (az[k] - az[0] < -180) az[k] += 360;
    }
    for (int k = 0; k < 3; ++k)
      if (std::abs(el[k]) > 89.0) az[k] = (az[(k + 1) % 3] + az[(k + 2) % 3]) / 2;
    const double t = (f.value - vmin) / (vmax - vmin);
    const std::string c = color_of(o.map == ColorMap::Cyclic ? t : t, o.map);
    for (double shift : {-360.0, 0.0, 360.0}) {
      double amin = std::min({az[0], az[1], az[2]}) + shift, amax = std::max({az[0], az[1], az[2]}) + shift;
      if (amax < -180 || amin > 180) continue;
      s += fmt::format(
          "<polygon points=\"{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}\" fill=\"{}\" stroke=\"{}\" "
          "stroke-width=\"0.6\"/>\n",
          px(az[0] + shift), py(el[0]), px(az[1] + shift), py(el[1]), px(az[2] + shift), py(el[2]), c, c);
    }
  }
  for (const auto& p : o.points) {
    double a, e;
    dir(p, a, e);
    s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"1.3\" fill=\"#000\" fill-opacity=\"0.6\"/>\n", px(a),
                     py(e));
  }
  s += "</g>\n";
  s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>\n", L, T, W, H);
  for (int a = -180; a <= 180; a += 90)
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" font-size=\"10\">{}</text>\n", px(a),
                     T + H + 14, a);
  for (int e = -90; e <= 90; e += 45)
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\" font-size=\"10\">{}</text>\n", L - 4.0,
                     py(e) + 4, e);
  s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">azimuth (deg)</text>\n", L + W / 2,
                   T + H + 32);
  s += fmt::format(
      "<text x=\"14\" y=\"{:.1f}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1f})\">elevation (deg)</text>\n",
      T + H / 2, T + H / 2);
  s += color_bar(L + W + 14, T, T + H, vmin, vmax, o.map, o.value_label);
  s += "</svg>\n";
  return s;
}

std::string balloon(const std::vector<Facet>& facets, const BalloonOptions& o) {
  double vmax = 0;
  for (const auto& f : facets)
    if (std::isfinite(f.value)) vmax = std::max(vmax, f.value);
  if (!(vmax > 0)) vmax = 1;
  // View frame: d = direction to the viewer, u = screen right, v = screen up.
  const double ca = std::cos(o.view_azimuth_rad), sa = std::sin(o.view_azimuth_rad);
  const double ce = std::cos(o.view_elevation_rad), se = std::sin(o.view_elevation_rad);
  const P3 d{ce * ca, ce * sa, se}, u{-sa, ca, 0}, v{-se * ca, -se * sa, ce};
  auto dot = [](const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  struct Drawn {
    double depth;
    double x[3], y[3];
    double value;
    double shade;
  };
  std::vector<Drawn> drawn;
  const double cx = o.width / 2.0 - 30, cy = o.height / 2.0 + 10, scale = std::min(o.width - 110, o.height - 60) / 2.2;
  for (const auto& f : facets) {
    Drawn dr;
    P3 q[3];
    for (int k = 0; k < 3; ++k) {
      const P3& c = f.corners[k];
      const double n = std::sqrt(dot(c, c));
      const double r = (std::isfinite(f.value) ? f.value : 0) / vmax;
      for (int j = 0; j < 3; ++j) q[k][j] = n > 0 ? c[j] / n * r : 0;
      dr.x[k] = cx + scale * dot(q[k], u);
      dr.y[k] = cy - scale * dot(q[k], v);
    }
    dr.depth = (dot(q[0], d) + dot(q[1], d) + dot(q[2], d)) / 3;
    const P3 e1{q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]};
    const P3 e2{q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]};
    P3 nrm{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const double nn = std::sqrt(dot(nrm, nrm));
    // Corners wound counter-clockwise seen from outside: a facet facing away
    // from the viewer is hidden by the front of a star-shaped balloon.
    if (dot(nrm, d) < 0) continue;
    dr.shade = nn > 0 ? dot(nrm, d) / nn : 0;
    dr.value = f.value / vmax;
    drawn.push_back(dr);
  }
  std::sort(drawn.begin(), drawn.end(), [](const Drawn& a, const Drawn& b) { return a.depth < b.depth; });
  std::string s = svg_open(o.width, o.height, o.title);
  // Axes through the origin (behind the balloon).
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    P3 e{0, 0, 0};
    e[a] = 1.15;
    s += fmt::format(
        "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#999\" stroke-dasharray=\"3,3\"/>"
        "<text x=\"{:.1f}\" y=\"{:.1f}\" fill=\"#666\">{}</text>\n",
        cx, cy, cx + scale * dot(e, u), cy - scale * dot(e, v), cx + scale * dot(e, u) + 3, cy - scale * dot(e, v) - 3,
        names[a]);
  }
  for (const auto& dr : drawn) {
    const std::string c = color_of(dr.value, o.map);
    s += fmt::format(
        "<polygon points=\"{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}\" fill=\"{}\" fill-opacity=\"{:.2f}\" "
        "stroke=\"#222\" stroke-opacity=\"0.15\" stroke-width=\"0.4\"/>\n",
        dr.x[0], dr.y[0], dr.x[1], dr.y[1], dr.x[2], dr.y[2], c, 0.55 + 0.45 * dr.shade);
  }
  s += color_bar(o.width - 95, 50, o.height - 40, 0, vmax, o.map, o.value_label);
  s += "</svg>\n";
  return s;
}

std::string mesh_view(const std::vector<Facet>& facets, const MeshViewOptions& o) {
  double vmin, vmax;
  value_range(facets, false, o.vmin, o.vmax, vmin, vmax);
  const double ca = std::cos(o.view_azimuth_rad), sa = std::sin(o.view_azimuth_rad);
  const double ce = std::cos(o.view_elevation_rad), se = std::sin(o.view_elevation_rad);
  const P3 d{ce * ca, ce * sa, se}, u{-sa, ca, 0}, v{-se * ca, -se * sa, ce};
  auto dot = [](const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  // Fit the projection of every corner into the drawing area.
  double umin = 1e300, umax = -1e300, wmin = 1e300, wmax = -1e300;
  for (const auto& f : facets)
    for (const auto& c : f.corners) {
      umin = std::min(umin, dot(c, u));
      umax = std::max(umax, dot(c, u));
      wmin = std::min(wmin, dot(c, v));
      wmax = std::max(wmax, dot(c, v));
    }
  if (!(umax > umin)) umax = umin + 1;
  if (!(wmax > wmin)) wmax = wmin + 1;
  const double W = o.width - 120, H = o.height - 60;
  const double scale = std::min(W / (umax - umin), H / (wmax - wmin));
  const double cx = 10 + W / 2, cy = 35 + H / 2, um = (umin + umax) / 2, wm = (wmin + wmax) / 2;
  struct Drawn {
    double depth, shade, value;
    double x[3], y[3];
  };
  std::vector<Drawn> drawn;
  drawn.reserve(facets.size());
  for (const auto& f : facets) {
    const auto& q = f.corners;
    const P3 e1{q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]};
    const P3 e2{q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]};
    const P3 n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const double nn = std::sqrt(dot(n, n)), facing = dot(n, d);
    if (!(nn > 0) || facing < 0) continue;
    Drawn dr;
    for (int k = 0; k < 3; ++k) {
      dr.x[k] = cx + scale * (dot(q[k], u) - um);
      dr.y[k] = cy - scale * (dot(q[k], v) - wm);
    }
    dr.depth = (dot(q[0], d) + dot(q[1], d) + dot(q[2], d)) / 3;
    dr.shade = facing / nn;
    dr.value = f.value;
    drawn.push_back(dr);
  }
  std::sort(drawn.begin(), drawn.end(), [](const Drawn& a, const Drawn& b) { return a.depth < b.depth; });
  std::string s = svg_open(o.width, o.height, o.title);
  for (const auto& dr : drawn) {
    // Opaque (nearer facets hide farther ones), darkened by the facing so the shape reads.
    const std::string base = color_of((dr.value - vmin) / (vmax - vmin), o.map);
    const double light = 0.55 + 0.45 * dr.shade;
    int rgb[3];
    for (int k = 0; k < 3; ++k)
      rgb[k] = static_cast<int>(std::lround(std::stoi(base.substr(1 + 2 * k, 2), nullptr, 16) * light));
    const std::string c = fmt::format("#{:02x}{:02x}{:02x}", rgb[0], rgb[1], rgb[2]);
    s += fmt::format(
        "<polygon points=\"{:.1f},{:.1f} {:.1f},{:.1f} {:.1f},{:.1f}\" fill=\"{}\" stroke=\"{}\" "
        "stroke-width=\"0.3\"/>\n",
        dr.x[0], dr.y[0], dr.x[1], dr.y[1], dr.x[2], dr.y[2], c, c);
  }
  s += color_bar(o.width - 95, 50, o.height - 40, vmin, vmax, o.map, o.value_label);
  s += "</svg>\n";
  return s;
}

}  // namespace metrobot::report
