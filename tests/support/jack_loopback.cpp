// A JACK client standing in for a sound card's analogue loop (issue 13.3
// tests): whatever the client `--peer` plays on its output `--peer-out`
// comes back on two of its inputs,
//   --peer-mic: through a known filter (a peaking biquad, a first-order
//               low-pass, a whole-sample delay and a gain: the "room"),
//   --peer-ref: unchanged (the loop-back cable),
// both with seeded Gaussian noise (`--noise` FS rms, `--seed`), so the
// measured transfer function H_mic / H_ref must be the filter's. It makes
// the connections itself as soon as the peer's ports exist (and removes
// the peer's connections to the physical capture ports, which carry the
// dummy back-end's silence), writes "connected" to `--ready-file` once
// done, and runs until SIGTERM. The filter's coefficients are the ones
// the test evaluates analytically: tests/devices/jack/test_sound_card_jack.cpp.
//   jack_loopback --peer metrobot [--name loop] [--peer-out 1] [--peer-mic 1] [--peer-ref 2]
//                 [--gain 0.5] [--delay 12] [--noise 1e-5] [--seed 7] [--ready-file F]
#include <jack/jack.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "jack_loopback_filter.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Loop {
  jack_port_t *in = nullptr, *out_mic = nullptr, *out_ref = nullptr;
  testutil::LoopFilter filter;
  std::vector<float> delay_line;
  size_t delay_pos = 0;
  double noise = 0;
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
};

int process(jack_nframes_t n, void* arg) {
  Loop& l = *static_cast<Loop*>(arg);
  const auto* x = static_cast<const float*>(jack_port_get_buffer(l.in, n));
  auto* mic = static_cast<float*>(jack_port_get_buffer(l.out_mic, n));
  auto* ref = static_cast<float*>(jack_port_get_buffer(l.out_ref, n));
  for (jack_nframes_t i = 0; i < n; ++i) {
    const double y = l.filter.step(x[i]);
    // whole-sample delay of the filtered signal
    float delayed = static_cast<float>(y);
    if (!l.delay_line.empty()) {
      delayed = l.delay_line[l.delay_pos];
      l.delay_line[l.delay_pos] = static_cast<float>(y);
      l.delay_pos = (l.delay_pos + 1) % l.delay_line.size();
    }
    mic[i] = static_cast<float>(delayed + l.noise * l.normal(l.rng));
    ref[i] = static_cast<float>(x[i] + l.noise * l.normal(l.rng));
  }
  return 0;
}

std::string arg_value(int argc, char** argv, const char* key, const std::string& fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], key) == 0) return argv[i + 1];
  return fallback;
}

bool connected(jack_client_t* c, const std::string& a, const std::string& b) {
  jack_port_t* p = jack_port_by_name(c, a.c_str());
  return p && jack_port_connected_to(p, b.c_str());
}

/// Makes the loop's connections once the peer's ports exist; true when all are made.
bool wire(jack_client_t* c, const std::string& name, const std::string& peer, int out, int mic, int ref) {
  // PortAudio's JACK ports count from 0: channel k is in_{k-1} / out_{k-1}.
  const std::string peer_out = peer + ":out_" + std::to_string(out - 1);
  const std::string peer_mic = peer + ":in_" + std::to_string(mic - 1);
  const std::string peer_ref = peer + ":in_" + std::to_string(ref - 1);
  if (!jack_port_by_name(c, peer_out.c_str()) || !jack_port_by_name(c, peer_mic.c_str()) ||
      !jack_port_by_name(c, peer_ref.c_str()))
    return false;
  const std::pair<std::string, std::string> links[] = {
      {peer_out, name + ":in"}, {name + ":mic", peer_mic}, {name + ":ref", peer_ref}};
  for (const auto& [a, b] : links)
    if (!connected(c, a, b)) jack_connect(c, a.c_str(), b.c_str());
  // The peer's own connections to the physical ports carry silence; remove them.
  for (const std::string& p : {peer_mic, peer_ref}) {
    jack_port_t* port = jack_port_by_name(c, p.c_str());
    if (const char** others = jack_port_get_all_connections(c, port)) {
      for (const char** o = others; *o; ++o)
        if (std::strncmp(*o, "system:", 7) == 0) jack_disconnect(c, *o, p.c_str());
      jack_free(others);
    }
  }
  for (const auto& [a, b] : links)
    if (!connected(c, a, b)) return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  const std::string name = arg_value(argc, argv, "--name", "loop");
  const std::string peer = arg_value(argc, argv, "--peer", "metrobot");
  const std::string ready = arg_value(argc, argv, "--ready-file", "");
  const int peer_out = std::stoi(arg_value(argc, argv, "--peer-out", "1"));
  const int peer_mic = std::stoi(arg_value(argc, argv, "--peer-mic", "1"));
  const int peer_ref = std::stoi(arg_value(argc, argv, "--peer-ref", "2"));
  Loop loop;
  loop.filter.gain = std::stod(arg_value(argc, argv, "--gain", "0.5"));
  loop.delay_line.assign(std::stoul(arg_value(argc, argv, "--delay", "12")), 0.0f);
  loop.noise = std::stod(arg_value(argc, argv, "--noise", "1e-5"));
  loop.rng.seed(std::stoull(arg_value(argc, argv, "--seed", "7")));

  jack_set_error_function([](const char*) {});  // ports the peer has not registered yet are expected
  jack_client_t* client = nullptr;
  for (int attempt = 0; attempt < 200 && !client && !g_stop; ++attempt) {  // the server may still be starting
    jack_status_t status;
    client = jack_client_open(name.c_str(), JackNoStartServer, &status);
    if (!client) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!client) {
    std::fprintf(stderr, "jack_loopback: no JACK server\n");
    return 1;
  }
  loop.filter.design(static_cast<double>(jack_get_sample_rate(client)));
  loop.in = jack_port_register(client, "in", JACK_DEFAULT_AUDIO_TYPE, JackPortIsInput, 0);
  loop.out_mic = jack_port_register(client, "mic", JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0);
  loop.out_ref = jack_port_register(client, "ref", JACK_DEFAULT_AUDIO_TYPE, JackPortIsOutput, 0);
  jack_set_process_callback(client, &process, &loop);
  if (jack_activate(client) != 0) {
    std::fprintf(stderr, "jack_loopback: cannot activate\n");
    return 1;
  }
  bool announced = false;
  while (!g_stop) {
    const bool ok = wire(client, name, peer, peer_out, peer_mic, peer_ref);
    if (ok && !announced && !ready.empty()) {
      std::ofstream(ready + ".tmp") << "connected\n";
      std::rename((ready + ".tmp").c_str(), ready.c_str());
      announced = true;
    }
    if (!ok) announced = false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  jack_deactivate(client);
  jack_client_close(client);
  return 0;
}
