#pragma once
// `metrobot acoustic transfer`: microphone recordings (WAV) -> complex
// pressure per frequency, the measurement CSV that `acoustic predict` reads.
//
// Input directory (docs/RECORDINGS.md): recordings.csv (one row per
// measurement point: x,y,z,file[,channel][,reference][,reference_channel]
// [,calibration]) and recordings.yaml (sweep, calibration, latency, method
// options). Output: CSV x,y,z,frequency,re,im (m, Hz, Pa), point-major in
// manifest order, and a JSON sidecar with the coherence of every point and
// frequency, the method and every parameter used.
// Convention: p(t) = Re{P e^{+i omega t}}, P from X(f) = sum x[n] e^{-i 2 pi f n / fs}
// with the time origin at the start of the excitation, so a propagation delay
// r / c appears as e^{-i k r} (outgoing monopole e^{-ikr}/(4 pi r)).
#include <string>

#include "metrobot/pipelines/acoustic_summaries.hpp"

namespace metrobot::jobs {

struct AcousticTransferJob {
  std::string recordings;         ///< DIR holding recordings.csv and recordings.yaml
  std::string output;             ///< CSV x,y,z,frequency,re,im; JSON sidecar beside it
  std::string method = "farina";  ///< farina | welch
  std::string frequencies;        ///< Hz list; empty: recordings.yaml `frequencies`, else 100:100:10000
  // Overrides of recordings.yaml (negative / empty: the file's value, else the library default).
  double ir_pre_s = -1, ir_length_s = -1, ir_fade_out_s = -1, regularisation = -1;
  int harmonics = -1;
  int segment = -1;
  double overlap = -1;
  std::string align_delay;  ///< "", "true" or "false"
};

/// Validates the manifest, the configuration and every audio header before
/// any processing; processes the points; writes CSV and sidecar (atomically)
/// only when everything succeeded. InputError (file, line, field, value) on
/// bad input, so nothing is written. Returns the sidecar content.
pipelines::TransferSummary run_acoustic_transfer(const AcousticTransferJob& job);

}  // namespace metrobot::jobs
