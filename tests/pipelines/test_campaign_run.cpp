// The campaign's config, definition, record and run stage
// (pipelines/campaign_config.hpp, campaign_run.hpp): the typed summaries
// print the CLI's text, the configuration round-trips through the config
// archive, a corrupt record is refused, and a run on the simulated hardware
// measures every reachable waypoint.
#include <filesystem>

#include <gtest/gtest.h>

#include "metrobot/core/config_archive.hpp"
#include "metrobot/core/error.hpp"
#include "metrobot/core/yaml_node.hpp"
#include "metrobot/pipelines/campaign_run.hpp"
#include "test_util.hpp"

using namespace metrobot;
using namespace metrobot::pipelines;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

CampaignConfig read(const std::string& yaml) {
  CampaignConfig c;
  c.id = "stem";
  return config::read_config(parse_yaml(yaml, "c.yaml"), "c.yaml", c);
}

}  // namespace

TEST(CampaignRunStage, SummariesPrintTheCliTextAndTheStatusJson) {
  CampaignRunSummary s;
  s.journal_dir = "/j";
  s.status.total = 5;
  s.status.measured = {{0, {}}, {2, {}}};
  s.status.skipped = {{1, "ik: no solution"}};
  s.status.pending = {3, 4};
  s.run.measured = 2, s.run.skipped = 1, s.run.elapsed_s = 1.26;
  s.exit_status = kCampaignPaused;
  EXPECT_EQ(s.brief_report(),
            "campaign: 2 measured, 1 skipped, 0 failed, 2 pending of 5 waypoints (this run: 2 measured, 1 skipped, "
            "0 failed in 1.3 s)\npaused: continue with `metrobot campaign resume --journal /j`\n");
  EXPECT_EQ(s.to_json().dump(), s.status.to_json().dump());
  EXPECT_EQ(s.to_json()["pending"], json({3, 4}));
  s.exit_status = kCampaignFinished;
  EXPECT_NE(s.brief_report().find("\nfinished: journal and data in /j\n"), std::string::npos);
  CampaignStatus st;
  st.campaign_id = "c1";
  st.journal_dir = "/j";
  st.state = s.status;
  st.state.paused = true, st.state.runs = 1;
  st.events = 9;
  EXPECT_EQ(st.brief_report(),
            "campaign c1 (journal /j): 5 waypoints\n  measured 2, skipped 1, failed 0, pending 2 (60% done)\n"
            "  state: paused (run `metrobot campaign resume`); 1 run(s), 9 journal events\n"
            "  skipped 1: ik: no solution\n");
}

TEST(CampaignRunStage, ConfigRoundTripsThroughTheArchiveAndTheRegistryNamesBadKeys) {
  const std::string yaml =
      "campaign: {id: ring, seed: 3}\nrobot: {urdf: panda}\ncell: cell.yaml\n"
      "trajectory: {type: joints, waypoints: [[0, 0.5], [0.1, 0.2]]}\n"
      "execution: {velocity_scaling: 0.5, measure_retries: 1}\n"
      "driver: {type: simulated, time_scale: 0.01}\ndevice: {type: simulated, settle_time_s: 0.25, seed: 7}\n";
  const CampaignConfig c = read(yaml);
  EXPECT_EQ(c.id, "ring");
  EXPECT_EQ(c.seed, 3u);
  EXPECT_EQ(c.execution.velocity_scaling, 0.5);
  EXPECT_EQ(c.execution.measure_retries, 1);
  EXPECT_EQ(c.execution.move_retries, 2);  // the default
  EXPECT_EQ(c.trajectory["waypoints"][0][1], 0.5);
  EXPECT_EQ(c.device_section["seed"], 7);
  EXPECT_TRUE(c.device_section["seed"].is_number_integer());
  const CampaignConfig again = read(config::write_config(c));
  EXPECT_EQ(config::write_config(again), config::write_config(c));
  EXPECT_EQ(again.device_section, c.device_section);
  EXPECT_EQ(again.trajectory, c.trajectory);
  EXPECT_EQ(again.cell, "cell.yaml");
  // the id's default is the caller's (the file's stem)
  EXPECT_EQ(read("robot: {urdf: panda}\n").id, "stem");
  EXPECT_EQ(read("robot: {urdf: panda, home: [0, 0.5]}\n").robot.home, (std::vector<double>{0, 0.5}));
  EXPECT_THROW(read("robot: {tool_link: x}\n"), InputError);  // urdf is required
  // the registry checks the sections: its errors name the key
  CampaignConfig bad = read("robot: {urdf: panda}\ndevice: {type: simulated, colour: red}\n");
  try {
    bad.resolve_hardware("c.yaml", "");
    ADD_FAILURE() << "unknown device key accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "device.colour");
  }
  CampaignConfig ok = read(yaml);
  ok.resolve_hardware("c.yaml", "");
  EXPECT_EQ(ok.to_json()["device"]["settle_time_s"], 0.25);
  EXPECT_EQ(ok.to_json()["device"]["time_scale"], 0.01);  // the driver's
  ok.id = "a/b";
  EXPECT_THROW(ok.validate(), InputError);
}

