#include "metrobot/jobs/acoustic_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/jobs/common.hpp"
#include "metrobot/signal/audio_io.hpp"
#include "metrobot/signal/deconvolution.hpp"
#include "metrobot/signal/sweep.hpp"
#include "metrobot/signal/welch.hpp"

namespace metrobot::jobs {

namespace fs = std::filesystem;
using namespace metrobot::signal;

namespace {

constexpr const char* kManifest = "recordings.csv";
constexpr const char* kConfig = "recordings.yaml";
constexpr const char* kDefaultFrequencies = "100:100:10000";

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

struct PointRow {
  int line = 0;
  double x = 0, y = 0, z = 0;
  std::string file, file_path;
  int channel = 1;
  std::string reference, reference_path;
  int reference_channel = 1;
  double calibration = NAN;  ///< NaN: recordings.yaml value
};

double parse_number(const std::string& text, const std::string& path, int line, const std::string& field) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    throw InputError(path, line, field, "expected a finite number", text);
  return v;
}

int parse_channel(const std::string& text, const std::string& path, int line, const std::string& field) {
  if (text.empty()) return 1;
  const double v = parse_number(text, path, line, field);
  if (v < 1 || v != std::floor(v) || v > 1024) throw InputError(path, line, field, "expected a channel number 1, 2, ...", text);
  return static_cast<int>(v);
}

std::string resolve(const std::string& dir, const std::string& name) {
  const fs::path p(name);
  return p.is_absolute() ? p.string() : (fs::path(dir) / p).string();
}

std::vector<PointRow> read_manifest(const std::string& dir, const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, "", "manifest not found (expected " + std::string(kManifest) + " in --recordings)");
  const std::string text = read_text_file(path);
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  std::vector<std::string> header;
  std::map<std::string, size_t> col;
  std::vector<PointRow> rows;
  static const std::set<std::string> known = {"x", "y", "z", "file", "channel", "reference", "reference_channel", "calibration"};
  while (std::getline(in, raw)) {
    ++line;
    const std::string s = trim(raw);
    if (s.empty() || s[0] == '#') continue;
    const auto cells = split(s);
    if (header.empty()) {
      header = cells;
      for (size_t i = 0; i < header.size(); ++i) {
        if (!known.count(header[i]))
          throw InputError(path, line, header[i], "unknown column (known: x,y,z,file,channel,reference,reference_channel,calibration)");
        if (col.count(header[i])) throw InputError(path, line, header[i], "duplicate column");
        col[header[i]] = i;
      }
      for (const char* req : {"x", "y", "z", "file"})
        if (!col.count(req)) throw InputError(path, line, req, "missing column (required: x,y,z,file)");
      continue;
    }
    if (cells.size() != header.size())
      throw InputError(path, line, "", fmt::format("expected {} cells, found {}", header.size(), cells.size()));
    auto cell = [&](const char* name) -> std::string { return col.count(name) ? cells[col[name]] : std::string(); };
    PointRow r;
    r.line = line;
    r.x = parse_number(cell("x"), path, line, "x");
    r.y = parse_number(cell("y"), path, line, "y");
    r.z = parse_number(cell("z"), path, line, "z");
    r.file = cell("file");
    if (r.file.empty()) throw InputError(path, line, "file", "empty file name");
    r.file_path = resolve(dir, r.file);
    r.channel = parse_channel(cell("channel"), path, line, "channel");
    r.reference = cell("reference");
    if (!r.reference.empty()) r.reference_path = resolve(dir, r.reference);
    r.reference_channel = parse_channel(cell("reference_channel"), path, line, "reference_channel");
    if (!r.reference.empty() && r.reference_path == r.file_path && r.reference_channel == r.channel)
      throw InputError(path, line, "reference_channel", "the reference is the measured channel itself",
                       fmt::format("{}", r.reference_channel));
    const std::string c = cell("calibration");
    if (!c.empty()) {
      r.calibration = parse_number(c, path, line, "calibration");
      if (!(r.calibration > 0)) throw InputError(path, line, "calibration", "must be positive (Pa per full scale)", c);
    }
    rows.push_back(r);
  }
  if (header.empty()) throw InputError(path, 0, "", "empty manifest (expected a header x,y,z,file,...)");
  if (rows.empty()) throw InputError(path, 0, "", "no measurement rows");
  return rows;
}

