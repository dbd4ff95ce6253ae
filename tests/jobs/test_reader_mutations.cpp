// Issue 10.9: "fuzz every file reader". A seeded mutation test over valid
// files of every non-YAML format metrobot reads (the YAML readers have their
// own, tests/execution/test_yaml_mutations.cpp): CSV tables, acoustic
// measurement CSVs, calibration measurement CSVs, hand-eye pose CSVs, Gmsh /
// PLY / Medit meshes, WAV recordings, markers YAML and URDF. Every mutated input must be read or
// refused with an InputError (the CLI's exit 2), never another exception.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "metrobot/acoustics/measurement_io.hpp"
#include "metrobot/acoustics/mesh.hpp"
#include "metrobot/calibration/measurements.hpp"
#include "metrobot/core/csv.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/core/yaml_util.hpp"
#include "metrobot/handeye/pose_io.hpp"
#include "metrobot/robot/robot_model.hpp"
#include "metrobot/signal/audio_io.hpp"

using namespace metrobot;
namespace fs = std::filesystem;

namespace {
constexpr unsigned kSeed = 20261217;

/// One seeded mutation of a text file: a token replaced by a hostile value,
/// a line deleted, duplicated or swapped, the file truncated, bytes inserted.
std::string mutate(const std::string& text, std::mt19937& rng) {
  std::string s = text;
  std::uniform_int_distribution<int> kind(0, 6);
  auto pos = [&](size_t n) { return n == 0 ? size_t(0) : std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  static const std::vector<std::string> hostile = {
      "nan", "inf", "-inf", "1e999",     "-1e308", "", "abc", "0x1p3", "99999999999999999999999",
      "-0",  ",",   "\"",   "4294967297"};
  switch (kind(rng)) {
    case 0: {  // replace a number-like token
      size_t at = pos(s.size());
      while (at < s.size() && !(std::isdigit(static_cast<unsigned char>(s[at])) || s[at] == '-')) ++at;
      size_t end = at;
      while (end < s.size() &&
             (std::isalnum(static_cast<unsigned char>(s[end])) || s[end] == '.' || s[end] == '-' || s[end] == '+'))
        ++end;
      s.replace(at, end - at, hostile[pos(hostile.size())]);
      break;
    }
    case 1: {  // delete a line
      const size_t a = s.rfind('\n', pos(s.size()));
      const size_t b = s.find('\n', a == std::string::npos ? 0 : a + 1);
      s.erase(a == std::string::npos ? 0 : a,
              b == std::string::npos ? std::string::npos : b - (a == std::string::npos ? 0 : a));
      break;
    }
    case 2: {  // duplicate a line
      const size_t a = s.find('\n', pos(s.size()));
      if (a != std::string::npos) {
        const size_t b = s.find('\n', a + 1);
        s.insert(a, s.substr(a, b == std::string::npos ? std::string::npos : b - a));
      }
      break;
    }
    case 3:
      s.resize(pos(s.size() + 1));
      break;  // truncate
    case 4:
      s.insert(pos(s.size() + 1), std::string(1, static_cast<char>(pos(256))));
      break;   // a random byte
    case 5: {  // drop a field separator
      const size_t at = s.find_first_of(", ", pos(s.size()));
      if (at != std::string::npos) s.erase(at, 1);
      break;
    }
    default:
      s = std::string(pos(64), 'x') + "\n" + s;
      break;  // garbage before the header
  }
  return s;
}

struct Case {
  std::string name;   ///< for messages
  std::string valid;  ///< a file the reader accepts
  std::function<void(const std::string& path)> read;
};

void run_cases(const std::vector<Case>& cases, int per_case) {
  std::mt19937 rng(kSeed);
  const fs::path dir = fs::temp_directory_path() / ("metrobot_mutations_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  int reads = 0, refused = 0;
  for (const auto& c : cases) {
    const std::string path = (dir / c.name).string();
    write_file_atomic(path, c.valid);
    ASSERT_NO_THROW(c.read(path)) << c.name << " (the unmutated file)";
    for (int k = 0; k < per_case; ++k) {
      const std::string text = mutate(c.valid, rng);
      write_file_atomic(path, text);
      ++reads;
      try {
        c.read(path);
      } catch (const InputError&) {
        ++refused;
      } catch (const std::exception& e) {
        ADD_FAILURE() << c.name << " mutation " << k << ": " << typeid(e).name() << ": " << e.what() << "\n--- input:\n"
                      << text.substr(0, 400);
      }
    }
  }
  fs::remove_all(dir);
  std::printf("reader mutations (seed %u): %d reads of %zu formats, %d InputError, %d accepted\n", kSeed, reads,
              cases.size(), refused, reads - refused);
  EXPECT_GT(refused, reads / 5);  // the mutations do break the files
}
}  // namespace

TEST(ReaderMutations, EveryNonYamlReaderGivesSuccessOrInputErrorNeverAnotherException) {
  acoustics::GeodesicSphereOptions go;
  go.diameter_m = 0.5;
  go.target_edge_m = 0.2;
  const acoustics::TriMesh sphere = acoustics::geodesic_sphere(go);
  std::vector<acoustics::PressureSample> rows;
  for (int i = 0; i < 6; ++i) rows.push_back({Vec3(0.3 + 0.01 * i, -0.1, 0.2), 500.0 * (1 + i % 2), {0.1 * i, -0.2}});
  std::vector<Iso3> poses;
  for (int i = 0; i < 4; ++i) poses.push_back(make_transform(Vec3(0.1 * i, 0.2, 0.3), Vec3(0.1, -0.2 * i, 0.3)));
  const RobotModel panda = RobotModel::from_urdf_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf");
  const KinematicChain chain = panda.chain("panda_link8");
  std::string calib_csv = "q1,q2,q3,q4,q5,q6,q7,m1_x,m1_y,m1_z,m2_x,m2_y,m2_z\n";
  for (int i = 0; i < 4; ++i)
    calib_csv += fmt::format("0.1,-0.{},0.2,-2.0,0.3,1.6,0.5,1.{},0.2,0.3,1.1,0.25,0.3{}\n", i + 1, i, i);
  std::string wav;
  {
    const std::string p = (fs::temp_directory_path() / ("mb_mut_" + std::to_string(::getpid()) + ".wav")).string();
    signal::write_wav(p, {std::vector<double>(400, 0.25), std::vector<double>(400, -0.25)}, 8000,
                      signal::SampleFormat::Pcm16);
    wav = read_text_file(p);
    std::remove(p.c_str());
  }
  const std::vector<Case> cases = {
      {"table.csv", "a,b,c\n1,2,3\n4.5,nan,-6e-3\n",
       [](const std::string& p) { (void)parse_csv(read_text_file(p), p); }},
      {"measurements.csv", acoustics::format_measurements_csv(rows),
       [](const std::string& p) { (void)acoustics::read_measurements_csv(p); }},
      {"calibration.csv", calib_csv, [&](const std::string& p) { (void)calib::read_measurements(p, chain, 2); }},
      {"poses.csv", handeye::format_pose_csv(poses), [](const std::string& p) { (void)handeye::read_pose_csv(p); }},
      {"sphere.msh", acoustics::format_gmsh(sphere), [](const std::string& p) { (void)acoustics::read_mesh(p); }},
      {"sphere.ply", acoustics::format_ply(sphere), [](const std::string& p) { (void)acoustics::read_mesh(p); }},
      {"sphere.mesh", acoustics::format_medit(sphere), [](const std::string& p) { (void)acoustics::read_mesh(p); }},
      {"recording.wav", wav, [](const std::string& p) { (void)signal::read_audio(p); }},
      {"markers.yaml", read_text_file(std::string(METROBOT_DATA_DIR) + "/tools/markers7.yaml"),
       [](const std::string& p) { (void)read_point_list_yaml(p, "markers"); }},
      {"panda.urdf", read_text_file(std::string(METROBOT_DATA_DIR) + "/robots/panda.urdf"),
       [](const std::string& p) { (void)RobotModel::from_urdf_file(p).chain("panda_link8"); }},
  };
  run_cases(cases, 60);
}
