#pragma once
// Acoustic measurement / prediction files.
//
// Measurements and predictions: CSV with the header exactly
//   x,y,z,frequency,re,im
// (m in the robot base frame, Hz, Pa), one row per point and frequency, P =
// re + i im with p(t) = Re{P e^{+i w t}} (outgoing monopole e^{-ikr}/(4 pi r)).
// Targets: CSV x,y,z (m). The CSVs carry no comment lines: provenance
// (source spec, seed, noise, medium, this convention) goes in a JSON sidecar
// (sidecar_path()).
#include <string>
#include <vector>

#include "metrobot/acoustics/sources.hpp"

namespace metrobot::acoustics {

/// The convention sentence written into every acoustic JSON file.
inline constexpr const char* kConvention =
    "p(t) = Re{P exp(+i omega t)}; outgoing monopole P = A exp(-i k r)/(4 pi r); units m, Hz, Pa";

struct PressureSample {
  Vec3 x_m = Vec3::Zero();
  double frequency_hz = 0;
  cd pressure_pa = 0;
};

std::string format_measurements_csv(const std::vector<PressureSample>& samples);
/// InputError with file:line:field for missing columns, non-finite positions,
/// frequency <= 0 or NaN/empty pressure.
std::vector<PressureSample> parse_measurements_csv(const std::string& text, const std::string& source);
std::vector<PressureSample> read_measurements_csv(const std::string& path);

std::string format_targets_csv(const std::vector<Vec3>& points_m);
std::vector<Vec3> parse_targets_csv(const std::string& text, const std::string& source);
std::vector<Vec3> read_targets_csv(const std::string& path);

/// "500,1000", "100:100:1000" (start:step:stop, stop included within 1e-9
/// step) or a comma list mixing both; Hz. InputError naming `field`.
std::vector<double> parse_frequency_list(const std::string& text, const std::string& field = "frequencies");

/// "x,y,z" (m); InputError naming `field`.
Vec3 parse_point(const std::string& text, const std::string& field);

/// out.csv -> out.json (any other name: name + ".json").
std::string sidecar_path(const std::string& csv_path);

}  // namespace metrobot::acoustics