// --- recordings.yaml -------------------------------------------------------

struct Config {
  std::string path;
  bool present = false;
  double sample_rate_hz = 0;  ///< 0: the first file's
  double calibration = 1.0;
  double reference_calibration = 1.0;
  long latency_samples = 0;
  std::string frequencies;
  bool has_sweep = false;
  SweepParams sweep;
  DeconvolutionOptions farina;
  WelchOptions welch;
};

int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

double as_double(const YAML::Node& n, const std::string& path, const std::string& field) {
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(path, line_of(n), field, "expected a number", n.IsScalar() ? n.Scalar() : std::string("(not a scalar)"));
  }
  if (!std::isfinite(v)) throw InputError(path, line_of(n), field, "expected a finite number", n.Scalar());
  return v;
}

bool as_bool(const YAML::Node& n, const std::string& path, const std::string& field) {
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    throw InputError(path, line_of(n), field, "expected true or false", n.IsScalar() ? n.Scalar() : std::string());
  }
}

void check_keys(const YAML::Node& map, const std::set<std::string>& known, const std::string& path, const std::string& prefix) {
  if (!map.IsMap()) throw InputError(path, line_of(map), prefix.empty() ? "(document)" : prefix.substr(0, prefix.size() - 1), "expected a mapping of keys");
  for (const auto& kv : map) {
    const std::string k = kv.first.Scalar();
    if (!known.count(k)) throw InputError(path, line_of(kv.first), prefix + k, "unknown key");
  }
}

Config read_config(const std::string& path) {
  Config c;
  c.path = path;
  std::error_code ec;
  if (!fs::exists(path, ec)) return c;  // all defaults (welch needs no sweep)
  c.present = true;
  const YAML::Node root = load_yaml_file(path);
  if (root.IsNull()) return c;
  check_keys(root,
             {"sample_rate", "calibration", "reference_calibration", "latency_samples", "frequencies", "sweep", "farina",
              "welch"},
             path, "");
  if (root["sample_rate"]) {
    c.sample_rate_hz = as_double(root["sample_rate"], path, "sample_rate");
    if (!(c.sample_rate_hz > 0)) throw InputError(path, line_of(root["sample_rate"]), "sample_rate", "must be positive, Hz", root["sample_rate"].Scalar());
  }
  for (auto [key, dst] : {std::pair{"calibration", &c.calibration}, std::pair{"reference_calibration", &c.reference_calibration}})
    if (root[key]) {
      *dst = as_double(root[key], path, key);
      if (!(*dst > 0)) throw InputError(path, line_of(root[key]), key, "must be positive (full-scale calibration factor)", root[key].Scalar());
    }
  if (root["latency_samples"]) {
    const double v = as_double(root["latency_samples"], path, "latency_samples");
    if (v < 0 || v != std::floor(v)) throw InputError(path, line_of(root["latency_samples"]), "latency_samples", "expected a whole number >= 0", root["latency_samples"].Scalar());
    c.latency_samples = static_cast<long>(v);
  }
  if (root["frequencies"]) {
    const YAML::Node f = root["frequencies"];
    if (f.IsSequence()) {
      std::string s;
      for (const auto& e : f) s += (s.empty() ? "" : ",") + e.Scalar();
      c.frequencies = s;
    } else {
      c.frequencies = f.Scalar();
    }
    (void)acoustics::parse_frequency_list(c.frequencies, "frequencies");
  }
  if (const YAML::Node s = root["sweep"]) {
    check_keys(s, {"f1", "f2", "duration", "fade_in", "fade_out", "amplitude", "synchronized"}, path, "sweep.");
    c.has_sweep = true;
    auto num = [&](const char* k, double& dst, bool required) {
      if (s[k]) dst = as_double(s[k], path, std::string("sweep.") + k);
      else if (required) throw InputError(path, line_of(s), std::string("sweep.") + k, "missing key");
    };
    num("f1", c.sweep.f1_hz, true);
    num("f2", c.sweep.f2_hz, true);
    num("duration", c.sweep.duration_s, true);
    num("fade_in", c.sweep.fade_in_s, false);
    num("fade_out", c.sweep.fade_out_s, false);
    num("amplitude", c.sweep.amplitude, false);
    if (s["synchronized"]) c.sweep.synchronized = as_bool(s["synchronized"], path, "sweep.synchronized");
  }
  if (const YAML::Node f = root["farina"]) {
    check_keys(f, {"ir_pre", "ir_length", "ir_fade_out", "regularisation", "harmonics"}, path, "farina.");
    if (f["ir_pre"]) c.farina.ir_pre_s = as_double(f["ir_pre"], path, "farina.ir_pre");
    if (f["ir_length"]) c.farina.ir_length_s = as_double(f["ir_length"], path, "farina.ir_length");
    if (f["ir_fade_out"]) c.farina.ir_fade_out_s = as_double(f["ir_fade_out"], path, "farina.ir_fade_out");
    if (f["regularisation"]) c.farina.regularisation = as_double(f["regularisation"], path, "farina.regularisation");
    if (f["harmonics"]) c.farina.harmonics = static_cast<int>(as_double(f["harmonics"], path, "farina.harmonics"));
  }
  if (const YAML::Node w = root["welch"]) {
    check_keys(w, {"segment", "overlap", "align_delay", "max_delay"}, path, "welch.");
    if (w["segment"]) c.welch.segment_length = static_cast<int>(as_double(w["segment"], path, "welch.segment"));
    if (w["overlap"]) c.welch.overlap = as_double(w["overlap"], path, "welch.overlap");
    if (w["align_delay"]) c.welch.align_delay = as_bool(w["align_delay"], path, "welch.align_delay");
    if (w["max_delay"]) c.welch.max_delay_s = as_double(w["max_delay"], path, "welch.max_delay");
  }
  return c;
}

