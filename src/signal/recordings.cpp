// recordings.csv, and the transfer function of one point.
#include "metrobot/signal/recordings.hpp"

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "metrobot/core/error.hpp"
#include "metrobot/core/progress.hpp"
#include "metrobot/core/strings.hpp"
#include "metrobot/signal/audio_io.hpp"

namespace metrobot::signal {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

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
  if (v < 1 || v != std::floor(v) || v > 1024)
    throw InputError(path, line, field, "expected a channel number 1, 2, ...", text);
  return static_cast<int>(v);
}

std::string resolve(const std::string& dir, const std::string& name) {
  const fs::path p(name);
  return p.is_absolute() ? p.string() : (fs::path(dir) / p).string();
}

RecordingPoint parse_row(const std::vector<std::string>& cells, const std::map<std::string, size_t>& col,
                         const std::string& dir, const std::string& path, int line) {
  auto cell = [&](const char* name) -> std::string { return col.count(name) ? cells[col.at(name)] : std::string(); };
  RecordingPoint r;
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
  return r;
}

}  // namespace

std::vector<RecordingPoint> parse_recordings_manifest(const std::string& text, const std::string& dir,
                                                      const std::string& path) {
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  std::vector<std::string> header;
  std::map<std::string, size_t> col;
  std::vector<RecordingPoint> rows;
  static const std::set<std::string> known = {
      "x", "y", "z", "file", "channel", "reference", "reference_channel", "calibration"};
  while (std::getline(in, raw)) {
    ++line;
    const std::string s = trim(raw);
    if (s.empty() || s[0] == '#') continue;
    const auto cells = split(s);
    if (header.empty()) {
      header = cells;
      for (size_t i = 0; i < header.size(); ++i) {
        if (!known.count(header[i]))
          throw InputError(path, line, header[i],
                           "unknown column (known: x,y,z,file,channel,reference,reference_channel,calibration)");
        if (col.count(header[i])) throw InputError(path, line, header[i], "duplicate column");
        col[header[i]] = i;
      }
      for (const char* req : {"x", "y", "z", "file"})
        if (!col.count(req)) throw InputError(path, line, req, "missing column (required: x,y,z,file)");
      continue;
    }
    if (cells.size() != header.size())
      throw InputError(path, line, "", fmt::format("expected {} cells, found {}", header.size(), cells.size()));
    rows.push_back(parse_row(cells, col, dir, path, line));
  }
  if (header.empty()) throw InputError(path, 0, "", "empty manifest (expected a header x,y,z,file,...)");
  if (rows.empty()) throw InputError(path, 0, "", "no measurement rows");
  return rows;
}

PointTransfer farina_transfer(const DeconvolutionResult& d, const DeconvolutionResult* ref, const SweepParams& sweep,
                              const std::vector<double>& freqs) {
  PointTransfer t;
  t.status = d.status;
  if (d.status != SignalStatus::Ok) return t;
  if (ref) {
    t.reference_peak_time_s = ref->linear.peak_time_s();
    if (ref->status != SignalStatus::Ok) {
      t.status = ref->status;
      t.reference_failed = true;
      return t;
    }
  }
  t.response.resize(freqs.size());
  t.coherence.assign(freqs.size(), NAN);
  for (size_t k = 0; k < freqs.size(); ++k) {
    t.response[k] = d.linear.response(freqs[k]);
    t.coherence[k] = d.coherence(freqs[k]);
    if (ref) {
      const cd hr = ref->linear.response(freqs[k]);
      t.response[k] = std::abs(hr) > 0 ? t.response[k] / hr : cd(NAN, NAN);
      t.coherence[k] *= ref->coherence(freqs[k]);
    }
  }
  t.peak_time_s = d.linear.peak_time_s();
  const double fc = std::sqrt(sweep.f1_hz * sweep.f2_hz);
  const double lin = std::abs(d.linear.response(fc));
  for (const auto& hk : d.harmonics) {
    const double fk = std::min(fc * hk.order, sweep.f2_hz);
    t.harmonics.push_back({hk.order, -hk.origin_s, fk, 20.0 * std::log10(std::abs(hk.response(fk)) / lin + 1e-300)});
  }
  return t;
}

PointTransfer welch_transfer(const WelchResult& w, const std::vector<double>& freqs) {
  PointTransfer t;
  t.status = w.status;
  if (w.status != SignalStatus::Ok) return t;
  t.response.resize(freqs.size());
  t.coherence.assign(freqs.size(), NAN);
  for (size_t k = 0; k < freqs.size(); ++k) {
    t.response[k] = w.response(freqs[k]);
    t.coherence[k] = w.coherence(freqs[k]);
  }
  t.delay_samples = w.delay_samples;
  t.segments = w.segments;
  return t;
}

