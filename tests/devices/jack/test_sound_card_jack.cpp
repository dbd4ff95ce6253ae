// The sound card against JACK's dummy back-end (issue 13.3): the test starts
// its own jackd (a server name of its own, synchronous mode so that a slow
// machine delays the graph instead of dropping samples), and a loop client
// (tests/support/jack_loopback.cpp) that sends what metrobot plays back to
// its microphone input through a known filter and to its reference input
// unchanged. The transfer function the `soundcard` device measures through
// the campaign runner must be the filter's, evaluated analytically, within
// 0.1 dB and 1 degree from 100 Hz to 10 kHz; a loop with no reference, a
// server that goes away and a server that is not there are each refused
// with the reason; `hardware check` reports the dummy card.
#include <jack/jack.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "jack_loopback_filter.hpp"
#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/devices/hardware_check.hpp"
#include "metrobot/devices/registry.hpp"
#include "metrobot/devices/simulated_driver.hpp"
#include "metrobot/execution/journal.hpp"
#include "metrobot/execution/runner.hpp"
#include "test_util.hpp"

using namespace metrobot;
namespace fs = std::filesystem;

namespace {

constexpr double kFs = 48000;
constexpr int kDelay = 12;  // jack_loopback --delay

pid_t spawn(std::vector<std::string> argv) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(s.data());
    a.push_back(nullptr);
    ::execvp(a[0], a.data());
    ::_exit(127);
  }
  return pid;
}

