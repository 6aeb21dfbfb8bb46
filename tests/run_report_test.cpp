#include "multilevel_mapping/base_station/run_report.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

namespace mlm::base_station {
namespace {

StampedPose at(double stamp_s, double x, double y) {
  return {stamp_s, makePose3(Vector3(x, y, 0.0), 0, 0, 0)};
}

// 10 Hz along x at 0.3 m/s for duration_s; `offset_y` added to y from `from_s` to `to_s`.
Trajectory drive(double duration_s, double offset_y = 0.0, double from_s = 0.0, double to_s = 0.0) {
  Trajectory trajectory;
  for (int i = 0; 0.1 * i <= duration_s + 1e-9; ++i) {
    const double t = 0.1 * i;
    const bool off = t >= from_s - 1e-9 && t < to_s - 1e-9;
    trajectory.push_back(at(t, 0.03 * i, off ? offset_y : 0.0));
  }
  return trajectory;
}

YAML::Node write(const std::map<std::string, RobotRunTrajectories>& robots) {
  JsonWriter json;
  json.beginObject();
  writeLocalizationEvents(json, robots, FoundTolerance{}, 0.02);
  writePaperTables(json, robots, 0.02);
  json.endObject();
  return YAML::Load(json.text());
}

TEST(RunReport, KidnapsAndGlobalLocalizationsGetTheirTimeToFind) {
  std::map<std::string, RobotRunTrajectories> robots;
  // The follower is carried 5 m in y at 20 s; its localization follows from 26 s.
  RobotRunTrajectories& follower = robots["follower"];
  follower.ground_truth = drive(60.0);
  for (StampedPose& pose : follower.ground_truth) {
    if (pose.stamp_s >= 20.0 - 1e-9) pose.pose.translation().y() += 5.0;
  }
  follower.localization = follower.ground_truth;
  for (StampedPose& pose : follower.localization) {
    if (pose.stamp_s >= 20.0 - 1e-9 && pose.stamp_s < 26.0 - 1e-9) pose.pose.translation().y() -= 5.0;
  }
  follower.estimate = follower.ground_truth;
  // The leader is localized globally at 10 s and never found.
  RobotRunTrajectories& leader = robots["leader"];
  leader.leader = true;
  leader.ground_truth = drive(60.0);
  leader.localization = drive(60.0, 3.0, 10.0, 100.0);
  leader.global_localizations_s = {10.0};

  const YAML::Node report = write(robots);
  const YAML::Node localization = report["localization"];
  ASSERT_TRUE(localization.IsDefined());
  EXPECT_DOUBLE_EQ(localization["found_within"]["position_m"].as<double>(), 0.25);
  EXPECT_NEAR(localization["kidnap_recover_s"].as<double>(), 6.0, 1e-6);
  EXPECT_TRUE(localization["global_converge_s"].IsNull());  // looked for, not found
  ASSERT_EQ(localization["events"].size(), 2u);
  EXPECT_EQ(localization["events"][0]["robot"].as<std::string>(), "follower");
  EXPECT_EQ(localization["events"][0]["kind"].as<std::string>(), "kidnap");
  EXPECT_NEAR(localization["events"][0]["at_s"].as<double>(), 20.0, 1e-6);
  EXPECT_EQ(localization["events"][1]["kind"].as<std::string>(), "global");
  EXPECT_TRUE(localization["events"][1]["found_after_s"].IsNull());
  // Outside 20 s .. 28 s (found after 6 s, held 2 s) the follower's localization is exact;
  // the leader's is never found after 10 s, so only its first 10 s count.
  const YAML::Node tracking = localization["tracking"];
  EXPECT_NEAR(tracking["follower"]["ate_rmse_m"]["y"].as<double>(), 0.0, 1e-9);
  EXPECT_NEAR(tracking["follower"]["samples"].as<int>(), 601 - 80, 1);
  EXPECT_NEAR(tracking["leader"]["samples"].as<int>(), 100, 1);
}

TEST(RunReport, NoEventNoLocalizationSection) {
  std::map<std::string, RobotRunTrajectories> robots;
  robots["follower"].ground_truth = drive(10.0);
  robots["follower"].localization = drive(10.0);
  EXPECT_FALSE(write(robots)["localization"].IsDefined());
}

TEST(RunReport, PaperTablesPerRoleAndPooledOverBothRobots) {
  std::map<std::string, RobotRunTrajectories> robots;
  RobotRunTrajectories& follower = robots["follower"];
  follower.ground_truth = drive(60.0);
  follower.estimate = drive(60.0, 0.02, 0.0, 100.0);
  follower.localization = drive(60.0, 0.04, 0.0, 100.0);
  RobotRunTrajectories& leader = robots["leader"];
  leader.leader = true;
  leader.ground_truth = drive(30.0);
  leader.estimate = drive(30.0, 0.01, 0.0, 100.0);
  leader.localization = drive(30.0, 0.1, 0.0, 100.0);

  const YAML::Node tables = write(robots)["paper_tables"];
  ASSERT_TRUE(tables.IsDefined());
  EXPECT_NEAR(tables["table1_scan_registration_rmse_m"]["follower"]["y"].as<double>(), 0.02, 1e-9);
  EXPECT_NEAR(tables["table1_scan_registration_rmse_m"]["leader"]["y"].as<double>(), 0.01, 1e-9);
  EXPECT_DOUBLE_EQ(tables["table1_scan_registration_rmse_m"]["paper"]["follower"]["z"].as<double>(), 0.86);
  EXPECT_NEAR(tables["table2_leader_localization"]["y"].as<double>(), 0.1, 1e-9);
  EXPECT_NEAR(tables["table2_leader_localization"]["time_min"].as<double>(), 0.5, 1e-9);
  EXPECT_NEAR(tables["table3_follower_localization"]["y"].as<double>(), 0.04, 1e-9);
  EXPECT_FALSE(tables["table3_follower_localization"]["z"].IsDefined());  // the paper's x, y
  // 601 follower poses at 0.04 m and 301 leader poses at 0.1 m, pooled.
  const double pooled = std::sqrt((601 * 0.04 * 0.04 + 301 * 0.1 * 0.1) / 902.0);
  EXPECT_NEAR(tables["table4_multi_robot"]["y"].as<double>(), pooled, 1e-9);
  EXPECT_NEAR(tables["table4_multi_robot"]["time_min"].as<double>(), 1.5, 1e-9);
  EXPECT_DOUBLE_EQ(tables["table4_multi_robot"]["paper"]["y"].as<double>(), 0.37);
}

TEST(RunReport, ARunWithoutALeaderHasNoLeaderTable) {
  std::map<std::string, RobotRunTrajectories> robots;
  robots["follower"].ground_truth = drive(10.0);
  robots["follower"].localization = drive(10.0);
  const YAML::Node tables = write(robots)["paper_tables"];
  EXPECT_FALSE(tables["table2_leader_localization"].IsDefined());
  EXPECT_TRUE(tables["table3_follower_localization"].IsDefined());
  EXPECT_FALSE(tables["table1_scan_registration_rmse_m"].IsDefined());  // no own estimate
}

}  // namespace
}  // namespace mlm::base_station
