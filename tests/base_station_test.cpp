#include "multilevel_mapping/base_station/base_station.hpp"
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/trajectory.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>

namespace mlm::base_station {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mlm_base_station_test_" + name);
  fs::remove_all(dir);
  return dir;
}

OccupancyGrid markedGrid(LevelId level, double height_m) {
  OccupancyGrid grid(0.05, 40, 40, Pose2::Identity(), level, height_m);
  for (int col = 0; col < 40; ++col) grid.setLogOdds(CellIndex(col, 10), 3.0f);
  return grid;
}

TEST(BaseStation, LevelsMatchByHeightAcrossTheStartPose) {
  BaseStation station{BaseStationConfig{}};
  // The robot starts 1 m up: its level 0 is the map's level 0 (first seen), its level 1 at
  // 1 m above it is a new level at 2 m; a second robot's level at 0.9 m + 1.15 m matches it.
  station.setRobotPose("a", makePose3(Vector3(0, 0, 1.0), 0, 0, 0));
  station.updateGrid("a", 0, markedGrid(0, 0.0));
  station.updateGrid("a", 1, markedGrid(1, 1.0));
  station.setRobotPose("b", makePose3(Vector3(3, 0, 0.9), 0, 0, M_PI / 2));
  station.updateGrid("b", 0, markedGrid(0, 1.15));
  station.updateGrid("c", 0, markedGrid(0, 0.0));  // no start pose: not merged
  EXPECT_FALSE(station.robotPose("c").has_value());
  ASSERT_TRUE(station.robotPose("b").has_value());
  EXPECT_DOUBLE_EQ(station.robotPose("b")->translation().x(), 3.0);
  const auto merged = station.mergeLevels();
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_DOUBLE_EQ(merged.at(0).height_m, 1.0);
  EXPECT_DOUBLE_EQ(merged.at(1).height_m, 2.0);
  EXPECT_EQ(merged.at(1).grid.level(), 1);
  // Level 1 holds the rows of a (along x) and b (rotated: along y at x = 3 - 0.525).
  const OccupancyGrid& upper = merged.at(1).grid;
  EXPECT_GT(upper.logOdds(*upper.cellAt(Vector2(1.0, 0.525))), 0.0f);
  EXPECT_GT(upper.logOdds(*upper.cellAt(Vector2(3.0 - 0.525, 1.0))), 0.0f);
}

TEST(BaseStation, ExportsMapsTrajectoriesAndAReportOfWhatWasMeasured) {
  BaseStation station{BaseStationConfig{}};
  station.setRobotPose("follower", makePose3(Vector3(2.0, 1.0, 0.0), 0, 0, 0));
  station.updateGrid("follower", 0, markedGrid(0, 0.0));
  for (int i = 0; i < 10; ++i) {
    const double t = 0.1 * i;
    // Estimate in the robot's map frame; ground truth in map, off by 0.1 m in y.
    station.addEstimate("follower", t, makePose3(Vector3(t, 0.0, 0.0), 0, 0, 0));
    station.addGroundTruth("follower", t, makePose3(Vector3(2.0 + t, 1.1, 0.0), 0, 0, 0));
    // The base station's own localization, 0.05 m off in x.
    station.addLocalization("follower", t, makePose3(Vector3(2.05 + t, 1.1, 0.0), 0, 0, 0));
  }
  station.addTimings("follower_scan", {1.0, 2.0, 3.0});
  station.addBytesReceived("follower", 1234);
  const fs::path dir = freshDir("export");
  RunInfo info;
  info.world = "unit";
  info.seed = 7;
  info.wall_time_s = 1.5;
  station.exportRun(dir.string(), info);

  EXPECT_TRUE(fs::exists(dir / "map_level_0.yaml"));
  EXPECT_TRUE(fs::exists(dir / "map_level_0.pgm"));
  const Trajectory estimate = readTum((dir / "trajectories/follower_estimate.tum").string());
  ASSERT_EQ(estimate.size(), 10u);
  EXPECT_NEAR(estimate[3].pose.translation().x(), 2.3, 1e-9);
  EXPECT_TRUE(fs::exists(dir / "trajectories/follower_ground_truth.tum"));

  const YAML::Node report = YAML::LoadFile((dir / "report.json").string());
  EXPECT_EQ(report["world"].as<std::string>(), "unit");
  EXPECT_EQ(report["seed"].as<int>(), 7);
  EXPECT_FALSE(report["sim_time_s"].IsDefined());  // not measured: absent, not zero
  const YAML::Node ate = report["robots"]["follower"]["ate_rmse_m"];
  EXPECT_NEAR(ate["x"].as<double>(), 0.0, 1e-9);
  EXPECT_NEAR(ate["y"].as<double>(), 0.1, 1e-9);
  EXPECT_NEAR(ate["xyz"].as<double>(), 0.1, 1e-9);
  EXPECT_EQ(report["robots"]["follower"]["samples"].as<int>(), 10);
  const YAML::Node localization = report["robots"]["follower"]["localization"];
  EXPECT_NEAR(localization["ate_rmse_m"]["x"].as<double>(), 0.05, 1e-9);
  EXPECT_NEAR(localization["ate_rmse_m"]["y"].as<double>(), 0.0, 1e-9);
  EXPECT_EQ(localization["samples"].as<int>(), 10);
  EXPECT_EQ(readTum((dir / "trajectories/follower_localization.tum").string()).size(), 10u);
  for (const char* figure : {"map_level_0.png", "follower_map_level_0.png", "error_over_time.png"}) {
    EXPECT_GT(fs::file_size(dir / "figures" / figure), 1000u) << figure;
  }
  EXPECT_EQ(report["robots"]["follower"]["levels_visited"][0].as<int>(), 0);
  EXPECT_EQ(report["bytes_sent"]["follower"].as<int>(), 1234);
  EXPECT_DOUBLE_EQ(report["timings_ms"]["follower_scan"]["median"].as<double>(), 2.0);

  const LoadedMap map = readMap((dir / "map_level_0.yaml").string());
  const auto cell = map.grid.cellAt(Vector2(2.0 + 0.5, 1.0 + 0.525));
  ASSERT_TRUE(cell.has_value());
  EXPECT_EQ(map.grid.state(*cell), CellState::kOccupied);
}

TEST(BaseStation, ExportIntoAnUnwritablePlaceIsAnInputError) {
  BaseStation station{BaseStationConfig{}};
  EXPECT_THROW(station.exportRun("/proc/mlm_cannot_write_here", RunInfo{}), InputError);
}

}  // namespace
}  // namespace mlm::base_station
