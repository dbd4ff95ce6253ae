// The config archive's JSON side (core/config_json.hpp) and its lists of
// mappings (a.list): one serialize() read strictly from JSON (unknown keys
// named by their key path), written back, and read again to the same struct;
// lists of mappings in YAML refused key by key with their lines.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/config_json.hpp"
#include "metrobot/core/yaml_node.hpp"

namespace metrobot::config {
namespace {

using nlohmann::json;

struct Probe {
  double settle_s = 0.2;
  int port = 0;
  unsigned long seed = 1;
  bool noise = true;
  std::string name = "probe";
  std::vector<std::string> command;
  std::vector<double> gains = {1.0, 2.0};
  double inner_gain = 0.5;
  Iso3 pose = make_transform(Vec3(0.45, 0, 0.1), Vec3::Zero());
  template <class A>
  void serialize(A& a) {
    a("settle_s", settle_s, "s");
    a("port", port, "TCP port");
    a("seed", seed, "seed");
    a("noise", noise, "on/off");
    a("name", name, "text");
    a("command", command, "program and arguments");
    a("gains", gains, "list");
    a.section("inner", [&] { a("gain", inner_gain, "nested"); });
    pose6(a, "pose", "device.pose", pose, "T_base_object");
  }
  bool operator==(const Probe& o) const {
    return settle_s == o.settle_s && port == o.port && seed == o.seed && noise == o.noise && name == o.name &&
           command == o.command && gains == o.gains && inner_gain == o.inner_gain && pose.matrix() == o.pose.matrix();
  }
};

Probe read(const json& j) { return read_json_config<Probe>(j, "device", "c.yaml", "the probe"); }

InputError read_error(const json& j) {
  try {
    read(j);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for " << j.dump();
  return InputError("", 0, "", "");
}

}  // namespace

TEST(ConfigJson, ReadsDeclaredKeysKeepsDefaultsAndAcceptsTheTypeSelector) {
  const Probe p = read({{"type", "probe"},
                        {"settle_s", 1},   // an integer is a number
                        {"port", 4242.0},  // an integral float is an integer
                        {"seed", 7},
                        {"name", 1000},  // a number is taken as its text
                        {"command", json::array({"python3", "dev.py"})},
                        {"inner", {{"gain", 0.25}}},
                        {"pose", {0.1, 0.2, 0.3, 0, 0, M_PI / 2}}});
  EXPECT_DOUBLE_EQ(p.settle_s, 1.0);
  EXPECT_EQ(p.port, 4242);
  EXPECT_EQ(p.seed, 7u);
  EXPECT_EQ(p.name, "1000");
  EXPECT_EQ(p.command, (std::vector<std::string>{"python3", "dev.py"}));
  EXPECT_DOUBLE_EQ(p.inner_gain, 0.25);
  EXPECT_TRUE(p.noise);                                                          // absent: default
  EXPECT_EQ(p.gains, (std::vector<double>{1.0, 2.0}));                           // absent: default
  EXPECT_NEAR((p.pose * Vec3(1, 0, 0) - Vec3(0.1, 1.2, 0.3)).norm(), 0, 1e-15);  // yaw 90 deg: x -> y
  EXPECT_EQ(read(json::object()), Probe{});
}

TEST(ConfigJson, UnknownKeysAreNamedByTheirKeyPathWithTheKeysAndASuggestion) {
  InputError e = read_error({{"setle_s", 1}});
  EXPECT_EQ(e.file(), "c.yaml");
  EXPECT_EQ(e.line(), 0);  // the YAML reader that made the JSON adds the line
  EXPECT_EQ(e.field(), "device.setle_s");
  EXPECT_EQ(e.message(),
            "unknown key for the probe (settle_s, port, seed, noise, name, command, gains, inner, pose) "
            "(did you mean 'settle_s'?)");
  e = read_error({{"inner", {{"gian", 1}}}});
  EXPECT_EQ(e.field(), "device.inner.gian");
  EXPECT_NE(e.message().find("(gain)"), std::string::npos) << e.message();
  e = read_error({{"inner", {{"type", 1}}}});  // the selector is the top level's only
  EXPECT_EQ(e.field(), "device.inner.type");
  // More selectors on request (a synonym of type).
  EXPECT_NO_THROW(read_json_config<Probe>({{"kind", "probe"}}, "device", "c.yaml", "the probe", Probe{}, {"kind"}));
  e = read_error({{"kind", "probe"}});
  EXPECT_EQ(e.field(), "device.kind");
}

TEST(ConfigJson, WrongTypesAndNonFiniteNumbersNameTheKey) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"settle_s", "0.2"}}, "device.settle_s"},
      {{{"port", 1.5}}, "device.port"},
      {{{"port", "eighty"}}, "device.port"},
      {{{"seed", -1}}, "device.seed"},
      {{{"seed", 1.0}}, "device.seed"},
      {{{"noise", "yes"}}, "device.noise"},
      {{{"name", json::array()}}, "device.name"},
      {{{"command", "python3 dev.py"}}, "device.command"},
      {{{"command", json::array({"a", json::array()})}}, "device.command[1]"},
      {{{"gains", {1, "x"}}}, "device.gains[1]"},
      {{{"inner", 3}}, "device.inner"},
      {{{"pose", {0.4, 0, 0.1}}}, "device.pose"},
      {{{"pose", {0, 0, 0, 0, 0, "x"}}}, "device.pose"},
      {{{"settle_s", std::nan("")}}, "device.settle_s"},
  };
  for (const auto& [j, field] : cases) EXPECT_EQ(read_error(j).field(), field) << j.dump();
  EXPECT_EQ(read_error({{"settle_s", std::nan("")}}).message(), "must be finite");
  EXPECT_EQ(read_error({{"noise", "yes"}}).message(), "wrong type (expected true or false)");
  EXPECT_EQ(read_error({{"pose", {0.4, 0, 0.1}}}).message(), "expected [x, y, z, roll, pitch, yaw] (m, rad)");
  EXPECT_EQ(read_error(json::array()).field(), "device");  // not a mapping
}