void end(pid_t& pid) {
  if (pid <= 0) return;
  ::kill(pid, SIGTERM);
  for (int i = 0; i < 300; ++i) {
    if (::waitpid(pid, nullptr, WNOHANG) == pid) {
      pid = -1;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  pid = -1;
}

bool server_answers() {
  jack_status_t status;
  jack_client_t* c = jack_client_open("probe", JackNoStartServer, &status);
  if (!c) return false;
  jack_client_close(c);
  return true;
}

/// jackd -d dummy under a name of its own, and the loop client.
class Jack {
 public:
  Jack() : dir_(testutil::temp_dir("jack")), name_("metrobot-test-" + std::to_string(::getpid())) {
    ::setenv("JACK_DEFAULT_SERVER", name_.c_str(), 1);
    ::setenv("JACK_NO_START_SERVER", "1", 1);
    ::setenv("JACK_NO_AUDIO_RESERVATION", "1", 1);
    jack_set_error_function([](const char*) {});
    jack_set_info_function([](const char*) {});
    jackd_ = spawn({"jackd", "--no-realtime", "-n", name_, "-S", "-t", "10000", "-d", "dummy", "-r", "48000", "-p",
                    "2048", "-C", "2", "-P", "2"});
    for (int i = 0; i < 200 && !server_answers(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ~Jack() {
    end(loop_);
    end(jackd_);
    fs::remove_all(dir_);
  }
  bool up() const { return server_answers(); }
  /// Starts the loop client towards `peer` (the sound card's JACK client).
  void start_loop(const std::string& peer, std::vector<std::string> extra = {}) {
    fs::remove(ready());
    std::vector<std::string> argv = {JACK_LOOPBACK,         "--peer", peer, "--ready-file", ready(), "--delay",
                                     std::to_string(kDelay)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    loop_ = spawn(argv);
  }
  bool wait_loop_connected() const {
    for (int i = 0; i < 500 && !fs::exists(ready()); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return fs::exists(ready());
  }
  void stop_loop() { end(loop_); }
  void stop_server() { end(jackd_); }
  std::string ready() const { return dir_ + "/ready"; }

 private:
  std::string dir_, name_;
  pid_t jackd_ = -1, loop_ = -1;
};

nlohmann::json card_section(const std::string& client) {
  return {{"type", "soundcard"},
          {"host_api", "jack"},
          {"jack_client_name", client},
          {"frequencies",
           "100,125,160,200,250,315,400,500,630,800,1000,1250,1600,2000,2500,3150,4000,5000,6300,"
           "8000,10000"},
          {"sweep", {{"f1", 50}, {"f2", 20000}, {"duration", 1.5}, {"amplitude", 0.5}}},
          {"settle_time_s", 0}};
}

std::unique_ptr<exec::MeasurementDevice> card(const std::string& client) {
  dev::DeviceConfig c;
  c.section = card_section(client);
  c.source = "soundcard.yaml";
  return dev::make_device(dev::DeviceType::SoundCard, c);
}

/// Largest level (dB) and phase (degrees) error of a waypoint's file against the filter.
std::pair<double, double> filter_error(const std::string& csv_path) {
  testutil::LoopFilter f;
  f.design(kFs);
  double db = 0, deg = 0;
  for (const auto& s : acoustics::read_measurements_csv(csv_path)) {
    const std::complex<double> truth =
        f.response(s.frequency_hz, kFs) * std::polar(1.0, -2 * M_PI * s.frequency_hz * kDelay / kFs);
    const std::complex<double> ratio = s.pressure_pa / truth;
    db = std::max(db, std::abs(20 * std::log10(std::abs(ratio))));
    deg = std::max(deg, std::abs(std::arg(ratio)) * 180 / M_PI);
  }
  return {db, deg};
}

Eigen::VectorXd home() { return testutil::home(); }

}  // namespace

// First: a server that went away in another test of this process leaves
// PortAudio as it was (sound_card.cpp close_stream).
TEST(SoundCardJack, NoServerIsAnInputErrorNamingTheHostApi) {
  ::setenv("JACK_DEFAULT_SERVER", "metrobot-test-absent", 1);
  ::setenv("JACK_NO_START_SERVER", "1", 1);
  try {
    card("mb-absent");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "soundcard.yaml");
    EXPECT_EQ(e.field(), "device.host_api");
    EXPECT_NE(std::string(e.what()).find("jack"), std::string::npos) << e.what();
  }
}

TEST(SoundCardJack, CampaignMeasuresTheLoopsFilter) {
  Jack jack;
  ASSERT_TRUE(jack.up()) << "jackd -d dummy did not start";
  auto device = card("mb-campaign");
  jack.start_loop("mb-campaign");
  ASSERT_TRUE(jack.wait_loop_connected());
  // JACK reports the graph's reordering as an xrun, which the card takes
  // for a dropout: let the new graph run a few periods first.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  const std::string dir = testutil::temp_dir("soundcard-campaign");
  dev::SimulatedDriverOptions fast;
  fast.time_scale = 0.01;
  dev::SimulatedDriver driver(testutil::panda(), home(), fast);
  exec::Journal journal(dir);
  journal.append("started", -1);
  std::vector<exec::CampaignWaypoint> wps;
  Eigen::VectorXd prev = home();
  for (int i = 0; i < 3; ++i) {
    exec::CampaignWaypoint w;
    w.id = i;
    w.reachable = true;
    w.q = home();
    w.q[0] += 0.1 * (i + 1);
    w.path = {prev, w.q};
    prev = w.q;
    wps.push_back(w);
  }
  exec::ExecutionOptions options;
  options.measure_retries = 4;  // a dropout on a loaded machine is retried, as on a real card
  const exec::RunSummary s = exec::run_waypoints(wps, driver, *device, journal, options, {"jack", dir, nullptr, {}});
  EXPECT_EQ(s.measured, 3);
  EXPECT_EQ(s.failed, 0);
  for (int i = 0; i < 3; ++i) {
    const std::string csv = dir + "/data/wp_0000" + std::to_string(i) + ".csv";
    ASSERT_TRUE(fs::exists(csv));
    EXPECT_TRUE(fs::exists(dir + "/data/wp_0000" + std::to_string(i) + ".wav"));
    const auto [db, deg] = filter_error(csv);
    std::printf("waypoint %d: largest error %.4f dB, %.4f deg (100 Hz - 10 kHz)\n", i, db, deg);
    EXPECT_LT(db, 0.1);
    EXPECT_LT(deg, 1.0);
  }
  fs::remove_all(dir);
}

// `hardware check` on the dummy back-end: ready with what PortAudio reports
// of the server's card (2 in, 2 out, 48 kHz) while the stream runs; a rate
// the server does not run or a channel it does not have is not ready naming
// the key.
TEST(SoundCardJack, HardwareCheckReportsTheDummyCard) {
  Jack jack;
  ASSERT_TRUE(jack.up());
  dev::DeviceConfig c;
  c.section = {{"host_api", "jack"}, {"frequencies", "1000"}, {"jack_client_name", "mb-hwcheck"}};
  c.source = "soundcard.yaml";
  dev::HardwareStatus s = dev::check_device_hardware(dev::DeviceType::SoundCard, c);
  EXPECT_TRUE(s.ready) << s.verdict;
  EXPECT_EQ(s.name, "system (JACK Audio Connection Kit)");
  EXPECT_EQ(s.verdict.rfind("ready: system (JACK Audio Connection Kit), 2 in / 2 out, 48000 Hz, latency in ", 0), 0u)
      << s.verdict;
  EXPECT_EQ(s.details["card"]["max_input_channels"], 2);
  EXPECT_EQ(s.details["card"]["max_output_channels"], 2);
  EXPECT_DOUBLE_EQ(s.details["card"]["default_sample_rate_hz"].get<double>(), 48000);
  EXPECT_GE(s.details["periods"].get<long>(), 2);
  const auto devices = s.details["portaudio_devices"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(devices.begin(), devices.end(), "JACK Audio Connection Kit: system (in 2, out 2)"), devices.end())
      << s.details.dump();

  c.section["sample_rate"] = 44100;
  s = dev::check_device_hardware(dev::DeviceType::SoundCard, c);
  EXPECT_FALSE(s.ready);
  EXPECT_EQ(s.verdict.rfind("not ready: device.sample_rate: system (JACK Audio Connection Kit) cannot run", 0), 0u)
      << s.verdict;
  c.section["sample_rate"] = 48000;
  c.section["reference_channel"] = 3;
  s = dev::check_device_hardware(dev::DeviceType::SoundCard, c);
  EXPECT_FALSE(s.ready);
  EXPECT_NE(s.verdict.find("device.reference_channel: system (JACK Audio Connection Kit) has 2 inputs"),
            std::string::npos)
      << s.verdict;
}

TEST(SoundCardJack, NoReferenceAndAServerThatGoesAwayAreFailedMeasurements) {
  Jack jack;
  ASSERT_TRUE(jack.up());
  auto device = card("mb-faults");
  const std::string dir = testutil::temp_dir("soundcard-faults");
  fs::create_directories(dir);
  exec::MeasurementRequest req;
  req.data_dir = dir;
  req.waypoint_id = 0;
  // No loop: the reference hears the dummy back-end's silence. Refused before the arm would move...
  // (A dropout on a loaded machine is a refusal of its own, and a right one;
  // this test is about another, so a sweep with dropouts is tried again.)
  std::string why;
  for (int attempt = 0; attempt < 4; ++attempt) {
    why.clear();
    EXPECT_FALSE(device->check_ready(&why));
    if (why.find("(dropouts)") == std::string::npos) break;
  }
  EXPECT_NE(why.find("a test sweep before the first move"), std::string::npos) << why;
  EXPECT_NE(why.find("no loop-back on the reference channel"), std::string::npos) << why;
  // ... and a failed measurement when it happens during the campaign.
  exec::MeasurementReply r;
  for (int attempt = 0; attempt < 4; ++attempt) {
    r = device->measure(req);
    if (r.message.find("(dropouts)") == std::string::npos) break;
  }
  EXPECT_EQ(r.status, exec::MeasureStatus::Failed);
  EXPECT_NE(r.message.find("no loop-back on the reference channel"), std::string::npos) << r.message;
  EXPECT_TRUE(fs::is_empty(dir));
  // The server goes away: the stream stops, and the measurement says so.
  jack.stop_server();
  r = device->measure(req);
  EXPECT_EQ(r.status, exec::MeasureStatus::Lost);  // the runner pauses the campaign
  EXPECT_TRUE(r.message.find("stopped delivering frames") != std::string::npos ||
              r.message.find("not running") != std::string::npos)
      << r.message;
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}
