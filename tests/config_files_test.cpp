// Every shipped config and world file loads through the loader its node uses.
#include "multilevel_mapping/base_station/node_config.hpp"
#include "multilevel_mapping/follower/node_config.hpp"
#include "multilevel_mapping/leader/node_config.hpp"
#include "multilevel_mapping/sim/node_config.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace mlm {
namespace {

const std::string kSource = MLM_SOURCE_DIR;

base_station::BaseStationNodeConfig loadBaseStationParams(const std::string& yaml) {
  ConfigReader reader = ConfigReader::fromString(yaml, "base_station params");
  base_station::BaseStationNodeConfig config;
  base_station::loadBaseStationNodeConfig(reader, config);
  return config;
}

TEST(ConfigFiles, FollowerYamlLoads) {
  ConfigReader reader = ConfigReader::fromFile(kSource + "/config/follower.yaml");
  follower::FollowerNodeConfig config;
  follower::loadFollowerNodeConfig(reader, "follower", config);
  EXPECT_EQ(config.map_frame, "follower/map");
  EXPECT_DOUBLE_EQ(config.mapper.resolution_m, 0.05);
}

TEST(ConfigFiles, LeaderYamlLoads) {
  ConfigReader reader = ConfigReader::fromFile(kSource + "/config/leader.yaml");
  leader::LeaderNodeConfig config;
  leader::loadLeaderNodeConfig(reader, "leader", config);
  EXPECT_EQ(config.map_frame, "leader/map");
  EXPECT_DOUBLE_EQ(config.mapper.preprocess.voxel_m, 0.1);
  EXPECT_EQ(config.mapper.preprocess.max_points, config.max_cloud_points);
}

TEST(ConfigFiles, BaseStationYamlLoads) {
  ConfigReader reader = ConfigReader::fromFile(kSource + "/config/base_station.yaml");
  base_station::BaseStationNodeConfig config;
  base_station::loadBaseStationNodeConfig(reader, config);
  EXPECT_EQ(config.robots, std::vector<std::string>{"follower"});
}

TEST(ConfigFiles, SimYamlLoads) {
  ConfigReader reader = ConfigReader::fromFile(kSource + "/config/sim.yaml");
  sim::SimNodeConfig config;
  sim::loadSimNodeConfig(reader, false, config);
  EXPECT_EQ(config.sim.lidar2d.beams, 720);
  EXPECT_EQ(config.sim.seed, 1u);
}

TEST(ConfigFiles, EveryBuiltInWorldLoads) {
  int worlds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kSource + "/sim/worlds")) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(sim::loadWorld(entry.path().string())) << entry.path();
    ++worlds;
  }
  EXPECT_GE(worlds, 1);
}

TEST(ConfigFiles, AMisspelledParameterIsNamed) {
  ConfigReader reader = ConfigReader::fromString("mapper: {resolution: 0.1}", "follower params");
  follower::FollowerNodeConfig config;
  EXPECT_EQ(test::inputErrorOf([&] { follower::loadFollowerNodeConfig(reader, "follower", config); }),
            "follower params: mapper: resolution: unknown key");
}

TEST(ConfigFiles, TheLevelSourceIsOneRobotInRobotsOrAFile) {
  const auto load = loadBaseStationParams;
  EXPECT_EQ(load("robots: [follower, leader]\nlocalization: {ramps_robot: leader}\n")
                .localization.ramps_robot, "leader");
  EXPECT_EQ(test::inputErrorOf([&] {
              load("robots: [follower]\ndiscovery: {enabled: false}\nlocalization: {ramps_robot: leader}\n");
            }),
            "base_station params: localization: ramps_robot: leader is not in robots (and discovery is off)");
  // With discovery the robot may announce itself later.
  EXPECT_EQ(load("robots: [follower]\nlocalization: {ramps_robot: leader}\n").localization.ramps_robot,
            "leader");
  EXPECT_NE(test::inputErrorOf([&] {
              load("robots: [follower, leader]\n"
                   "localization: {ramps_robot: leader, level_layout_file: w.yaml}\n");
            }).find("localization: ramps_robot: set either it or level_layout_file"),
            std::string::npos);
  ConfigReader leader = ConfigReader::fromString("ramps_period_s: 0\n", "leader params");
  leader::LeaderNodeConfig leader_config;
  EXPECT_EQ(test::inputErrorOf([&] { leader::loadLeaderNodeConfig(leader, "leader", leader_config); }),
            "leader params: ramps_period_s: must be positive");
}

