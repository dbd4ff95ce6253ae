#pragma once
// Small, dependency-free SVG charts for reports: line/scatter charts and
// grouped bar charts, with axes, ticks, legend and optional log-y.
#include <functional>
#include <string>
#include <vector>

namespace metrobot::report {

struct Series {
  std::string name;
  std::vector<double> x, y;
  std::string color;          ///< CSS colour; empty = palette
  bool markers = true;        ///< draw points
  bool line = true;           ///< join points
  std::vector<double> y_err;  ///< optional symmetric error bars
};

struct ChartOptions {
  std::string title, x_label, y_label;
  int width = 640, height = 380;
  bool log_y = false;
  bool y_from_zero = true;
};

/// Line/scatter chart as a standalone <svg> element.
std::string line_chart(const std::vector<Series>& series, const ChartOptions& options);

/// Grouped bar chart: one group per category, one bar per series (series[i].y
/// indexed by category).
std::string bar_chart(const std::vector<std::string>& categories, const std::vector<Series>& series,
                      const ChartOptions& options);

/// Two standalone <svg> documents of `width` x `height` each, side by side in one.
std::string side_by_side(const std::string& left, const std::string& right, int width, int height);

/// A scene's top view (x, y) and side view (x, z), side by side, each a
/// scatter chart of `series_of(a, b)` (coordinates a and b: 0 x, 1 y, 2 z)
/// `width` x `height`, axes "x (m, <frame>)" and "y (m)" / "z (m)".
std::string top_and_side_views(const std::function<std::vector<Series>(int a, int b)>& series_of,
                               const std::string& frame, int width = 560, int height = 460);

/// Escapes text for XML/HTML.
std::string escape(const std::string& s);

}  // namespace metrobot::report
