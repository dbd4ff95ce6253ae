#include "metrobot/jobs/acoustic_transfer.hpp"

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/signal/recordings.hpp"

namespace metrobot::jobs {

namespace fs = std::filesystem;
using namespace metrobot::signal;
using pipelines::TransferSummary;

namespace {

constexpr const char* kManifest = "recordings.csv";
constexpr const char* kConfig = "recordings.yaml";
constexpr const char* kDefaultFrequencies = "100:100:10000";

using Config = RecordingsConfig;

int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

/// recordings.yaml through the config archive (RecordingsConfig::serialize),
/// then what the archive cannot say: required sweep keys, ranges, with lines.
Config read_config(const std::string& path) {
  Config c;
  std::error_code ec;
  if (!fs::exists(path, ec)) return c;  // all defaults (welch needs no sweep)
  YAML::Node root = load_yaml_file(path);
  if (root.IsNull()) return c;
  if (root.IsMap() && root["frequencies"] && root["frequencies"].IsSequence()) {
    std::string s;  // a YAML list: joined as the CLI's comma list
    for (const auto& e : root["frequencies"]) s += (s.empty() ? "" : ",") + e.Scalar();
    root["frequencies"] = s;
  }
  c = config::read_config<Config>(root, path);
  if (const YAML::Node s = root["sweep"]) {
    c.has_sweep = true;
    for (const char* k : {"f1", "f2", "duration"})
      if (!s[k]) throw InputError(path, line_of(s), std::string("sweep.") + k, "missing key");
  }
  auto positive = [&](const char* key, double v, const char* what) {
    if (!(v > 0)) throw InputError(path, line_of(root[key]), key, what, root[key].Scalar());
  };
  if (root["sample_rate"]) positive("sample_rate", c.sample_rate_hz, "must be positive, Hz");
  if (root["calibration"]) positive("calibration", c.calibration, "must be positive (full-scale calibration factor)");
  if (root["reference_calibration"])
    positive("reference_calibration", c.reference_calibration, "must be positive (full-scale calibration factor)");
  if (c.latency_samples < 0)
    throw InputError(path, line_of(root["latency_samples"]), "latency_samples", "expected a whole number >= 0",
                     root["latency_samples"].Scalar());
  if (!c.frequencies.empty()) (void)acoustics::parse_frequency_list(c.frequencies, "frequencies");
  return c;
}

/// The command line and recordings.yaml merged: what the run uses.
struct TransferSetup {
  TransferRun run;
  std::vector<RecordingPoint> rows;
};

TransferSetup read_setup(const AcousticTransferJob& job) {
  TransferSetup setup;
  TransferRun& t = setup.run;
  if (job.recordings.empty()) throw InputError("", 0, "--recordings", "a recordings directory is required");
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const bool farina = t.farina = job.method == "farina";
  if (!farina && job.method != "welch") throw InputError("", 0, "--method", "expected farina or welch", job.method);
  std::error_code ec;
  if (!fs::is_directory(job.recordings, ec)) throw InputError(job.recordings, 0, "--recordings", "not a directory");
  const std::string manifest = t.manifest = (fs::path(job.recordings) / kManifest).string();
  const std::string config_path = t.config_path = (fs::path(job.recordings) / kConfig).string();

  Config& cfg = t.config;
  t.config_present = fs::exists(config_path, ec);
  cfg = read_config(config_path);
  // Command-line overrides.
  if (job.ir_pre_s >= 0) cfg.farina.ir_pre_s = job.ir_pre_s;
  if (job.ir_length_s >= 0) cfg.farina.ir_length_s = job.ir_length_s;
  if (job.ir_fade_out_s >= 0) cfg.farina.ir_fade_out_s = job.ir_fade_out_s;
  if (job.regularisation >= 0) cfg.farina.regularisation = job.regularisation;
  if (job.harmonics >= 0) cfg.farina.harmonics = job.harmonics;
  if (job.segment >= 0) cfg.welch.segment_length = job.segment;
  if (job.overlap >= 0) cfg.welch.overlap = job.overlap;
  if (!job.align_delay.empty()) {
    if (job.align_delay != "true" && job.align_delay != "false")
      throw InputError("", 0, "--align-delay", "expected true or false", job.align_delay);
    cfg.welch.align_delay = job.align_delay == "true";
  }
  const std::string freq_text = !job.frequencies.empty()   ? job.frequencies
                                : !cfg.frequencies.empty() ? cfg.frequencies
                                                           : std::string(kDefaultFrequencies);
  const std::string freq_field = t.frequency_field = !job.frequencies.empty()   ? "--frequencies"
                                                     : !cfg.frequencies.empty() ? "frequencies"
                                                                                : "default frequencies";
  const std::vector<double>& freqs = t.frequencies_hz = acoustics::parse_frequency_list(freq_text, freq_field);
  if (freqs.empty()) throw InputError("", 0, "--frequencies", "no frequencies", freq_text);

  if (!fs::exists(manifest, ec))
    throw InputError(manifest, 0, "", "manifest not found (expected " + std::string(kManifest) + " in --recordings)");
  setup.rows = parse_recordings_manifest(read_text_file(manifest), job.recordings, manifest);
  return setup;
}

}  // namespace

TransferSummary run_acoustic_transfer(const AcousticTransferJob& job) {
  TransferSetup setup = read_setup(job);
  TransferRun& t = setup.run;
  TransferSummary s;
  s.sample_rate_hz = check_recordings(setup.rows, t);
  s.points = transfer_recordings(setup.rows, t, s.sample_rate_hz);
  std::vector<acoustics::PressureSample> samples;
  for (const auto& p : s.points)
    for (size_t k = 0; k < t.frequencies_hz.size(); ++k)
      samples.push_back({Vec3(p.row.x, p.row.y, p.row.z), t.frequencies_hz[k], p.pressure_pa[k]});
  s.csv = job.output;
  s.recordings = job.recordings;
  s.manifest = t.manifest;
  if (t.config_present) s.config = t.config_path;
  s.farina = t.farina;
  s.frequencies_hz = t.frequencies_hz;
  s.settings = t.config;
  s.rows = samples.size();
  s.version = version_string();
  write_file_atomic(job.output, acoustics::format_measurements_csv(samples));
  write_file_atomic(acoustics::sidecar_path(job.output), s.to_json().dump(2) + "\n");
  return s;
}

}  // namespace metrobot::jobs
