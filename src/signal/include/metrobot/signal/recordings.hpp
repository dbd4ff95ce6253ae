#pragma once
// A directory of microphone recordings (docs/RECORDINGS.md): the manifest
// recordings.csv, the configuration recordings.yaml (declared once in
// RecordingsConfig::serialize, core/config_archive.hpp) and the transfer
// function of one point from its deconvolved sweep (Farina) or Welch H1.
// Convention: p(t) = Re{P e^{+i omega t}}, P from X(f) = sum x[n] e^{-i 2 pi f n / fs}
// with the time origin at the start of the excitation, so a propagation delay
// r / c appears as e^{-i k r}. Units m, Hz, s, full scale (FS).
#include <cmath>
#include <string>
#include <vector>

#include "metrobot/signal/deconvolution.hpp"
#include "metrobot/signal/sweep.hpp"
#include "metrobot/signal/welch.hpp"

namespace metrobot::signal {

/// One row of recordings.csv.
struct RecordingPoint {
  int line = 0;                           ///< in the manifest
  double x = 0, y = 0, z = 0;             ///< microphone position, m, robot base frame
  std::string file, file_path;            ///< as written; resolved against the directory
  int channel = 1;                        ///< 1-based
  std::string reference, reference_path;  ///< loop-back reference (may be empty)
  int reference_channel = 1;
  double calibration = NAN;  ///< Pa per FS; NaN: recordings.yaml's
};
/// Parses the manifest text (header x,y,z,file[,channel][,reference][,reference_channel][,calibration];
/// `#` and blank lines ignored); relative file names resolve against `dir`.
/// InputError naming `path`, the line and the column on bad input.
std::vector<RecordingPoint> parse_recordings_manifest(const std::string& text, const std::string& dir,
                                                      const std::string& path);

/// recordings.yaml. Every key optional (the defaults are the libraries');
/// `sweep` (f1, f2, duration required inside it) for the Farina method.
struct RecordingsConfig {
  double sample_rate_hz = 0;           ///< 0: the first file's
  double calibration = 1.0;            ///< Pa per FS of the microphone channel
  double reference_calibration = 1.0;  ///< FS of the reference per FS of the drive signal
  long latency_samples = 0;            ///< dropped from the start of every recording
  std::string frequencies;             ///< Hz list ("100,1000" or "100:100:10000"; a YAML list is joined with commas)
  bool has_sweep = false;              ///< the file has a sweep section
  SweepParams sweep;
  DeconvolutionOptions farina;
  WelchOptions welch;

  template <class A>
  void serialize(A& a) {
    a("sample_rate", sample_rate_hz, "Hz; every file must have it (0: the first file's rate)");
    a("calibration", calibration, "Pa per full scale of the microphone channel");
    a("reference_calibration", reference_calibration, "full scale of the reference per full scale of the drive");
    a("latency_samples", latency_samples, "samples dropped from the start of every recording");
    a("frequencies", frequencies, "Hz: a list or \"100:100:10000\"");
    a.section("sweep", [&] { sweep_keys(a, sweep); });  // f1, f2 and duration required (check_recordings)
    a.section("farina", [&] {
      a("ir_pre", farina.ir_pre_s, "window before t = 0, s");
      a("ir_length", farina.ir_length_s, "window after t = 0, s");
      a("ir_fade_out", farina.ir_fade_out_s, "half-Hann fall at the window end, s");
      a("regularisation", farina.regularisation, "in-band regularisation relative to max |X|^2");
      a("harmonics", farina.harmonics, "highest harmonic order separated");
    });
    a.section("welch", [&] {
      a("segment", welch.segment_length, "samples per Hann segment");
      a("overlap", welch.overlap, "segment overlap fraction");
      a("align_delay", welch.align_delay, "remove the bulk delay before averaging");
      a("max_delay", welch.max_delay_s, "largest delay searched, s");
    });
  }
};

/// One point's transfer function at the requested frequencies.
struct PointTransfer {
  SignalStatus status = SignalStatus::Ok;
  bool reference_failed = false;  ///< the status is the reference channel's
  std::vector<cd> response;       ///< H (FS / FS), calibration not applied
  std::vector<double> coherence;  ///< gamma^2; NaN where not defined
  // farina
  double peak_time_s = NAN, reference_peak_time_s = NAN;
  struct Harmonic {
    int order = 0;
    double advance_s = 0, frequency_hz = 0, level_db_re_linear = 0;
  };
  std::vector<Harmonic>
      harmonics;  ///< each harmonic's level at min(k sqrt(f1 f2), f2) re the linear response at sqrt(f1 f2)
  // welch
  int delay_samples = 0, segments = 0;
};
/// Farina: H = H_mic, or H_mic / H_ref with a reference (both deconvolved);
/// coherence the product of both channels'. `reference` may be null.
PointTransfer farina_transfer(const DeconvolutionResult& microphone, const DeconvolutionResult* reference,
                              const SweepParams& sweep, const std::vector<double>& frequencies_hz);
/// Welch H1 = S_xy / S_xx of the microphone y against the reference x.
PointTransfer welch_transfer(const WelchResult& w, const std::vector<double>& frequencies_hz);

/// What one run of the transfer processing uses (recordings.yaml merged with
/// the command line by the caller).
struct TransferRun {
  bool farina = true;       ///< else Welch H1
  RecordingsConfig config;  ///< sweep.sample_rate_hz is set from the files by check_recordings()
  std::vector<double> frequencies_hz;
  std::string manifest, config_path;  ///< names in errors
  bool config_present = false;        ///< recordings.yaml exists (messages)
  std::string frequency_field;        ///< names the frequency list in errors (a flag, a key, a default)
};
/// Every audio header before any processing: existence, channels, one sample
/// rate (recordings.yaml's or the first file's), length; then the method's
/// parameters against them (farina: the sweep section, validated at that
/// rate, frequencies in [f1, f2]; welch: its options, frequencies below
/// Nyquist). Returns the sample rate. InputError naming the manifest and
/// line, the audio file, or recordings.yaml and the key.
double check_recordings(const std::vector<RecordingPoint>& points, TransferRun& run);

/// One point processed: its calibration and transfer function, and the
/// pressure P = calibration * H at every frequency (Pa).
struct TransferredPoint {
  RecordingPoint row;
  double calibration_pa_per_fs = 1;  ///< the row's or recordings.yaml's, over reference_calibration with a reference
  PointTransfer transfer;
  std::vector<cd> pressure_pa;
};
/// Every point in manifest order, one recording in memory at a time
/// (latency dropped, checked for NaN, clipping and silence); the sweep's
/// inverse is computed once per recording length. InputError naming the
/// file on a recording that cannot be processed. Shows progress.
std::vector<TransferredPoint> transfer_recordings(const std::vector<RecordingPoint>& points, const TransferRun& run,
                                                  double sample_rate_hz);

}  // namespace metrobot::signal