nlohmann::json to_json(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr));
  return a;
}

// Audio of one (file, channel), with the header checks done up front.
struct ChannelRef {
  std::string path;
  int channel = 1;
};

// --- the command's phases ---------------------------------------------------

/// The command line and recordings.yaml merged: what the run uses.
struct TransferSetup {
  bool farina = true;
  std::string manifest, config_path, freq_field;
  Config cfg;
  std::vector<double> freqs;
  std::vector<PointRow> rows;
  double fs_hz = 0;                        ///< sample rate of every file
  std::map<std::string, AudioInfo> infos;  ///< audio headers by path
};

TransferSetup read_setup(const AcousticTransferJob& job) {
  TransferSetup t;
  if (job.recordings.empty()) throw InputError("", 0, "--recordings", "a recordings directory is required");
  if (job.output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const bool farina = t.farina = job.method == "farina";
  if (!farina && job.method != "welch") throw InputError("", 0, "--method", "expected farina or welch", job.method);
  std::error_code ec;
  if (!fs::is_directory(job.recordings, ec))
    throw InputError(job.recordings, 0, "--recordings", "not a directory");
  const std::string manifest = t.manifest = (fs::path(job.recordings) / kManifest).string();
  const std::string config_path = t.config_path = (fs::path(job.recordings) / kConfig).string();

  Config& cfg = t.cfg;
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
  const std::string freq_text = !job.frequencies.empty() ? job.frequencies
                                : !cfg.frequencies.empty() ? cfg.frequencies
                                                           : std::string(kDefaultFrequencies);
  const std::string freq_field = t.freq_field = !job.frequencies.empty() ? "--frequencies" : !cfg.frequencies.empty() ? "frequencies" : "default frequencies";
  const std::vector<double>& freqs = t.freqs = acoustics::parse_frequency_list(freq_text, freq_field);
  if (freqs.empty()) throw InputError("", 0, "--frequencies", "no frequencies", freq_text);

  t.rows = read_manifest(job.recordings, manifest);
  (void)farina;
  return t;
}

/// Every audio header before any processing: existence, channels, sample
/// rate, length; the method's parameters against them.
void check_recordings(TransferSetup& t) {
  const bool farina = t.farina;
  const std::string& manifest = t.manifest;
  const std::string& config_path = t.config_path;
  const std::string& freq_field = t.freq_field;
  const std::vector<double>& freqs = t.freqs;
  const std::vector<PointRow>& rows = t.rows;
  Config& cfg = t.cfg;
  std::map<std::string, AudioInfo>& infos = t.infos;
  std::error_code ec;
  double& fs_hz = t.fs_hz;
  fs_hz = cfg.sample_rate_hz;
  std::string fs_source = fs_hz > 0 ? config_path + " sample_rate" : std::string();
  auto probe = [&](const std::string& path, const std::string& name, int line, const char* field, int channel,
                   const char* channel_field) {
    if (!fs::exists(path, ec)) throw InputError(manifest, line, field, "audio file not found", name);
    auto it = infos.find(path);
    if (it == infos.end()) it = infos.emplace(path, probe_audio(path)).first;
    const AudioInfo& a = it->second;
    if (channel > a.channels)
      throw InputError(manifest, line, channel_field, fmt::format("{} has {} channel(s)", name, a.channels),
                       fmt::format("{}", channel));
    if (fs_hz <= 0) {
      fs_hz = a.sample_rate_hz;
      fs_source = path;
    } else if (a.sample_rate_hz != fs_hz) {
      throw InputError(path, 0, "sample_rate", fmt::format("expected {} Hz (as {})", fs_hz, fs_source),
                       fmt::format("{} Hz", a.sample_rate_hz));
    }
    return a;
  };
  for (const auto& r : rows) {
    probe(r.file_path, r.file, r.line, "file", r.channel, "channel");
    if (!r.reference.empty()) probe(r.reference_path, r.reference, r.line, "reference", r.reference_channel, "reference_channel");
    else if (!farina) throw InputError(manifest, r.line, "reference", "method welch needs a loop-back reference channel for every point");
  }

  // Method parameters.
  if (farina) {
    if (!cfg.has_sweep)
      throw InputError(config_path, 0, "sweep", cfg.present ? "missing section (method farina needs the sweep parameters)"
                                                            : "file not found (method farina needs the sweep parameters)");
    cfg.sweep.sample_rate_hz = fs_hz;
    cfg.sweep.validate(config_path, "sweep.");
    cfg.farina.validate(cfg.sweep, config_path, "farina.");
    for (double f : freqs)
      if (f < cfg.sweep.f1_hz || f > cfg.sweep.f2_hz)
        throw InputError("", 0, freq_field, fmt::format("outside the sweep band [{}, {}] Hz", cfg.sweep.f1_hz, cfg.sweep.f2_hz),
                         fmt::format("{}", f));
  } else {
    cfg.welch.validate(config_path, "welch.");
    for (double f : freqs)
      if (!(f < 0.5 * fs_hz))
        throw InputError("", 0, freq_field, fmt::format("at or above the Nyquist frequency {} Hz", 0.5 * fs_hz), fmt::format("{}", f));
  }
  const long needed = farina ? static_cast<long>(cfg.sweep.samples()) + cfg.latency_samples
                             : static_cast<long>(cfg.welch.segment_length) + cfg.latency_samples;
  for (const auto& r : rows)
    for (const std::string* p : {&r.file_path, &r.reference_path})
      if (!p->empty() && infos[*p].frames < needed)
        throw InputError(*p, 0, "frames",
                         farina ? fmt::format("the recording is shorter than the sweep plus latency ({} samples)", needed)
                                : fmt::format("the recording is shorter than one Welch segment plus latency ({} samples)", needed),
                         fmt::format("{} frames", infos[*p].frames));

}

/// One point's transfer functions at every frequency (appended to `samples`)
/// and its sidecar entry.
nlohmann::json process_point(const TransferSetup& t, const PointRow& r,
                             const std::function<std::vector<double>(const std::string&, int)>& load,
                             const std::function<DeconvolutionResult(const std::vector<double>&)>& deconvolve,
                             std::vector<acoustics::PressureSample>& samples) {
  const bool farina = t.farina;
  const Config& cfg = t.cfg;
  const std::vector<double>& freqs = t.freqs;
  const std::string& manifest = t.manifest;
  const double fs_hz = t.fs_hz;
  const double cal = (std::isfinite(r.calibration) ? r.calibration : cfg.calibration) /
                     (r.reference.empty() ? 1.0 : cfg.reference_calibration);
  const std::vector<double> y = load(r.file_path, r.channel);
  std::vector<cd> h(freqs.size());
  std::vector<double> coh(freqs.size(), NAN);
  nlohmann::json pj;
  pj["line"] = r.line;
  pj["x_m"] = {r.x, r.y, r.z};
  pj["file"] = r.file;
  pj["channel"] = r.channel;
  pj["calibration_pa_per_fs"] = cal;
  if (!r.reference.empty()) {
    pj["reference"] = r.reference;
    pj["reference_channel"] = r.reference_channel;
  }
  if (farina) {
    const DeconvolutionResult d = deconvolve(y);
    if (d.status != SignalStatus::Ok)
      throw InputError(r.file_path, 0, "samples", std::string("cannot deconvolve: ") + to_string(d.status));
    DeconvolutionResult dref;
    if (!r.reference.empty()) {
      dref = deconvolve(load(r.reference_path, r.reference_channel));
      if (dref.status != SignalStatus::Ok)
        throw InputError(r.reference_path, 0, "samples", std::string("cannot deconvolve: ") + to_string(dref.status));
      pj["reference_peak_time_s"] = dref.linear.peak_time_s();
    }
    for (size_t k = 0; k < freqs.size(); ++k) {
      h[k] = d.linear.response(freqs[k]);
      coh[k] = d.coherence(freqs[k]);
      if (!r.reference.empty()) {
        const cd hr = dref.linear.response(freqs[k]);
        h[k] = std::abs(hr) > 0 ? h[k] / hr : cd(NAN, NAN);
        coh[k] *= dref.coherence(freqs[k]);
      }
    }
    pj["peak_time_s"] = d.linear.peak_time_s();
    nlohmann::json harm = nlohmann::json::array();
    const double fc = std::sqrt(cfg.sweep.f1_hz * cfg.sweep.f2_hz);
    const double lin = std::abs(d.linear.response(fc));
    for (const auto& hk : d.harmonics) {
      const double fk = std::min(fc * hk.order, cfg.sweep.f2_hz);
      harm.push_back({{"order", hk.order},
                      {"advance_s", -hk.origin_s},
                      {"frequency_hz", fk},
                      {"level_db_re_linear", 20.0 * std::log10(std::abs(hk.response(fk)) / lin + 1e-300)}});
    }
    pj["harmonics"] = harm;
  } else {
    const std::vector<double> x = load(r.reference_path, r.reference_channel);
    const WelchResult w = welch_h1(x, y, fs_hz, cfg.welch);
    if (w.status != SignalStatus::Ok)
      throw InputError(r.file_path, 0, "samples", std::string("cannot estimate H1: ") + to_string(w.status));
    for (size_t k = 0; k < freqs.size(); ++k) {
      h[k] = w.response(freqs[k]);
      coh[k] = w.coherence(freqs[k]);
    }
    pj["delay_samples"] = w.delay_samples;
    pj["segments"] = w.segments;
  }
  for (size_t k = 0; k < freqs.size(); ++k) {
    const cd p = cal * h[k];
    if (!std::isfinite(p.real()) || !std::isfinite(p.imag()))
      throw InputError(manifest, r.line, "file", fmt::format("no finite transfer function at {} Hz", freqs[k]), r.file);
    samples.push_back({Vec3(r.x, r.y, r.z), freqs[k], p});
  }
  pj["coherence"] = to_json(coh);
  return pj;
}
}  // namespace

