// The campaign store (campaign_store.hpp): a new directory starts, the same
// definition resumes, a changed one is refused naming the keys, a torn or
// corrupt store is recovered or refused.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "metrobot/core/error.hpp"
#include "metrobot/execution/campaign_store.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::exec;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

json definition() {
  return {{"campaign_id", "store-test"},
          {"trajectory", {{"type", "ring"}, {"radius", 0.2}, {"count", 10}}},
          {"waypoints", {1, 2, 3}}};
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return std::string(e.what()) + " [field " + e.field() + "]";
  }
  return "(no error)";
}

}  // namespace

TEST(CampaignStore, NewDirectoryStartsWithTheDefinitionWrittenBeforeAnyEvent) {
  const std::string dir = testutil::temp_dir("store_new") + "/c";  // does not exist yet
  StoreOptions o;
  o.record = {{"kind", "test"}};
  OpenedCampaign c = open_campaign(dir, definition(), o);
  EXPECT_FALSE(c.resuming);
  ASSERT_TRUE(c.journal);
  EXPECT_TRUE(c.journal->events().empty());
  const json stored = json::parse(testutil::slurp(dir + "/campaign.json"));
  EXPECT_EQ(stored["definition"], definition());
  EXPECT_EQ(stored["format"], "metrobot-campaign/2");
  EXPECT_EQ(stored["kind"], "test");
  // The hash is SHA-256 of the definition's JSON text (independent: sha256sum).
  testutil::spit(dir + "/def.txt", definition().dump());
  EXPECT_EQ(stored["definition_hash"], testutil::sha256sum(dir + "/def.txt"));
  EXPECT_EQ(c.definition_hash, stored["definition_hash"]);
  fs::remove_all(fs::path(dir).parent_path());
}

TEST(CampaignStore, SameDefinitionResumesWithItsEvents) {
  const std::string dir = testutil::temp_dir("store_same");
  {
    OpenedCampaign c = open_campaign(dir, definition());
    c.journal->append("started", -1);
    c.journal->append("measured", 1, {{"files", json::array()}});
  }  // the journal's lock is released
  StoreOptions o;
  o.record = {{"kind", "ignored on resume"}};
  OpenedCampaign again = open_campaign(dir, definition(), o);
  EXPECT_TRUE(again.resuming);
  ASSERT_EQ(again.journal->events().size(), 2u);
  EXPECT_EQ(again.journal->events()[1].type, "measured");
  EXPECT_FALSE(again.record.contains("kind"));  // campaign.json is written once
  // A second process on the same campaign is refused while the first holds it.
  EXPECT_THROW(open_campaign(dir, definition()), InputError);
  fs::remove_all(dir);
}

TEST(CampaignStore, ChangedDefinitionIsRefusedNamingWhatChangedAndTouchesNothing) {
  const std::string dir = testutil::temp_dir("store_changed");
  { open_campaign(dir, definition()).journal->append("started", -1); }
  const std::string before = testutil::slurp(dir + "/campaign.json"), journal = testutil::slurp(dir + "/journal.jsonl");
  json other = definition();
  other["trajectory"]["radius"] = 0.25;
  other["seed"] = 3;
  const std::string m = message_of([&] { open_campaign(dir, other); });
  EXPECT_NE(m.find("definition changed"), std::string::npos) << m;
  EXPECT_NE(m.find("trajectory.radius"), std::string::npos) << m;
  EXPECT_NE(m.find("seed (added)"), std::string::npos) << m;
  EXPECT_EQ(m.find("trajectory.count"), std::string::npos) << m;  // unchanged keys are not named
  EXPECT_NE(m.find("campaign.json"), std::string::npos) << m;
  EXPECT_EQ(testutil::slurp(dir + "/campaign.json"), before);
  EXPECT_EQ(testutil::slurp(dir + "/journal.jsonl"), journal);
  // The caller names the field and describes the changes its own way.
  StoreOptions o;
  o.refusal_field = "config_hash";
  o.describe_changes = [](const json&) { return std::vector<std::string>{"the seed"}; };
  const std::string m2 = message_of([&] { open_campaign(dir, other, o); });
  EXPECT_NE(m2.find("[field config_hash]"), std::string::npos) << m2;
  EXPECT_NE(m2.find("(the seed)"), std::string::npos) << m2;
  EXPECT_EQ(changed_keys(definition(), other), (std::vector<std::string>{"seed (added)", "trajectory.radius"}));
  fs::remove_all(dir);
}