TEST(ConfigJson, WhatIsWrittenReadsBackToTheSameStruct) {
  Probe p;
  p.settle_s = 0.1 + 0.2;  // not a short decimal
  p.port = 5555;
  p.seed = 123456789012ul;
  p.noise = false;
  p.name = "mic 2";
  p.command = {"python3", "-u", "dev.py"};
  p.gains = {};
  p.inner_gain = -3e-7;
  p.pose = make_transform(Vec3(0.5, -0.25, 0.125), Vec3(0.5, -0.25, 1.0));  // RPY exact in binary
  const json j = write_json_config(p);
  EXPECT_EQ(j["inner"]["gain"], -3e-7);
  EXPECT_EQ(j["command"].size(), 3u);
  ASSERT_EQ(j["pose"].size(), 6u);
  const Probe q = read(j);
  EXPECT_EQ(q.settle_s, p.settle_s);
  EXPECT_EQ(q.seed, p.seed);
  EXPECT_EQ(q.name, p.name);
  EXPECT_EQ(q.command, p.command);
  EXPECT_TRUE(q.gains.empty());
  EXPECT_LT((q.pose.matrix() - p.pose.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  json again = write_json_config(q), first = j;  // the text is stable (the pose's RPY up to its last bit)
  again.erase("pose");
  first.erase("pose");
  EXPECT_EQ(again, first);
}

namespace {

struct Item {
  std::string name;
  std::vector<double> size;
  bool collision = true;
  template <class A>
  void serialize(A& a) {
    a("name", name, "name");
    a("size", size, "extents");
    a("collision", collision, "collides");
  }
  bool operator==(const Item&) const = default;
};

struct Cell {
  std::vector<Item> objects;
  double margin = 0.01;
  template <class A>
  void serialize(A& a) {
    a.list("objects", objects, "obstacles");
    a("margin", margin, "m");
  }
  bool operator==(const Cell&) const = default;
};

Cell read_cell(const std::string& text) { return read_config<Cell>(parse_yaml(text, "cell.yaml"), "cell.yaml"); }

InputError cell_error(const std::string& text) {
  try {
    read_cell(text);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return InputError("", 0, "", "");
}

}  // namespace

TEST(ConfigArchiveList, ReadsEachMappingAndRefusesUnknownKeysWithTheirLine) {
  const Cell c = read_cell("objects:\n  - name: a\n    size: [1, 2]\n  - name: b\n    collision: false\nmargin: 0.5\n");
  ASSERT_EQ(c.objects.size(), 2u);
  EXPECT_EQ(c.objects[0].size, (std::vector<double>{1, 2}));
  EXPECT_TRUE(c.objects[0].collision);  // absent: default
  EXPECT_FALSE(c.objects[1].collision);
  EXPECT_DOUBLE_EQ(c.margin, 0.5);
  EXPECT_TRUE(read_cell("margin: 1\n").objects.empty());

  InputError e = cell_error("objects:\n  - name: a\n  - name: b\n    colour: red\n");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "objects[1].colour");
  e = cell_error("objects:\n  - name: a\n    collison: true\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(e.message().find("did you mean 'collision'"), std::string::npos) << e.message();
  e = cell_error("objects:\n  - name: a\n    size: [1, x]\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "objects[0].size[1]");
  e = cell_error("objects:\n  - name: a\n  - 3\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "objects[1]");
  e = cell_error("objects: {name: a}\n");
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.field(), "objects");
  // Lines of the elements and their keys, for the checks after the reader.
  YamlReader r(parse_yaml("margin: 1\nobjects:\n  - name: a\n  - name: b\n    size: [3]\n", "c"), "c");
  Cell cell;
  cell.serialize(r);
  r.finish();
  EXPECT_EQ(r.line_of("objects"), 3);
  EXPECT_EQ(r.line_of("objects[1]"), 4);
  EXPECT_EQ(r.line_of("objects[1].size"), 5);
}

TEST(ConfigArchiveList, WritesAListThatReadsBackAndListsTheElementKeys) {
  Cell c;
  c.objects = {{"table", {1.6, 1.4, 0.05}, true}, {"wall", {}, false}};
  c.margin = 0.1 + 0.2;
  const std::string text = write_config(c);
  const Cell back = read_cell(text);
  EXPECT_EQ(back, c) << text;
  EXPECT_EQ(write_config(back), text);
  EXPECT_EQ(read_cell(write_config(Cell{})), Cell{});  // an empty list too
  std::vector<std::string> keys;
  for (const auto& k : list_keys<Cell>()) keys.push_back(k.key);
  EXPECT_EQ(keys, (std::vector<std::string>{"objects[].name", "objects[].size", "objects[].collision", "margin"}));
}

namespace {
struct Placed {
  Iso3 pose = Iso3::Identity();
  template <class A>
  void serialize(A& a) {
    pose6(a, "pose", "pose", pose, "T");
  }
};
}  // namespace

TEST(ConfigArchivePose, APoseKeyReadsAndWritesInYamlToo) {
  const Placed p = read_config<Placed>(parse_yaml("pose: [1, 2, 3, 0, 0, 0]\n", "p.yaml"), "p.yaml");
  EXPECT_EQ(p.pose.translation(), Vec3(1, 2, 3));
  EXPECT_EQ(write_config(p), "pose: [1, 2, 3, 0, 0, 0]\n");
  try {
    read_config<Placed>(parse_yaml("\npose: [1, 2, x, 0, 0, 0]\n", "p.yaml"), "p.yaml");
    ADD_FAILURE() << "accepted a word in a pose";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.field(), "pose");
    EXPECT_EQ(e.message(), "expected [x, y, z, roll, pitch, yaw] (m, rad)");
  }
}

}  // namespace metrobot::config
