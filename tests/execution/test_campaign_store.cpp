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
