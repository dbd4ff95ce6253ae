#include "metrobot/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace metrobot::report {
namespace {

const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf"};

std::string color_of(const Series& s, size_t i) { return s.color.empty() ? kPalette[i % 7] : s.color; }

// "Nice" tick step for a range.
double nice_step(double range, int target) {
  if (!(range > 0)) return 1.0;
  double raw = range / target;
  double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double f = raw / mag;
  double nf = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  return nf * mag;
}

std::string fmt_tick(double v) {
  if (v == 0) return "0";
  double a = std::abs(v);
  if (a >= 1e4 || a < 1e-3) return fmt::format("{:.0e}", v);
  if (a >= 100) return fmt::format("{:.0f}", v);
  if (a >= 1) return fmt::format("{:.3g}", v);
  return fmt::format("{:.2g}", v);
}

struct Frame {
  double x0, x1, y0, y1;  // data range
  int W, H, L = 70, R = 20, T = 40, B = 55;
  bool logy;
  double px(double x) const { return L + (x - x0) / (x1 - x0) * (W - L - R); }
  double py(double y) const {
    double v = logy ? std::log10(std::max(y, 1e-300)) : y;
    return H - B - (v - y0) / (y1 - y0) * (H - T - B);
  }
};

std::string header(const ChartOptions& o) {
  return fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"Helvetica,Arial,sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/>\n<text x=\"{2}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" "
      "font-weight=\"bold\">{3}</text>\n",
      o.width, o.height, o.width / 2, escape(o.title));
}

std::string axes(const Frame& f, const ChartOptions& o, bool draw_x_ticks) {
  std::string s;
  s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>\n", f.L, f.T,
                   f.W - f.L - f.R, f.H - f.T - f.B);
  // y ticks
  if (f.logy) {
    // Decades always; 2x and 5x as well when the axis spans few decades.
    const bool sub = f.y1 - f.y0 <= 2.5;
    for (int e = int(std::floor(f.y0)); e <= int(std::ceil(f.y1)); ++e) {
      for (double m : {1.0, 2.0, 5.0}) {
        if (m != 1.0 && !sub) continue;
        const double v = m * std::pow(10.0, e), lv = std::log10(v);
        if (lv < f.y0 - 1e-9 || lv > f.y1 + 1e-9) continue;
        double y = f.py(v);
        s += fmt::format("<line x1=\"{}\" x2=\"{}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\"/>\n", f.L, f.W - f.R, y,
                         y, m == 1.0 ? "#ccc" : "#eee");
        s += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", f.L - 6, y + 4, fmt_tick(v));
      }
    }
  } else {
    double st = nice_step(f.y1 - f.y0, 5);
    for (double v = std::ceil(f.y0 / st) * st; v <= f.y1 + 1e-12; v += st) {
      double y = f.py(v);
      s += fmt::format("<line x1=\"{}\" x2=\"{}\" y1=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>\n", f.L, f.W - f.R, y,
                       y);
      s += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", f.L - 6, y + 4, fmt_tick(v));
    }
  }
  if (draw_x_ticks) {
    double st = nice_step(f.x1 - f.x0, 6);
    for (double v = std::ceil(f.x0 / st) * st; v <= f.x1 + 1e-12; v += st) {
      double x = f.px(v);
      s += fmt::format("<line x1=\"{:.1f}\" x2=\"{:.1f}\" y1=\"{}\" y2=\"{}\" stroke=\"#333\"/>\n", x, x, f.H - f.B,
                       f.H - f.B + 5);
      s +=
          fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", x, f.H - f.B + 18, fmt_tick(v));
    }
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", (f.L + f.W - f.R) / 2, f.H - 12,
                   escape(o.x_label));
  s += fmt::format("<text transform=\"translate(16,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                   (f.T + f.H - f.B) / 2, escape(o.y_label));
  return s;
}

std::string legend(const std::vector<Series>& series, const Frame& f) {
  std::string s;
  int y = f.T + 14;
  for (size_t i = 0; i < series.size(); ++i) {
    if (series[i].name.empty()) continue;
    const std::string c = color_of(series[i], i);
    s += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>\n", f.W - f.R - 170, y - 10, c);
    s += fmt::format("<text x=\"{}\" y=\"{}\">{}</text>\n", f.W - f.R - 152, y, escape(series[i].name));
    y += 17;
  }
  return s;
}