TEST(CampaignStore, TornJournalIsRecoveredAndCorruptStoreIsRefused) {
  const std::string dir = testutil::temp_dir("store_torn");
  {
    OpenedCampaign c = open_campaign(dir, definition());
    c.journal->append("started", -1);
  }
  { std::ofstream(dir + "/journal.jsonl", std::ios::app) << "{\"payload\":{},\"seq\":2,\"ty"; }  // a kill mid-append
  {
    OpenedCampaign c = open_campaign(dir, definition());
    EXPECT_TRUE(c.resuming);
    EXPECT_EQ(c.journal->events().size(), 1u);
    EXPECT_GT(c.journal->recovered_bytes(), 0);
  }
  // campaign.json edited by hand: its hash no longer matches.
  json stored = json::parse(testutil::slurp(dir + "/campaign.json"));
  stored["definition"]["campaign_id"] = "edited";
  testutil::spit(dir + "/campaign.json", stored.dump());
  std::string m = message_of([&] { open_campaign(dir, definition()); });
  EXPECT_NE(m.find("does not match its own hash"), std::string::npos) << m;
  // Truncated JSON, a missing key, an unknown format.
  testutil::spit(dir + "/campaign.json", "{\"format\": \"metrobot-campaign/2\", \"defin");
  EXPECT_NE(message_of([&] { read_campaign_record(dir); }).find("corrupt campaign file"), std::string::npos);
  testutil::spit(dir + "/campaign.json", json{{"format", "metrobot-campaign/2"}}.dump());
  m = message_of([&] { read_campaign_record(dir); });
  EXPECT_NE(m.find("[field definition]"), std::string::npos) << m;
  testutil::spit(dir + "/campaign.json", json{{"format", "metrobot-campaign/9"}}.dump());
  EXPECT_NE(message_of([&] { read_campaign_record(dir); }).find("unsupported"), std::string::npos);
  // Events but no campaign.json: not a store this version wrote; refused, not overwritten.
  fs::remove(dir + "/campaign.json");
  m = message_of([&] { open_campaign(dir, definition()); });
  EXPECT_NE(m.find("no campaign.json"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(dir + "/campaign.json"));
  EXPECT_NE(message_of([&] { read_campaign_record(dir); }).find("holds no campaign"), std::string::npos);
  fs::remove_all(dir);
}

// The inputs are the identity (issue 11.1): every file a campaign is made
// from, a device's object mesh included, is hashed into campaign.json;
// open_campaign alone decides whether DIR resumes or refuses.
namespace {

struct InputsFixture {
  std::string base, dir, yaml, mesh;
  explicit InputsFixture(const char* name) : base(testutil::temp_dir(name)) {
    dir = base + "/j";
    yaml = base + "/c.yaml";
    mesh = base + "/object.stl";
    testutil::spit(yaml, "campaign: {id: in}\ntrajectory: {type: ring, radius: 0.2}\n");
    testutil::spit(mesh, std::string("solid\0\x01\x02 binary bytes", 20));
  }
  ~InputsFixture() { fs::remove_all(base); }
  std::vector<InputFile> inputs() const {
    return {hash_input("campaign", yaml, InputKind::Yaml), hash_input("object", mesh, InputKind::Binary)};
  }
};

}  // namespace

TEST(CampaignStore, InputsAreRecordedHashedByContentWithTheTextsKept) {
  InputsFixture f("store_inputs_new");
  int starts = 0;
  const auto start = [&] {
    ++starts;
    return NewCampaign{definition(), {{"plan", "stored"}}};
  };
  const OpenedCampaign c = open_campaign(f.dir, f.inputs(), start);
  EXPECT_FALSE(c.resuming);
  EXPECT_EQ(starts, 1);
  const json stored = json::parse(testutil::slurp(f.dir + "/campaign.json"));
  EXPECT_EQ(stored["definition"], definition());
  EXPECT_EQ(stored["plan"], "stored");
  ASSERT_EQ(stored["inputs"].size(), 2u);
  // the mesh by its bytes (independent: sha256sum), without a copy
  EXPECT_EQ(stored["inputs"][1]["role"], "object");
  EXPECT_EQ(stored["inputs"][1]["path"], fs::absolute(f.mesh).lexically_normal().string());
  EXPECT_EQ(stored["inputs"][1]["sha256"], testutil::sha256sum(f.mesh));
  EXPECT_FALSE(stored["inputs"][1].contains("text"));
  // the YAML by its data, its text kept
  testutil::spit(f.base + "/data.json",
                 json{{"campaign", {{"id", "in"}}}, {"trajectory", {{"radius", 0.2}, {"type", "ring"}}}}.dump());
  EXPECT_EQ(stored["inputs"][0]["sha256"], testutil::sha256sum(f.base + "/data.json"));
  EXPECT_EQ(stored["inputs"][0]["text"], testutil::slurp(f.yaml));
  EXPECT_EQ(stored["inputs_hash"], inputs_hash(f.inputs()));
}

TEST(CampaignStore, UnchangedInputsResumeWithoutStartingAndChangedOnesAreRefusedNamingTheFile) {
  InputsFixture f("store_inputs_changed");
  int starts = 0;
  const auto start = [&] {
    ++starts;
    return NewCampaign{definition(), {}};
  };
  { open_campaign(f.dir, f.inputs(), start).journal->append("started", -1); }
  const std::string record = testutil::slurp(f.dir + "/campaign.json");
  // comments and formatting of the YAML do not count: resumed, not planned again
  testutil::spit(f.yaml, "# a comment\ncampaign:\n  id: in\ntrajectory: {radius: 0.20, type: ring}\n");
  {
    const OpenedCampaign again = open_campaign(f.dir, f.inputs(), start);
    EXPECT_TRUE(again.resuming);
    EXPECT_EQ(again.journal->events().size(), 1u);
  }
  EXPECT_EQ(starts, 1);
  // one byte of the object mesh: refused, naming the mesh file, DIR untouched
  testutil::spit(f.mesh, std::string("solid\0\x01\x03 binary bytes", 20));
  std::string m = message_of([&] { open_campaign(f.dir, f.inputs(), start); });
  const std::string abs_mesh = fs::absolute(f.mesh).lexically_normal().string();
  EXPECT_NE(m.find("definition changed"), std::string::npos) << m;
  EXPECT_NE(m.find("object file " + abs_mesh + " changed"), std::string::npos) << m;
  EXPECT_EQ(m.find("campaign file"), std::string::npos) << m;  // the unchanged YAML is not named
  EXPECT_EQ(m.rfind(abs_mesh, 0), 0u) << m;                    // InputError's file is the mesh
  EXPECT_NE(m.find("[field object]"), std::string::npos) << m;
  EXPECT_EQ(starts, 1);
  EXPECT_EQ(testutil::slurp(f.dir + "/campaign.json"), record);
  // and the mesh's content back: resumes again
  testutil::spit(f.mesh, std::string("solid\0\x01\x02 binary bytes", 20));
  EXPECT_TRUE(open_campaign(f.dir, f.inputs(), start).resuming);
  // a changed YAML value: refused naming the file and the key (first changed key is the field)
  testutil::spit(f.yaml, "campaign: {id: in}\ntrajectory: {type: ring, radius: 0.25}\n");
  m = message_of([&] { open_campaign(f.dir, f.inputs(), start); });
  EXPECT_NE(m.find("campaign file " + fs::absolute(f.yaml).lexically_normal().string() +
                   " changed (trajectory.radius changed)"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("[field trajectory.radius]"), std::string::npos) << m;
  EXPECT_EQ(starts, 1);
}

TEST(CampaignStore, ReopenRehashesTheRecordedFilesAndAGoneFileIsFine) {
  InputsFixture f("store_inputs_reopen");
  {
    open_campaign(f.dir, f.inputs(), [] { return NewCampaign{definition(), {}}; });
  }
  {
    const OpenedCampaign c = reopen_campaign(f.dir);
    EXPECT_TRUE(c.resuming);
    EXPECT_TRUE(c.gone.empty());
  }
  fs::remove(f.yaml);  // gone: campaign.json keeps its copy
  {
    const OpenedCampaign c = reopen_campaign(f.dir);
    EXPECT_TRUE(c.resuming);
    ASSERT_EQ(c.gone.size(), 1u);
    EXPECT_EQ(c.gone[0], "campaign file " + fs::absolute(f.yaml).lexically_normal().string());
  }
  testutil::spit(f.mesh, "another mesh");
  const std::string m = message_of([&] { reopen_campaign(f.dir); });
  EXPECT_NE(m.find("object file " + fs::absolute(f.mesh).lexically_normal().string() + " changed (sha256 "),
            std::string::npos)
      << m;
  // a campaign recorded without inputs cannot be re-opened by its inputs
  const std::string other = f.base + "/plain";
  { open_campaign(other, definition()); }
  EXPECT_NE(message_of([&] { reopen_campaign(other); }).find("[field inputs]"), std::string::npos);
}
