// Frame directory round trip and validation.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/core/files.hpp"
#include "metrobot/scan/camera.hpp"
#include "metrobot/scan/frame_io.hpp"
#include "metrobot/scan/objects.hpp"

using namespace metrobot;
using namespace metrobot::scan;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("metrobot_test_frames_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

DepthFrame rendered_frame(int index) {
  DepthCameraModel cam = DepthCameraModel::d435();
  cam.intrinsics = intrinsics_from_hfov(64, 48, 87.0 * M_PI / 180.0, 0.1, 2.0);
  MeshBvh bvh(transformed(make_sphere(0.05, 3), Iso3(Eigen::Translation3d(0, 0, 0.3))));
  Rng rng(index + 1);
  DepthFrame f = render(cam, bvh, Iso3::Identity(), rng);
  f.index = index;
  f.q_rad = {0.1 * index, -0.5, 0.25, -2.0, 0.0, 1.6, 0.785};
  f.T_base_flange = make_transform(Vec3(0.4, -0.1 * index, 0.5), Vec3(0.1, -0.2, 0.3 * index));
  return f;
}

void expect_input_error(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no InputError (expected one mentioning '" << needle << "')";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(FrameIo, RoundTripIsLosslessAndSortedByIndex) {
  const fs::path d = fresh_dir("roundtrip");
  std::vector<DepthFrame> frames;
  for (int i : {2, 0, 1}) {
    frames.push_back(rendered_frame(i));
    write_frame(d.string(), frames.back());
  }
  EXPECT_TRUE(fs::exists(d / "frame_000002.json"));
  EXPECT_TRUE(fs::exists(d / "frame_000002.depth.f32"));
  const auto back = read_frames(d.string());
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const DepthFrame& b = back[i];
    const DepthFrame& a =
        *std::find_if(frames.begin(), frames.end(), [&](const DepthFrame& f) { return f.index == i; });
    EXPECT_EQ(b.index, i);
    EXPECT_EQ(b.depth_m, a.depth_m);  // bit-exact
    EXPECT_EQ(b.q_rad, a.q_rad);
    EXPECT_EQ(b.intrinsics.width, a.intrinsics.width);
    EXPECT_DOUBLE_EQ(b.intrinsics.fx, a.intrinsics.fx);
    EXPECT_DOUBLE_EQ(b.intrinsics.cy, a.intrinsics.cy);
    EXPECT_DOUBLE_EQ(b.intrinsics.max_range_m, a.intrinsics.max_range_m);
    EXPECT_LT((b.T_base_flange.matrix() - a.T_base_flange.matrix()).norm(), 1e-15);
  }
  const size_t valid = std::count_if(back[0].depth_m.begin(), back[0].depth_m.end(), [](float z) { return z > 0; });
  EXPECT_GT(valid, 50u);
  fs::remove_all(d);
}

TEST(FrameIo, BadFilesNameTheFileAndField) {
  const fs::path d = fresh_dir("bad");
  write_frame(d.string(), rendered_frame(0));
  const std::string json = (d / "frame_000000.json").string();
  const std::string good = read_text_file(json);
  auto edit = [&](const std::function<void(nlohmann::json&)>& f) {
    nlohmann::json j = nlohmann::json::parse(good);
    f(j);
    write_file_atomic(json, j.dump(2));
  };
  edit([](nlohmann::json& j) { j["intrinsics"]["fx"] = -1; });
  expect_input_error([&] { read_frame(json); }, "frame_000000.json: field 'intrinsics.fx'");
  edit([](nlohmann::json& j) { j["intrinsics"].erase("cy"); });
  expect_input_error([&] { read_frame(json); }, "intrinsics.cy");
  edit([](nlohmann::json& j) { j["T_base_flange"][0][0] = 2.0; });
  expect_input_error([&] { read_frame(json); }, "T_base_flange");
  edit([](nlohmann::json& j) { j["q_rad"][1] = "x"; });
  expect_input_error([&] { read_frame(json); }, "q_rad[1]");
  edit([](nlohmann::json& j) { j["intrinsics"]["width"] = 65; });
  expect_input_error([&] { read_frame(json); }, "bytes, expected");
  write_file_atomic(json, good.substr(0, good.size() / 2));
  expect_input_error([&] { read_frame(json); }, "not valid JSON");
  write_file_atomic(json, good);
  // A NaN in the depth image.
  {
    const std::string dp = (d / "frame_000000.depth.f32").string();
    std::string bytes = read_text_file(dp);
    const float nan = std::nanf("");
    std::memcpy(bytes.data() + 4 * 70, &nan, 4);
    write_file_atomic(dp, bytes);
    expect_input_error([&] { read_frame(json); }, "pixel (6, 1)");
  }
  // Duplicate index.
  write_frame(d.string(), rendered_frame(0));
  fs::copy_file(d / "frame_000000.depth.f32", d / "frame_000009.depth.f32");
  write_file_atomic((d / "frame_000009.json").string(), good);
  expect_input_error([&] { read_frames(d.string()); }, "also used by");
  expect_input_error([&] { read_frames((d / "missing").string()); }, "not a directory");
  // Writing an inconsistent frame is refused.
  DepthFrame f = rendered_frame(1);
  f.depth_m.pop_back();
  expect_input_error([&] { write_frame(d.string(), f); }, "depth values for a 64x48 image");
  fs::remove_all(d);
}