TEST(CampaignRunStage, ACorruptRecordIsRefusedNamingTheKey) {
  CampaignPlan p;
  p.robot_urdf = "/x/panda.urdf", p.tool_link = "t", p.dof = 1;
  p.home = Eigen::VectorXd::Zero(1);
  json rec = campaign_record_fields(p, "/x/c.yaml", "campaign: {}\n");
  rec["format"] = "metrobot-campaign/2";
  rec["definition"] = {{"campaign_id", "c"}, {"waypoints", json::array()}};
  rec["inputs"] = json::array();
  rec["inputs_hash"] = "h";
  const CampaignRecord r = campaign_record_from_json(rec, "/j/campaign.json", "metrobot-campaign/2");
  EXPECT_EQ(r.config_text, "campaign: {}\n");
  EXPECT_EQ(r.plan.robot_urdf, "/x/panda.urdf");
  rec["plan"]["dof"] = 2;  // no longer the plan its checksum was made of
  try {
    (void)campaign_record_from_json(rec, "/j/campaign.json", "metrobot-campaign/2");
    ADD_FAILURE() << "corrupt plan accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "plan_sha256");
    EXPECT_EQ(e.file(), "/j/campaign.json");
  }
}

TEST(CampaignRunStage, RunsEveryReachableWaypointOnTheSimulatedHardware) {
  const std::string dir = testutil::temp_dir("campaign_stage");
  CampaignConfig cfg = read(
      "campaign: {id: stage}\nrobot: {urdf: panda}\ndriver: {time_scale: 0.001}\n"
      "device: {settle_time_s: 0, measure_time_s: 0}\n");
  cfg.resolve_hardware("c.yaml", "");
  CampaignPlan plan;
  plan.dof = 7;
  plan.home = testutil::home();
  for (int i = 0; i < 3; ++i) {
    PlannedWaypoint w;
    w.id = i;
    w.reachable = i != 1;
    w.reason = i == 1 ? "ik: no solution" : "";
    w.q = testutil::home();
    w.q[0] = 0.1 * i;
    if (w.reachable) w.path = {i == 0 ? plan.home : plan.waypoints[0].q, w.q};
    plan.waypoints.push_back(w);
  }
  dev::DriverConfig driver = cfg.driver;
  driver.q_start = plan.home;
  Hardware hw{dev::make_driver(cfg.driver_type, driver, testutil::panda()),
              dev::make_device(cfg.device_type, cfg.device)};
  exec::Journal journal(dir);
  const CampaignRunSummary s = execute_campaign(cfg, plan, hw, journal, dir, "started", {{"note", 1}}, nullptr);
  EXPECT_EQ(s.exit_status, kCampaignFinished);
  EXPECT_EQ(s.run.measured, 2);
  EXPECT_EQ(s.run.skipped, 1);
  EXPECT_EQ(s.status.total, 3);
  ASSERT_EQ(s.status.skipped.size(), 1u);
  EXPECT_EQ(s.status.skipped[0], (std::pair<int, std::string>{1, "ik: no solution"}));
  ASSERT_FALSE(journal.events().empty());
  EXPECT_EQ(journal.events().front().type, "started");
  EXPECT_EQ(journal.events().front().payload["note"], 1);
  EXPECT_EQ(journal.events().back().type, "finished");
  fs::remove_all(dir);
}

// Every shipped campaign example: read, write the effective config, read
// again: the same configuration (every section and key).
TEST(CampaignRunStage, EveryCampaignExampleRoundTripsThroughTheEffectiveConfig) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(METROBOT_DATA_DIR).parent_path() / "examples")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("campaign-", 0) != 0 || e.path().extension() != ".yaml") continue;
    const std::string path = e.path().string();
    CampaignConfig first;
    first.id = e.path().stem().string();
    first = config::read_config(parse_yaml(testutil::slurp(path), path), path, first);
    const std::string written = config::write_config(first);
    const CampaignConfig second =
        config::read_config(parse_yaml(written, "effective.yaml"), "effective.yaml", CampaignConfig{});
    EXPECT_EQ(config::write_config(second), written) << name;
    EXPECT_EQ(second.id, first.id) << name;
    EXPECT_EQ(second.seed, first.seed) << name;
    EXPECT_EQ(second.execution.to_json(), first.execution.to_json()) << name;
    EXPECT_EQ(second.robot.urdf, first.robot.urdf) << name;
    EXPECT_EQ(second.robot.true_urdf, first.robot.true_urdf) << name;
    EXPECT_EQ(second.robot.tool_link, first.robot.tool_link) << name;
    EXPECT_EQ(second.robot.home, first.robot.home) << name;
    EXPECT_FALSE(first.robot.urdf.empty()) << name;
    EXPECT_EQ(second.cell, first.cell) << name;
    EXPECT_EQ(second.trajectory, first.trajectory) << name;
    EXPECT_EQ(second.driver_section, first.driver_section) << name;
    EXPECT_EQ(second.device_section, first.device_section) << name;
    EXPECT_FALSE(first.trajectory.empty()) << name;
    ++n;
  }
  EXPECT_GE(n, 3);
}