void y_range(const std::vector<Series>& series, const ChartOptions& o, double& y0, double& y1) {
  y0 = std::numeric_limits<double>::infinity();
  y1 = -y0;
  for (const auto& s : series)
    for (size_t i = 0; i < s.y.size(); ++i) {
      double e = i < s.y_err.size() ? s.y_err[i] : 0;
      double lo = s.y[i] - e, hi = s.y[i] + e;
      if (!std::isfinite(s.y[i])) continue;
      if (o.log_y) {
        if (s.y[i] <= 0) continue;
        lo = std::log10(std::max(lo, s.y[i] * 0.5));
        hi = std::log10(hi);
      }
      y0 = std::min(y0, lo);
      y1 = std::max(y1, hi);
    }
  if (!std::isfinite(y0)) {
    y0 = 0;
    y1 = 1;
  }
  if (o.log_y) {
    // Round out to 1-2-5 steps so the axis hugs the data.
    auto down = [](double lv) {
      const double e = std::floor(lv);
      for (double m : {5.0, 2.0, 1.0})
        if (std::log10(m) + e <= lv + 1e-12) return e + std::log10(m);
      return e;
    };
    auto up = [](double lv) {
      const double e = std::floor(lv);
      for (double m : {1.0, 2.0, 5.0, 10.0})
        if (std::log10(m) + e >= lv - 1e-12) return e + std::log10(m);
      return e + 1;
    };
    y0 = down(y0);
    y1 = up(y1);
    if (y1 <= y0) y1 = y0 + 1;
  } else {
    if (o.y_from_zero) y0 = std::min(0.0, y0);
    if (y1 <= y0) y1 = y0 + 1;
    y1 += 0.08 * (y1 - y0);
  }
}

}  // namespace

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string line_chart(const std::vector<Series>& series, const ChartOptions& o) {
  Frame f;
  f.W = o.width;
  f.H = o.height;
  f.logy = o.log_y;
  f.x0 = std::numeric_limits<double>::infinity();
  f.x1 = -f.x0;
  for (const auto& s : series)
    for (double x : s.x) {
      f.x0 = std::min(f.x0, x);
      f.x1 = std::max(f.x1, x);
    }
  if (!std::isfinite(f.x0)) {
    f.x0 = 0;
    f.x1 = 1;
  }
  if (f.x1 <= f.x0) f.x1 = f.x0 + 1;
  const double pad = 0.03 * (f.x1 - f.x0);
  f.x0 -= pad;
  f.x1 += pad;
  y_range(series, o, f.y0, f.y1);
  std::string svg = header(o) + axes(f, o, true);
  for (size_t i = 0; i < series.size(); ++i) {
    const Series& s = series[i];
    const std::string c = color_of(s, i);
    std::string pts;
    for (size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
      if (!std::isfinite(s.y[k]) || (o.log_y && s.y[k] <= 0)) continue;
      pts += fmt::format("{:.1f},{:.1f} ", f.px(s.x[k]), f.py(s.y[k]));
      if (k < s.y_err.size() && s.y_err[k] > 0) {
        double lo = o.log_y ? std::max(s.y[k] - s.y_err[k], s.y[k] * 0.5) : s.y[k] - s.y_err[k];
        svg += fmt::format("<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\"/>\n",
                           f.px(s.x[k]), f.py(lo), f.py(s.y[k] + s.y_err[k]), c);
      }
      if (s.markers)
        svg +=
            fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n", f.px(s.x[k]), f.py(s.y[k]), c);
    }
    if (s.line && !pts.empty())
      svg += fmt::format("<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\"/>\n", pts, c);
  }
  svg += legend(series, f) + "</svg>\n";
  return svg;
}

std::string bar_chart(const std::vector<std::string>& cats, const std::vector<Series>& series, const ChartOptions& o) {
  Frame f;
  f.W = o.width;
  f.H = o.height;
  f.logy = o.log_y;
  f.x0 = 0;
  f.x1 = std::max<size_t>(1, cats.size());
  y_range(series, o, f.y0, f.y1);
  std::string svg = header(o) + axes(f, o, false);
  const double group_w = (f.W - f.L - f.R) / double(f.x1);
  const double bar_w = 0.8 * group_w / std::max<size_t>(1, series.size());
  for (size_t c = 0; c < cats.size(); ++c) {
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", f.L + (c + 0.5) * group_w,
                       f.H - f.B + 18, escape(cats[c]));
    for (size_t i = 0; i < series.size(); ++i) {
      if (c >= series[i].y.size() || !std::isfinite(series[i].y[c])) continue;
      double v = series[i].y[c];
      double x = f.L + c * group_w + 0.1 * group_w + i * bar_w;
      double ytop = f.py(v), ybase = f.py(o.log_y ? std::pow(10.0, f.y0) : std::max(0.0, f.y0));
      svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\"/>\n", x,
                         std::min(ytop, ybase), bar_w, std::abs(ybase - ytop), color_of(series[i], i));
    }
  }
  svg += legend(series, f) + "</svg>\n";
  return svg;
}

std::string side_by_side(const std::string& left, const std::string& right, int width, int height) {
  auto inner = [](const std::string& s) {
    const auto b = s.find('>');
    return s.substr(b + 1, s.rfind("</svg>") - b - 1);
  };
  return fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\">\n"
      "<svg x=\"0\" y=\"0\" width=\"{2}\" height=\"{1}\">{3}</svg>\n"
      "<svg x=\"{2}\" y=\"0\" width=\"{2}\" height=\"{1}\">{4}</svg>\n</svg>\n",
      2 * width, height, width, inner(left), inner(right));
}

std::string top_and_side_views(const std::function<std::vector<Series>(int a, int b)>& series_of,
                               const std::string& frame, int width, int height) {
  const char* axes = "xyz";
  auto chart = [&](int a, int b, const char* title) {
    ChartOptions co;
    co.title = title;
    co.x_label = std::string(1, axes[a]) + " (m, " + frame + ")";
    co.y_label = std::string(1, axes[b]) + " (m)";
    co.y_from_zero = false;
    co.width = width;
    co.height = height;
    return line_chart(series_of(a, b), co);
  };
  return side_by_side(chart(0, 1, "Top view"), chart(0, 2, "Side view"), width, height);
}

}  // namespace metrobot::report
