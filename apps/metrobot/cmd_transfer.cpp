// `metrobot acoustic transfer`: recordings (WAV + manifest) -> complex
// pressure per frequency (see commands.hpp, docs/RECORDINGS.md).
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include <fmt/format.h>

#include "metrobot/jobs/acoustic_transfer.hpp"
#include "metrobot/signal/deconvolution.hpp"
#include "metrobot/signal/welch.hpp"

using namespace metrobot;

std::vector<CommandHook> add_transfer_commands(CLI::App& app) {
  CLI::App* ac = app.get_subcommand("acoustic");
  auto job = std::make_shared<jobs::AcousticTransferJob>();
  auto* tr = ac->add_subcommand("transfer",
                                "transfer functions from recordings: Farina sweep deconvolution or Welch H1 -> CSV "
                                "x,y,z,frequency,re,im (Pa) + coherence in the .json");
  tr->add_option("--recordings", job->recordings, "directory with recordings.csv and recordings.yaml (docs/RECORDINGS.md)")
      ->required();
  tr->add_option("--output", job->output, "CSV x,y,z,frequency,re,im (m, Hz, Pa; + .json sidecar)")->required();
  tr->add_option("--method", job->method, "farina (sweep deconvolution, harmonics separated) | welch (H1 vs reference)")
      ->capture_default_str();
  tr->add_option("--frequencies", job->frequencies,
                 "Hz: 500,1000 or 100:100:10000 (default: recordings.yaml frequencies, else 100:100:10000)");
  // Defaults shown are the library's (recordings.yaml may change them).
  const signal::DeconvolutionOptions d;
  const signal::WelchOptions w;
  tr->add_option("--ir-pre", job->ir_pre_s, fmt::format("farina: window before t = 0, s (default {})", d.ir_pre_s));
  tr->add_option("--ir-length", job->ir_length_s, fmt::format("farina: window after t = 0, s (default {})", d.ir_length_s));
  tr->add_option("--ir-fade-out", job->ir_fade_out_s,
                 fmt::format("farina: half-Hann fall at the window end, s (default {})", d.ir_fade_out_s));
  tr->add_option("--regularisation", job->regularisation,
                 fmt::format("farina: in-band regularisation relative to max |X|^2 (default {})", d.regularisation));
  tr->add_option("--harmonics", job->harmonics,
                 fmt::format("farina: highest harmonic order separated (default {})", d.harmonics));
  tr->add_option("--segment", job->segment, fmt::format("welch: segment length, samples (default {})", w.segment_length));
  tr->add_option("--overlap", job->overlap, fmt::format("welch: segment overlap fraction (default {})", w.overlap));
  tr->add_option("--align-delay", job->align_delay,
                 fmt::format("welch: true | false, remove the bulk delay before averaging (default {})", w.align_delay));
  CommandHook h;
  h.command = tr;
  h.run = [job]() {
    const auto j = jobs::run_acoustic_transfer(*job);
    double cmin = 1.0;
    bool any = false;
    for (const auto& p : j["points"])
      for (const auto& c : p["coherence"])
        if (c.is_number()) {
          cmin = std::min(cmin, c.get<double>());
          any = true;
        }
    std::printf("%s: %zu points x %zu frequencies = %zu rows at %g Hz", j["method"].get<std::string>().c_str(),
                j["points"].size(), j["frequencies_hz"].size(), j["rows"].get<size_t>(),
                j["sample_rate_hz"].get<double>());
    if (any) std::printf(", lowest coherence %.4f", cmin);
    std::printf("; wrote %s and its .json\n", job->output.c_str());
    return 0;
  };
  return {h};
}
