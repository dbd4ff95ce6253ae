#pragma once
// SVG pictures of values on closed surfaces: a map of a measurement sphere
// (azimuth against elevation, every element filled with its value's colour)
// and a 3D directivity balloon (radius and colour = magnitude, seen from a
// chosen direction, painter's algorithm). Dependency-free, like svg.hpp.
#include <array>
#include <string>
#include <vector>

namespace metrobot::report {

using P3 = std::array<double, 3>;

/// One surface element (a triangle) and the value it shows.
struct Facet {
  std::array<P3, 3> corners;  ///< metres (any frame; the map uses directions about `center`)
  double value = 0;
};

enum class ColorMap { Viridis, Cyclic };
/// CSS colour of t in [0, 1] (clamped); Cyclic wraps (for phases).
std::string color_of(double t, ColorMap map);

struct SurfaceMapOptions {
  std::string title, value_label;
  P3 center{0, 0, 0};
  int width = 640, height = 360;
  ColorMap map = ColorMap::Viridis;
  bool symmetric_range = false;  ///< range [-max|v|, max|v|] (else [min, max])
  double vmin = 0, vmax = 0;     ///< used when vmin < vmax; else from the data
  std::vector<P3> points;        ///< optional markers (e.g. measured points), drawn as dots
};
/// Azimuth (-180..180 deg, x axis) against elevation (-90..90 deg) map of
/// the facets about `center`, with a colour bar. Facets crossing the
/// azimuth seam are split by drawing them on both sides.
std::string surface_map(const std::vector<Facet>& facets, const SurfaceMapOptions& options);

struct BalloonOptions {
  std::string title, value_label;
  int width = 420, height = 420;
  double view_azimuth_rad = 0.6, view_elevation_rad = 0.45;  ///< viewing direction
  ColorMap map = ColorMap::Viridis;
};
/// Directivity balloon: `facets` are triangles of a unit-sphere mesh about
/// the origin and value = magnitude at the facet (>= 0); each corner is
/// drawn at radius = magnitude / max magnitude, orthographic projection,
/// back-to-front (back-facing facets culled: corners must be wound
/// counter-clockwise seen from outside), shaded by the value.
std::string balloon(const std::vector<Facet>& facets, const BalloonOptions& options);

struct MeshViewOptions {
  std::string title, value_label;
  int width = 460, height = 420;
  double view_azimuth_rad = 0.6, view_elevation_rad = 0.45;  ///< viewing direction (towards the viewer)
  ColorMap map = ColorMap::Viridis;
  double vmin = 0, vmax = 0;  ///< colour range; vmin >= vmax: from the data
};
/// A triangle mesh seen from a direction (orthographic, fitted to the
/// picture, back-facing facets culled, back-to-front), each facet filled
/// with its value's colour and lit by its facing, with a colour bar. Corners
/// must be wound counter-clockwise seen from outside.
std::string mesh_view(const std::vector<Facet>& facets, const MeshViewOptions& options);

}  // namespace metrobot::report