nlohmann::json run_acoustic_transfer(const AcousticTransferJob& job) {
  TransferSetup t = read_setup(job);
  check_recordings(t);
  const bool farina = t.farina;
  const Config& cfg = t.cfg;
  const std::vector<double>& freqs = t.freqs;
  const std::vector<PointRow>& rows = t.rows;
  const std::string& manifest = t.manifest;
  const std::string& config_path = t.config_path;
  const double fs_hz = t.fs_hz;

  // Processing, one point at a time (one file in memory at a time).
  auto load = [&](const std::string& path, int channel) {
    AudioData a = read_audio(path);
    std::vector<double> x = std::move(a.channels[static_cast<size_t>(channel - 1)]);
    check_recording(x, path, channel);
    x.erase(x.begin(), x.begin() + std::min<long>(cfg.latency_samples, static_cast<long>(x.size())));
    return x;
  };
  std::vector<acoustics::PressureSample> samples;
  samples.reserve(rows.size() * freqs.size());
  nlohmann::json points = nlohmann::json::array();
  // The sweep's regularised inverse, rebuilt only when a recording length changes.
  std::unique_ptr<SweepDeconvolver> deconvolver;
  auto deconvolve = [&](const std::vector<double>& rec) {
    if (!deconvolver || deconvolver->recording_length() != rec.size())
      deconvolver = std::make_unique<SweepDeconvolver>(cfg.sweep, cfg.farina, rec.size());
    return deconvolver->deconvolve(rec);
  };
  Progress progress("acoustic transfer", static_cast<long>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) {
    points.push_back(process_point(t, rows[i], load, deconvolve, samples));
    progress.update(static_cast<long>(i + 1));
  }
  progress.finish();

  nlohmann::json j;
  j["convention"] = std::string(acoustics::kConvention) +
                    "; P from X(f) = sum x[n] exp(-i 2 pi f n / fs), time origin at the start of the excitation";
  j["units"] = {{"position", "m"}, {"frequency", "Hz"}, {"pressure", "Pa (per unit drive amplitude)"}};
  j["frame"] = "robot base frame";
  j["csv"] = job.output;
  j["recordings"] = job.recordings;
  j["manifest"] = manifest;
  j["config"] = cfg.present ? nlohmann::json(config_path) : nlohmann::json(nullptr);
  j["method"] = job.method;
  j["sample_rate_hz"] = fs_hz;
  j["frequencies_hz"] = freqs;
  j["calibration_pa_per_fs"] = cfg.calibration;
  j["reference_calibration"] = cfg.reference_calibration;
  j["latency_samples"] = cfg.latency_samples;
  if (farina) {
    const auto& s = cfg.sweep;
    j["sweep"] = {{"f1_hz", s.f1_hz}, {"f2_hz", s.f2_hz}, {"duration_requested_s", s.duration_s},
                  {"duration_s", s.actual_duration_s()}, {"rate_L_s", s.rate_s()}, {"samples", s.samples()},
                  {"fade_in_s", s.fade_in_s}, {"fade_out_s", s.fade_out_s}, {"amplitude_fs", s.amplitude},
                  {"synchronized", s.synchronized},
                  {"definition", "x(t) = A w(t) sin(2 pi f1 L (exp(t/L) - 1)), Farina 2000; synchronized: f1 L integer (Novak 2010)"}};
    const auto& o = cfg.farina;
    j["farina"] = {{"ir_pre_s", o.ir_pre_s}, {"ir_length_s", o.ir_length_s}, {"ir_fade_out_s", o.ir_fade_out_s},
                   {"regularisation", o.regularisation}, {"out_of_band", o.out_of_band},
                   {"band_margin_oct", o.band_margin_oct}, {"harmonics", o.harmonics},
                   {"reference", "with a reference channel H = H_mic / H_ref (both deconvolved), else H = H_mic"}};
    j["coherence_definition"] =
        "gamma^2 = |H|^2 / (|H|^2 + N^2), N^2 the power spectrum of a noise-only window of the deconvolution (third-octave "
        "average); with a reference, the product of both channels'; null if the recording has no room for the noise window";
  } else {
    const auto& o = cfg.welch;
    j["welch"] = {{"segment", o.segment_length}, {"overlap", o.overlap}, {"window", "Hann (periodic)"},
                  {"align_delay", o.align_delay}, {"max_delay_s", o.max_delay_s},
                  {"estimator", "H1 = S_xy / S_xx against the reference channel"}};
    j["coherence_definition"] = "gamma^2 = |S_xy|^2 / (S_xx S_yy), Welch averages, linear interpolation between bins";
  }
  j["points"] = points;
  j["rows"] = samples.size();
  j["row_order"] = "point-major: every frequency of a point (manifest order), then the next point";
  j["version"] = version_string();
  write_file_atomic(job.output, acoustics::format_measurements_csv(samples));
  write_file_atomic(acoustics::sidecar_path(job.output), j.dump(2) + "\n");
  return j;
}

}  // namespace metrobot::jobs
