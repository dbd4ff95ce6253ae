// The config archive: one declaration of a struct's keys reads (strictly),
// writes and lists them.
#include <gtest/gtest.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace metrobot::config {

enum class Loss { Trivial, Huber, Cauchy };
template <>
struct EnumNames<Loss> {
  static constexpr std::pair<Loss, const char*> names[] = {
      {Loss::Trivial, "trivial"}, {Loss::Huber, "huber"}, {Loss::Cauchy, "cauchy"}};
};

namespace {

struct Inner {
  double noise_m = 2e-4;
  Loss loss = Loss::Huber;
};

struct Sample {
  unsigned long seed = 42;
  std::string robot = "panda";
  int count = 600;
  bool enabled = true;
  std::vector<int> budgets = {15, 25};
  double fraction = 0.15;
  Inner inner;
  template <class A>
  void serialize(A& a) {
    a("seed", seed, "seed");
    a.section("calibration", [&] {
      a("robot", robot, "robot");
      a("count", count, "candidates");
      a("budgets", budgets, "budgets");
      a("noise_m", inner.noise_m, "tracker noise, m");
      a("loss", inner.loss, "robust loss");
    });
    a.section("scan", [&] {
      a("enabled", enabled, "on/off");
      a("fraction", fraction, "a fraction");
    });
  }
};

Sample read(const std::string& text) { return read_config<Sample>(parse_yaml(text, "t.yaml"), "t.yaml"); }

InputError read_error(const std::string& text) {
  try {
    read(text);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return InputError("", 0, "", "");
}

}  // namespace

TEST(ConfigArchive, ReadsDeclaredKeysAndKeepsDefaultsForAbsentOnes) {
  Sample s = read("seed: 7\ncalibration:\n  count: 12\n  loss: cauchy\n  budgets: [1, 2, 3]\n");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_EQ(s.count, 12);
  EXPECT_EQ(s.inner.loss, Loss::Cauchy);
  EXPECT_EQ(s.budgets, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(s.robot, "panda");  // absent key: default
  EXPECT_TRUE(s.enabled);       // absent section: defaults
  EXPECT_DOUBLE_EQ(s.fraction, 0.15);
  Sample e = read("");  // empty document: all defaults
  EXPECT_EQ(e.count, 600);
}

TEST(ConfigArchive, RefusesUnknownKeysWithTheirLineAndASuggestion) {
  InputError e = read_error("seed: 1\ncalibration:\n  robot: ur10e\n  cuont: 3\n");
  EXPECT_EQ(e.file(), "t.yaml");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "calibration.cuont");
  EXPECT_NE(std::string(e.what()).find("count"), std::string::npos) << e.what();
  InputError top = read_error("seed: 1\nscna:\n  enabled: false\n");
  EXPECT_EQ(top.line(), 2);
  EXPECT_EQ(top.field(), "scna");
}

TEST(ConfigArchive, RefusesWrongTypesNonFiniteNumbersAndUnknownNames) {
  InputError t = read_error("calibration:\n  count: many\n");
  EXPECT_EQ(t.line(), 2);
  EXPECT_EQ(t.field(), "calibration.count");
  EXPECT_EQ(t.value(), "many");
  InputError f = read_error("calibration:\n  count: 2.5\n");  // a whole number is expected
  EXPECT_EQ(f.field(), "calibration.count");
  InputError n = read_error("calibration:\n  noise_m: .nan\n");
  EXPECT_EQ(n.field(), "calibration.noise_m");
  EXPECT_NE(n.message().find("finite"), std::string::npos);
  InputError l = read_error("calibration:\n  loss: hubber\n");
  EXPECT_EQ(l.line(), 2);
  EXPECT_NE(l.message().find("trivial, huber or cauchy"), std::string::npos) << l.message();
  InputError v = read_error("calibration:\n  budgets: [1, x]\n");
  EXPECT_EQ(v.field(), "calibration.budgets[1]");
  InputError s = read_error("scan: 3\n");
  EXPECT_EQ(s.field(), "scan");
  EXPECT_NE(s.message().find("mapping"), std::string::npos);
  InputError neg = read_error("seed: -1\n");
  EXPECT_EQ(neg.field(), "seed");
  InputError b = read_error("scan:\n  enabled: maybe\n");
  EXPECT_EQ(b.field(), "scan.enabled");
  InputError top = read_error("- 1\n- 2\n");
  EXPECT_NE(top.message().find("mapping"), std::string::npos);
}

TEST(ConfigArchive, WritesWhatItReadsWithShortestNumbers) {
  Sample s;
  s.seed = 9;
  s.robot = "ur10e";
  s.budgets = {4, 8};
  s.inner.noise_m = 0.1 + 0.2;  // 0.30000000000000004: must survive the round trip exactly
  s.inner.loss = Loss::Trivial;
  s.enabled = false;
  const std::string text = write_config(s);
  EXPECT_NE(text.find("fraction: 0.15\n"), std::string::npos) << text;  // not 0.14999999999999999
  EXPECT_NE(text.find("loss: trivial"), std::string::npos) << text;
  Sample r = read(text);
  EXPECT_EQ(r.seed, 9u);
  EXPECT_EQ(r.robot, "ur10e");
  EXPECT_EQ(r.budgets, s.budgets);
  EXPECT_EQ(r.inner.noise_m, s.inner.noise_m);
  EXPECT_EQ(r.inner.loss, Loss::Trivial);
  EXPECT_FALSE(r.enabled);
  EXPECT_EQ(write_config(r), text);
}

TEST(ConfigArchive, ListsEveryKeyWithItsSectionDocAndDefault) {
  auto keys = list_keys<Sample>();
  ASSERT_EQ(keys.size(), 8u);
  EXPECT_EQ(keys[0].key, "seed");
  EXPECT_EQ(keys[0].value, "42");
  EXPECT_EQ(keys[4].key, "calibration.noise_m");
  EXPECT_EQ(keys[4].doc, "tracker noise, m");
  EXPECT_EQ(keys[4].value, "0.0002");
  EXPECT_EQ(keys[3].value, "[15, 25]");
  EXPECT_EQ(keys[7].key, "scan.fraction");
}

// A section kept as JSON for its own reader (the devices' option readers),
// required keys, and the lines the reader remembers.
struct WithSections {
  std::string urdf;
  std::string id = "stem";
  nlohmann::json device = nlohmann::json::object();
  template <class A>
  void serialize(A& a) {
    a.section("robot", [&] { a.required("urdf", urdf, "URDF"); });
    a("id", id, "name");
    a.json_section("device", device, "device section");
  }
};

TEST(ConfigArchive, JsonSectionsKeepTheirDataAndLinesAndRequiredKeysAreRequired) {
  const std::string text =
      "robot:\n  urdf: panda\nid: x\ndevice:\n  type: depth_camera\n  object_pose: [0.45, 0, 0.1, 0, 0, 0]\n"
      "  seed: 3\n  label: \"12\"\n  noise: true\n";
  YamlReader r(parse_yaml(text, "w.yaml"), "w.yaml");
  WithSections w;
  w.serialize(r);
  r.finish();
  EXPECT_EQ(w.urdf, "panda");
  EXPECT_EQ(w.device, (nlohmann::json{{"type", "depth_camera"},
                                      {"object_pose", {0.45, 0, 0.1, 0, 0, 0}},
                                      {"seed", 3},
                                      {"label", "12"},
                                      {"noise", true}}));
  EXPECT_TRUE(w.device["seed"].is_number_integer());
  EXPECT_EQ(r.line_of("device"), 5);  // a section's line: where its mapping starts
  EXPECT_EQ(r.line_of("device.seed"), 7);
  EXPECT_EQ(r.line_of("robot.urdf"), 2);
  EXPECT_EQ(r.line_of("id"), 3);
  EXPECT_EQ(r.line_of("device.colour"), 0);
  // written and read again: the same section (the quoted "12" stays text)
  const std::string out = write_config(w);
  const WithSections again = read_config<WithSections>(parse_yaml(out, "o.yaml"), "o.yaml");
  EXPECT_EQ(again.device, w.device) << out;
  EXPECT_EQ(write_config(again), out);
  // a required key that is absent: "missing", at its section's line
  try {
    (void)read_config<WithSections>(parse_yaml("id: y\nrobot:\n  urdff: panda\n", "m.yaml"), "m.yaml");
    ADD_FAILURE() << "missing key accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "robot.urdf");
    EXPECT_EQ(e.line(), 3);  // the robot section's
    EXPECT_EQ(e.message(), "missing");
  }
  // a section that is not a mapping, and an unknown top-level key, with their lines
  try {
    (void)read_config<WithSections>(parse_yaml("robot: {urdf: p}\ndevice: [1, 2]\n", "s.yaml"), "s.yaml");
    ADD_FAILURE() << "list accepted as a section";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device");
    EXPECT_EQ(e.line(), 2);
  }
  try {
    (void)read_config<WithSections>(parse_yaml("robot: {urdf: p}\ndevise: {}\n", "u.yaml"), "u.yaml");
    ADD_FAILURE() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "devise");
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(e.message().find("device"), std::string::npos) << e.message();  // did you mean
  }
  const auto keys = list_keys<WithSections>();
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[0].key, "robot.urdf");
  EXPECT_EQ(keys[2].key, "device");
}

TEST(ConfigArchive, YamlToJsonTypesScalarsAsTheYamlReaderWould) {
  const auto j = yaml_to_json(parse_yaml("a: 1\nb: 1.5\nc: true\nd: text\ne: '7'\nf: [1, x]\ng: ~\n", "y.yaml"));
  EXPECT_EQ(j["a"], 1);
  EXPECT_TRUE(j["a"].is_number_integer());
  EXPECT_EQ(j["b"], 1.5);
  EXPECT_EQ(j["c"], true);
  EXPECT_EQ(j["d"], "text");
  EXPECT_EQ(j["e"], "7");
  EXPECT_EQ(j["f"], (nlohmann::json{1, "x"}));
  EXPECT_TRUE(j["g"].is_null());
}

}  // namespace metrobot::config