namespace {

/// The method's parameters against the recordings' sample rate.
void check_method(TransferRun& t, double fs_hz) {
  RecordingsConfig& c = t.config;
  if (t.farina) {
    if (!c.has_sweep)
      throw InputError(t.config_path, 0, "sweep",
                       t.config_present ? "missing section (method farina needs the sweep parameters)"
                                        : "file not found (method farina needs the sweep parameters)");
    c.sweep.sample_rate_hz = fs_hz;
    c.sweep.validate(t.config_path, "sweep.");
    c.farina.validate(c.sweep, t.config_path, "farina.");
    for (double f : t.frequencies_hz)
      if (f < c.sweep.f1_hz || f > c.sweep.f2_hz)
        throw InputError("", 0, t.frequency_field,
                         fmt::format("outside the sweep band [{}, {}] Hz", c.sweep.f1_hz, c.sweep.f2_hz),
                         fmt::format("{}", f));
  } else {
    c.welch.validate(t.config_path, "welch.");
    for (double f : t.frequencies_hz)
      if (!(f < 0.5 * fs_hz))
        throw InputError("", 0, t.frequency_field, fmt::format("at or above the Nyquist frequency {} Hz", 0.5 * fs_hz),
                         fmt::format("{}", f));
  }
}

}  // namespace

double check_recordings(const std::vector<RecordingPoint>& rows, TransferRun& t) {
  const std::string& manifest = t.manifest;
  std::map<std::string, AudioInfo> infos;
  std::error_code ec;
  double fs_hz = t.config.sample_rate_hz;
  std::string fs_source = fs_hz > 0 ? t.config_path + " sample_rate" : std::string();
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
  };
  for (const auto& r : rows) {
    probe(r.file_path, r.file, r.line, "file", r.channel, "channel");
    if (!r.reference.empty())
      probe(r.reference_path, r.reference, r.line, "reference", r.reference_channel, "reference_channel");
    else if (!t.farina)
      throw InputError(manifest, r.line, "reference",
                       "method welch needs a loop-back reference channel for every point");
  }
  check_method(t, fs_hz);
  const RecordingsConfig& c = t.config;
  const long needed = t.farina ? static_cast<long>(c.sweep.samples()) + c.latency_samples
                               : static_cast<long>(c.welch.segment_length) + c.latency_samples;
  for (const auto& r : rows)
    for (const std::string* p : {&r.file_path, &r.reference_path})
      if (!p->empty() && infos[*p].frames < needed)
        throw InputError(
            *p, 0, "frames",
            t.farina ? fmt::format("the recording is shorter than the sweep plus latency ({} samples)", needed)
                     : fmt::format("the recording is shorter than one Welch segment plus latency ({} samples)", needed),
            fmt::format("{} frames", infos[*p].frames));
  return fs_hz;
}

std::vector<TransferredPoint> transfer_recordings(const std::vector<RecordingPoint>& rows, const TransferRun& t,
                                                  double fs_hz) {
  const RecordingsConfig& cfg = t.config;
  auto load = [&](const std::string& path, int channel) {
    AudioData a = read_audio(path);
    std::vector<double> x = std::move(a.channels[static_cast<size_t>(channel - 1)]);
    check_recording(x, path, channel);
    x.erase(x.begin(), x.begin() + std::min<long>(cfg.latency_samples, static_cast<long>(x.size())));
    return x;
  };
  // The sweep's regularised inverse, rebuilt only when a recording length changes.
  std::unique_ptr<SweepDeconvolver> deconvolver;
  auto deconvolve = [&](const std::vector<double>& rec) {
    if (!deconvolver || deconvolver->recording_length() != rec.size())
      deconvolver = std::make_unique<SweepDeconvolver>(cfg.sweep, cfg.farina, rec.size());
    return deconvolver->deconvolve(rec);
  };
  std::vector<TransferredPoint> out;
  Progress progress("acoustic transfer", static_cast<long>(rows.size()));
  for (const RecordingPoint& r : rows) {
    TransferredPoint pt;
    pt.row = r;
    pt.calibration_pa_per_fs = (std::isfinite(r.calibration) ? r.calibration : cfg.calibration) /
                               (r.reference.empty() ? 1.0 : cfg.reference_calibration);
    const std::vector<double> y = load(r.file_path, r.channel);
    PointTransfer& tr = pt.transfer;
    if (t.farina) {
      const DeconvolutionResult d = deconvolve(y);
      DeconvolutionResult dref;
      if (d.status == SignalStatus::Ok && !r.reference.empty())
        dref = deconvolve(load(r.reference_path, r.reference_channel));
      tr = farina_transfer(d, r.reference.empty() ? nullptr : &dref, cfg.sweep, t.frequencies_hz);
      if (tr.status != SignalStatus::Ok)
        throw InputError(tr.reference_failed ? r.reference_path : r.file_path, 0, "samples",
                         std::string("cannot deconvolve: ") + to_string(tr.status));
    } else {
      tr = welch_transfer(welch_h1(load(r.reference_path, r.reference_channel), y, fs_hz, cfg.welch), t.frequencies_hz);
      if (tr.status != SignalStatus::Ok)
        throw InputError(r.file_path, 0, "samples", std::string("cannot estimate H1: ") + to_string(tr.status));
    }
    for (size_t k = 0; k < t.frequencies_hz.size(); ++k) {
      const cd p = pt.calibration_pa_per_fs * tr.response[k];
      if (!std::isfinite(p.real()) || !std::isfinite(p.imag()))
        throw InputError(t.manifest, r.line, "file",
                         fmt::format("no finite transfer function at {} Hz", t.frequencies_hz[k]), r.file);
      pt.pressure_pa.push_back(p);
    }
    out.push_back(std::move(pt));
    progress.update(static_cast<long>(out.size()));
  }
  progress.finish();
  return out;
}

}  // namespace metrobot::signal