TEST(ConfigFiles, WithoutDiscoveryTheRobotsAreListed) {
  const auto load = loadBaseStationParams;
  const base_station::BaseStationNodeConfig discovered =
      load("robots: []\nlocalization: {robots: []}\ndiscovery: {wait_for_robots: 4, localize: false}\n");
  EXPECT_TRUE(discovered.robots.empty());
  EXPECT_TRUE(discovered.discovery.enabled);
  EXPECT_FALSE(discovered.discovery.localize);
  EXPECT_EQ(discovered.discovery.wait_for_robots, 4);
  EXPECT_EQ(test::inputErrorOf([&] { load("robots: []\ndiscovery: {enabled: false}\n"); }),
            "base_station params: robots: list at least one robot namespace, or set discovery/enabled");
  EXPECT_EQ(test::inputErrorOf([&] {
              load("robots: [f1]\ndiscovery: {enabled: false}\nlocalization: {robots: [f2]}\n");
            }),
            "base_station params: localization: robots: f2 is not in robots (and discovery is off)");
  EXPECT_EQ(test::inputErrorOf([&] { load("robots: [/f1]\n"); }),
            "base_station params: robots: '/f1' is not a namespace without its leading slash");
  EXPECT_EQ(test::inputErrorOf([&] { load("discovery: {wait_for_robots: -1}\n"); }),
            "base_station params: discovery: wait_for_robots: must not be negative");
}

TEST(ConfigFiles, TheDrivenRampsAndTheHeightCheckAreReadAndABadValueNamed) {
  const base_station::BaseStationNodeConfig config = loadBaseStationParams(
      "localization: {max_height_mismatch_m: 0.5, traversed_ramps: {width_m: 1.5, landing_m: 0.5}}\n");
  EXPECT_DOUBLE_EQ(config.localization.height_check.max_mismatch_m, 0.5);
  EXPECT_DOUBLE_EQ(config.localization.traversed_ramps.width_m, 1.5);
  EXPECT_DOUBLE_EQ(config.localization.traversed_ramps.landing_m, 0.5);
  EXPECT_EQ(test::inputErrorOf([] { loadBaseStationParams("localization: {traversed_ramps: {width_m: 0}}\n"); }),
            "base_station params: localization: traversed_ramps: width_m: must be positive, not 0.000000");
  EXPECT_EQ(test::inputErrorOf([] { loadBaseStationParams("localization: {max_height_mismatch_m: -1}\n"); }),
            "base_station params: localization: max_height_mismatch_m: must not be negative");
}

TEST(ConfigFiles, TheCheckpointSectionIsReadAndABadValueNamed) {
  const auto load = [](const std::string& yaml) { return loadBaseStationParams(yaml).checkpoint; };
  const checkpoint::CheckpointConfig checkpoint =
      load("checkpoint: {dir: /tmp/c, period_s: 5, resume: false, max_age_s: 30}\n");
  EXPECT_EQ(checkpoint.dir, "/tmp/c");
  EXPECT_DOUBLE_EQ(checkpoint.period_s, 5.0);
  EXPECT_FALSE(checkpoint.resume);
  EXPECT_DOUBLE_EQ(checkpoint.max_age_s, 30.0);
  EXPECT_EQ(load("robots: [follower]\n").dir, "");  // none unless asked for
  EXPECT_EQ(test::inputErrorOf([&] { load("checkpoint: {period_s: 0}\n"); }),
            "base_station params: checkpoint: period_s: must be positive");
  EXPECT_EQ(test::inputErrorOf([&] { load("checkpoint: {max_age_s: -1}\n"); }),
            "base_station params: checkpoint: max_age_s: must not be negative");
  EXPECT_EQ(test::inputErrorOf([&] { load("checkpoint: {folder: /tmp}\n"); }),
            "base_station params: checkpoint: folder: unknown key");
}

TEST(ConfigFiles, TheFollowerReadsTheSameCheckpointSection) {
  auto load = [](const std::string& yaml) {
    ConfigReader reader = ConfigReader::fromString(yaml, "follower params");
    follower::FollowerNodeConfig config;
    follower::loadFollowerNodeConfig(reader, "follower", config);
    return config.checkpoint;
  };
  const checkpoint::CheckpointConfig checkpoint = load("checkpoint: {dir: /tmp/f, period_s: 2}\n");
  EXPECT_EQ(checkpoint.dir, "/tmp/f");
  EXPECT_DOUBLE_EQ(checkpoint.period_s, 2.0);
  EXPECT_TRUE(checkpoint.resume);
  EXPECT_EQ(load("drive: false\n").dir, "");  // none unless asked for
  EXPECT_EQ(test::inputErrorOf([&] { load("checkpoint: {period_s: -2}\n"); }),
            "follower params: checkpoint: period_s: must be positive");
}

}  // namespace
}  // namespace mlm
