#include "multilevel_mapping/base_station/base_station.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/common/map_io.hpp"
#include "multilevel_mapping/common/trajectory.hpp"
#include "mcl_test_world.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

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
  // Queued again by the robot (a restart without its link bookkeeping): one pose per stamp.
  EXPECT_FALSE(station.addEstimate("follower", 0.1 * 3, makePose3(Vector3(9.0, 0.0, 0.0), 0, 0, 0)));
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
  EXPECT_FALSE(report["link"].IsDefined());  // no robot used the link
  EXPECT_DOUBLE_EQ(report["timings_ms"]["follower_scan"]["median"].as<double>(), 2.0);

  const LoadedMap map = readMap((dir / "map_level_0.yaml").string());
  const auto cell = map.grid.cellAt(Vector2(2.0 + 0.5, 1.0 + 0.525));
  ASSERT_TRUE(cell.has_value());
  EXPECT_EQ(map.grid.state(*cell), CellState::kOccupied);
}

// Over a lossy link a resent pose comes after newer ones: it takes its place in time. The link's
// figures go to report.json's `link`.
TEST(BaseStation, LatePosesTakeTheirPlaceAndTheLinkIsReported) {
  BaseStation station{BaseStationConfig{}};
  station.setRobotPose("follower", makePose3(Vector3(0.0, 0.0, 0.0), 0, 0, 0));
  station.updateGrid("follower", 0, markedGrid(0, 0.0));
  for (int i = 0; i < 10; ++i) {
    station.addGroundTruth("follower", 0.1 * i, makePose3(Vector3(0.1 * i, 0.0, 0.0), 0, 0, 0));
  }
  for (int i : {0, 1, 2, 5, 6, 3, 7, 4, 8, 9}) {
    station.addEstimate("follower", 0.1 * i, makePose3(Vector3(0.1 * i, 0.0, 0.0), 0, 0, 0));
  }
  link::LinkFigures link;
  link.robot_bytes_sent = 5000;
  link.bytes_received = 4000;
  link.packets_resent = 12;
  link.duplicates = 3;
  link.raw_sensor_bytes = 50000;
  link.first_stamp_s = 2.0;
  link.last_stamp_s = 12.0;
  station.setLinkFigures("follower", link);
  station.addBytesReceived("follower", 100);  // its timings, straight
  const fs::path dir = freshDir("link");
  RunInfo info;
  station.exportRun(dir.string(), info);
  const Trajectory estimate = readTum((dir / "trajectories/follower_estimate.tum").string());
  ASSERT_EQ(estimate.size(), 10u);
  for (std::size_t i = 1; i < estimate.size(); ++i) EXPECT_LT(estimate[i - 1].stamp_s, estimate[i].stamp_s);
  const YAML::Node report = YAML::LoadFile((dir / "report.json").string());
  EXPECT_NEAR(report["robots"]["follower"]["ate_rmse_m"]["xyz"].as<double>(), 0.0, 1e-12);
  const YAML::Node figures = report["link"]["follower"];
  EXPECT_EQ(figures["bytes_sent"].as<int>(), 5000);
  EXPECT_EQ(figures["bytes_received"].as<int>(), 4000);
  EXPECT_EQ(figures["packets_resent"].as<int>(), 12);
  EXPECT_EQ(figures["duplicates_discarded"].as<int>(), 3);
  EXPECT_EQ(figures["raw_scan_bytes"].as<int>(), 50000);
  EXPECT_DOUBLE_EQ(figures["bytes_sent_per_s"].as<double>(), 500.0);
  EXPECT_DOUBLE_EQ(figures["sent_over_raw"].as<double>(), 0.1);
  EXPECT_EQ(report["bytes_sent"]["follower"].as<int>(), 4100);  // the link's and the rest
}

TEST(BaseStation, ALevelTooLargeToMergeKeepsItsPreviousMerge) {
  BaseStationConfig config;
  config.max_merged_cells = 100000;
  BaseStation station{config};
  station.setRobotPose("a", Pose3::Identity());
  station.updateGrid("a", 0, markedGrid(0, 0.0));
  ASSERT_EQ(station.mergeLevels().at(0).grid.width(), 40);
  EXPECT_TRUE(station.takeWarnings().empty());
  // A second robot placed 1 km away on the same level would need 4 * 10^8 cells.
  station.setRobotPose("b", makePose3(Vector3(1000.0, 1000.0, 0.0), 0, 0, 0));
  station.updateGrid("b", 0, markedGrid(0, 0.0));
  const auto merged = station.mergeLevels();
  ASSERT_EQ(merged.count(0), 1u);
  EXPECT_EQ(merged.at(0).grid.width(), 40);  // the previous merge, not lost
  const auto warnings = station.takeWarnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("above the limit"), std::string::npos) << warnings[0];
  EXPECT_TRUE(station.takeWarnings().empty());
}

TEST(BaseStation, ExportIntoAnUnwritablePlaceIsAnInputError) {
  BaseStation station{BaseStationConfig{}};
  EXPECT_THROW(station.exportRun("/proc/mlm_cannot_write_here", RunInfo{}), InputError);
}

// --- Unknown-start merging: a floor plan seen by robots whose map frames lie anywhere. ---

using test::Segment;

// Rooms off a corridor, doors in every room wall and a few boxes (no symmetry), inside
// [0, 16] x [0, 10].
std::vector<Segment> officeWalls() {
  std::vector<Segment> walls;
  const auto add = [&](double x0, double y0, double x1, double y1) {
    walls.push_back({Vector2(x0, y0), Vector2(x1, y1)});
  };
  add(0, 0, 16, 0); add(16, 0, 16, 10); add(16, 10, 0, 10); add(0, 10, 0, 0);
  add(0, 4, 1.5, 4); add(2.5, 4, 5.5, 4); add(6.5, 4, 9, 4); add(10, 4, 16, 4);
  add(0, 6, 3, 6); add(4, 6, 11, 6); add(12, 6, 14.5, 6); add(15.5, 6, 16, 6);
  add(3, 0, 3, 4); add(7, 0, 7, 4); add(12, 0, 12, 2.5);
  add(5, 6, 5, 10); add(8.5, 6, 8.5, 8); add(8.5, 9, 8.5, 10); add(13, 6, 13, 10);
  add(1, 1, 2, 1); add(2, 1, 2, 2); add(9.5, 8, 10.5, 8); add(10.5, 8, 10.5, 8.6);
  add(14, 1, 15, 1.5);
  return walls;
}

// A hall with slanted walls inside [0, 12] x [0, 12], nothing like the office.
std::vector<Segment> otherWalls() {
  std::vector<Segment> walls = test::box(0, 0, 12, 12);
  for (const auto& [x0, y0, x1, y1] : std::vector<std::array<double, 4>>{
           {2, 2, 6, 5}, {7, 9, 10, 3}, {1, 8, 4, 11}, {8, 1, 11, 1.5}}) {
    walls.push_back({Vector2(x0, y0), Vector2(x1, y1)});
  }
  return walls;
}

// A robot's start-level grid: the grid frame at `origin` in the robot's map frame, which lies at
// T_world_robotmap. Cells whose centre (in the world) lies in [seen_min, seen_max] see the plan:
// near a wall occupied, inside [inside_min, inside_max] free; the rest unknown.
OccupancyGrid robotGrid(const std::vector<Segment>& walls, const Pose2& T_world_robotmap,
                        const Pose2& origin, int size, const Vector2& seen_min,
                        const Vector2& seen_max, const Vector2& inside_max,
                        double resolution = 0.05) {
  OccupancyGrid grid(resolution, size, size, origin);
  const Pose2 T_world_grid = T_world_robotmap * origin;
  for (int row = 0; row < size; ++row) {
    for (int col = 0; col < size; ++col) {
      const Vector2 p = T_world_grid * Vector2((col + 0.5) * resolution, (row + 0.5) * resolution);
      if ((p.array() < seen_min.array()).any() || (p.array() > seen_max.array()).any()) continue;
      double nearest = INFINITY;
      for (const Segment& wall : walls) {
        nearest = std::min(nearest, test::distanceToSegment(p, wall));
      }
      if (nearest < 0.6 * resolution) {
        grid.setLogOdds(CellIndex(col, row), 3.5f);
      } else if ((p.array() > 0.0).all() && (p.array() < inside_max.array()).all()) {
        grid.setLogOdds(CellIndex(col, row), -2.0f);
      }
    }
  }
  return grid;
}

// Robot a starts at 1 m height with a known pose and sees the west of the office; robot b's map
// frame is turned by 70 degrees and shifted, and b sees the east (half of it in common).
const Pose3 kTruthA = makePose3(Vector3(-0.5, -0.5, 1.0), 0, 0, 0);
const Pose2 kTruthB = makePose2(10.75, 5.0, 70.0 * M_PI / 180.0) * makePose2(-4.0, -3.0, 0.0);

OccupancyGrid gridA() {
  return robotGrid(officeWalls(), toPose2(kTruthA), Pose2::Identity(), 240, Vector2(-1, -1),
                   Vector2(11, 11), Vector2(16, 10));
}

OccupancyGrid gridB(double resolution = 0.05) {
  const int size = static_cast<int>(std::lround(15.0 / resolution));
  return robotGrid(officeWalls(), kTruthB, makePose2(-3.5, -4.5, 0.0), size, Vector2(5, -1),
                   Vector2(17, 11), Vector2(16, 10), resolution);
}

OccupancyGrid unrelatedGrid() {
  return robotGrid(otherWalls(), makePose2(-0.5, -0.5, 0.0), Pose2::Identity(), 260,
                   Vector2(-1, -1), Vector2(13, 13), Vector2(12, 12));
}

// Errors of T_map_robotmap against the truth: yaw [deg] and the shift of b's grid centre [cells].
double yawErrorDeg(const Pose3& estimate, const Pose2& truth) {
  return std::abs(yawOf(truth.inverse() * toPose2(estimate))) * 180.0 / M_PI;
}
double shiftErrorCells(const Pose3& estimate, const Pose2& truth) {
  const Vector2 centre = makePose2(-3.5, -4.5, 0.0) * Vector2(7.5, 7.5);
  return (toPose2(estimate) * centre - truth * centre).norm() / 0.05;
}

bool occupiedNear(const OccupancyGrid& grid, const Vector2& point_in_map) {
  for (double dx : {-0.05, 0.0, 0.05}) {
    for (double dy : {-0.05, 0.0, 0.05}) {
      const auto cell = grid.cellAt(point_in_map + Vector2(dx, dy));
      if (cell && grid.state(*cell) == CellState::kOccupied) return true;
    }
  }
  return false;
}

const MergeStatus* statusOf(const std::vector<MergeStatus>& statuses, const std::string& robot) {
  for (const MergeStatus& status : statuses) {
    if (status.robot == robot) return &status;
  }
  return nullptr;
}

TEST(BaseStationAlignment, PlacesARobotWithoutAStartPoseAndLeavesAnUnrelatedOneOut) {
  BaseStation station{BaseStationConfig{}};
  station.setRobotPose("a", kTruthA);
  station.updateGrid("a", 0, gridA());
  station.updateGrid("b", 0, gridB());
  station.updateGrid("c", 0, unrelatedGrid());
  // The east wall (x = 16) is seen by b only.
  EXPECT_FALSE(occupiedNear(station.mergeLevels().at(0).grid, Vector2(16.0, 5.0)));
  EXPECT_TRUE(station.mergeStatus().empty());

  station.alignUnknownRobots(0.0);
  const auto T_map_bmap = station.robotPose("b");
  ASSERT_TRUE(T_map_bmap.has_value());
  EXPECT_LT(yawErrorDeg(*T_map_bmap, kTruthB), 1.0);
  EXPECT_LT(shiftErrorCells(*T_map_bmap, kTruthB), 2.0);
  EXPECT_NEAR(T_map_bmap->translation().z(), 1.0, 1e-9);  // b's level 0 is a's level 0
  EXPECT_FALSE(station.robotPose("c").has_value());

  const std::vector<MergeStatus> statuses = station.mergeStatus();
  ASSERT_EQ(statuses.size(), 2u);  // a's start is known and not verified by default
  const MergeStatus* b = statusOf(statuses, "b");
  ASSERT_NE(b, nullptr);
  EXPECT_TRUE(b->merged) << b->reason;
  EXPECT_FALSE(b->known_start);
  EXPECT_GE(b->acceptance_index, 0.9);
  EXPECT_GT(b->hypotheses, 0);
  EXPECT_TRUE(b->reason.empty());
  EXPECT_FALSE(b->rotation_error_deg.has_value());
  EXPECT_EQ(b->level, 0);
  const MergeStatus* c = statusOf(statuses, "c");
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->merged);
  EXPECT_FALSE(c->reason.empty());

  const auto merged = station.mergeLevels();
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_TRUE(occupiedNear(merged.at(0).grid, Vector2(16.0, 5.0)));
  EXPECT_TRUE(occupiedNear(merged.at(0).grid, Vector2(0.0, 5.0)));  // a's west wall

  const fs::path dir = freshDir("merge");
  station.exportRun(dir.string(), RunInfo{});
  const YAML::Node merge = YAML::LoadFile((dir / "report.json").string())["merge"];
  ASSERT_TRUE(merge.IsDefined());
  EXPECT_EQ(merge["pairs"].as<int>(), 2);
  EXPECT_EQ(merge["merged"].as<int>(), 1);
  const YAML::Node report_b = merge["robots"]["b"];
  EXPECT_GE(report_b["acceptance_index"].as<double>(), 0.9);
  EXPECT_GT(report_b["hypotheses"].as<int>(), 0);
  EXPECT_FALSE(report_b["known_start"].as<bool>());
  EXPECT_FALSE(report_b["reason"].IsDefined());
  EXPECT_FALSE(report_b["rotation_error_deg"].IsDefined());  // not measured: absent
  EXPECT_FALSE(report_b["translation_error_cells"].IsDefined());
  EXPECT_FALSE(merge["robots"]["c"]["reason"].as<std::string>().empty());
  EXPECT_FALSE(merge["robots"]["a"].IsDefined());
}

TEST(BaseStationAlignment, RetriesARejectedRobotOnlyAfterThePeriodAndWithANewGrid) {
  BaseStationConfig config;
  config.align_retry_period_s = 10.0;
  BaseStation station{config};
  station.setRobotPose("a", kTruthA);
  station.updateGrid("a", 0, gridA());
  station.updateGrid("b", 0, unrelatedGrid());
  station.alignUnknownRobots(0.0);
  ASSERT_EQ(station.mergeStatus().size(), 1u);
  EXPECT_FALSE(station.mergeStatus()[0].merged);

  station.updateGrid("b", 0, gridB());
  station.alignUnknownRobots(5.0);  // too soon
  EXPECT_FALSE(station.robotPose("b").has_value());
  station.alignUnknownRobots(10.5);
  const auto T_map_bmap = station.robotPose("b");
  ASSERT_TRUE(T_map_bmap.has_value());
  EXPECT_LT(yawErrorDeg(*T_map_bmap, kTruthB), 1.0);

  // Accepted is final: a later grid does not move the robot.
  station.updateGrid("b", 0, unrelatedGrid());
  station.alignUnknownRobots(100.0);
  EXPECT_TRUE(station.robotPose("b")->isApprox(*T_map_bmap));
  EXPECT_TRUE(station.mergeStatus()[0].merged);
}

TEST(BaseStationAlignment, VerifiesKnownStartsAgainstTheOtherKnownStarts) {
  BaseStationConfig config;
  config.verify_known_starts = true;
  BaseStation station{config};
  const Pose3 truth_b = makePose3(
      Vector3(kTruthB.translation().x(), kTruthB.translation().y(), 1.0), 0, 0, yawOf(kTruthB));
  station.setRobotPose("a", kTruthA);
  station.updateGrid("a", 0, gridA());
  station.setRobotPose("b", truth_b);
  station.updateGrid("b", 0, gridB());
  station.alignUnknownRobots(0.0);

  const std::vector<MergeStatus> statuses = station.mergeStatus();
  ASSERT_EQ(statuses.size(), 2u);
  for (const MergeStatus& status : statuses) {
    EXPECT_TRUE(status.known_start) << status.robot;
    EXPECT_TRUE(status.merged) << status.robot << ": " << status.reason;
    ASSERT_TRUE(status.rotation_error_deg.has_value()) << status.robot;
    ASSERT_TRUE(status.translation_error_cells.has_value()) << status.robot;
    EXPECT_LT(*status.rotation_error_deg, 1.0) << status.robot;
    EXPECT_LT(*status.translation_error_cells, 2.0) << status.robot;
  }
  EXPECT_TRUE(station.robotPose("b")->isApprox(truth_b));  // a check never moves a known start

  const fs::path dir = freshDir("verify");
  station.exportRun(dir.string(), RunInfo{});
  const YAML::Node merge = YAML::LoadFile((dir / "report.json").string())["merge"];
  EXPECT_EQ(merge["pairs"].as<int>(), 2);
  EXPECT_EQ(merge["merged"].as<int>(), 2);
  EXPECT_TRUE(merge["robots"]["b"]["known_start"].as<bool>());
  EXPECT_LT(merge["robots"]["b"]["rotation_error_deg"].as<double>(), 1.0);
  EXPECT_LT(merge["robots"]["b"]["translation_error_cells"].as<double>(), 2.0);
}

TEST(BaseStationAlignment, BadGridsGiveAReasonAndKeepTheMergedMapOfTheOthers) {
  BaseStation station{BaseStationConfig{}};
  station.setRobotPose("a", kTruthA);
  station.updateGrid("a", 0, gridA());
  station.updateGrid("coarse", 0, gridB(0.1));
  station.updateGrid("empty", 0, OccupancyGrid(0.05, 0, 0, Pose2::Identity()));
  station.updateGrid("unknown", 0, OccupancyGrid(0.05, 100, 100, Pose2::Identity()));
  station.alignUnknownRobots(0.0);

  const std::vector<MergeStatus> statuses = station.mergeStatus();
  ASSERT_EQ(statuses.size(), 3u);
  for (const MergeStatus& status : statuses) {
    EXPECT_FALSE(status.merged) << status.robot;
    EXPECT_FALSE(status.reason.empty()) << status.robot;
    EXPECT_FALSE(station.robotPose(status.robot).has_value()) << status.robot;
  }
  EXPECT_NE(statusOf(statuses, "coarse")->reason.find("resolution"), std::string::npos);
  EXPECT_NE(statusOf(statuses, "empty")->reason.find("empty"), std::string::npos);
  const auto merged = station.mergeLevels();
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_TRUE(occupiedNear(merged.at(0).grid, Vector2(0.0, 5.0)));
}

TEST(BaseStationAlignment, NothingToAlignAgainstIsNotATry) {
  BaseStation station{BaseStationConfig{}};
  station.updateGrid("b", 0, gridB());
  station.alignUnknownRobots(0.0);
  EXPECT_TRUE(station.mergeStatus().empty());
  EXPECT_TRUE(station.mergeLevels().empty());

  BaseStationConfig off;
  off.align_unknown_starts = false;
  BaseStation disabled{off};
  disabled.setRobotPose("a", kTruthA);
  disabled.updateGrid("a", 0, gridA());
  disabled.updateGrid("b", 0, gridB());
  disabled.alignUnknownRobots(0.0);
  EXPECT_TRUE(disabled.mergeStatus().empty());
  EXPECT_FALSE(disabled.robotPose("b").has_value());
  const fs::path dir = freshDir("no_merge");
  disabled.exportRun(dir.string(), RunInfo{});
  EXPECT_FALSE(YAML::LoadFile((dir / "report.json").string())["merge"].IsDefined());
}

TEST(BaseStationAlignment, LoadsTheAlignmentSectionAndRejectsItsUnknownKeys) {
  ConfigReader reader(YAML::Load("{resolution_m: 0.05, align_unknown_starts: false, "
                                 "verify_known_starts: true, align_retry_period_s: 3.0, "
                                 "alignment: {min_acceptance: 0.95, angle_bins: 180}}"),
                      "test");
  BaseStationConfig config;
  loadBaseStationConfig(reader, config);
  reader.rejectUnknownKeys();
  EXPECT_FALSE(config.align_unknown_starts);
  EXPECT_TRUE(config.verify_known_starts);
  EXPECT_DOUBLE_EQ(config.align_retry_period_s, 3.0);
  EXPECT_DOUBLE_EQ(config.alignment.min_acceptance, 0.95);
  EXPECT_EQ(config.alignment.angle_bins, 180);

  for (const char* bad : {"{alignment: {min_acceptance: 0.9, nope: 1}}",
                          "{align_retry_period_s: -1.0}"}) {
    ConfigReader bad_reader(YAML::Load(bad), "test");
    BaseStationConfig ignored;
    EXPECT_THROW(loadBaseStationConfig(bad_reader, ignored), InputError) << bad;
  }
}

}  // namespace
}  // namespace mlm::base_station

namespace mlm::base_station {
namespace {

std::string fileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::vector<std::uint8_t> stateOf(const BaseStation& station) {
  bytes::Writer out;
  station.saveState(out);
  return out.data();
}

// A station with a bit of everything: a known start, an aligned robot, one left out, a link,
// trajectories, a global localization and timings.
BaseStation gatheredStation() {
  BaseStation station{BaseStationConfig{}};
  station.setRobotPose("a", kTruthA);
  station.updateGrid("a", 0, gridA());
  station.updateGrid("a", 1, markedGrid(1, 2.5));
  station.updateGrid("b", 0, gridB());
  station.updateGrid("c", 0, unrelatedGrid());
  station.alignUnknownRobots(0.0);
  for (int i = 0; i < 20; ++i) {
    const double t = 0.1 * i;
    station.addEstimate("a", t, makePose3(Vector3(t, 0.0, 0.0), 0, 0, 0.01 * i));
    station.addGroundTruth("a", t, kTruthA * makePose3(Vector3(t, 0.02, 0.0), 0, 0, 0.01 * i));
    station.addLocalization("a", t, kTruthA * makePose3(Vector3(t + 0.03, 0.0, 0.0), 0, 0, 0));
    station.addEstimate("b", t, makePose3(Vector3(0.0, t, 0.0), 0, 0, 0));
  }
  station.addGlobalLocalization("a", 0.5);
  station.addTimings("follower_scan", {1.0, 2.0, 4.0});
  station.addBytesReceived("a", 777);
  link::LinkFigures link;
  link.robot_bytes_sent = 5000;
  link.bytes_received = 4000;
  link.first_stamp_s = 0.0;
  link.last_stamp_s = 1.9;
  station.setLinkFigures("b", link);
  return station;
}

// A restored station exports what the original would, byte for byte: maps, trajectories and
// the report (merge status, link, timings included).
TEST(BaseStationState, ARestoredStationExportsTheSameRun) {
  BaseStation original = gatheredStation();
  ASSERT_TRUE(original.robotPose("b").has_value());
  const std::vector<std::uint8_t> state = stateOf(original);
  BaseStation restored{BaseStationConfig{}};
  bytes::Reader in(state, "state");
  restored.loadState(in);
  EXPECT_TRUE(in.atEnd());
  EXPECT_EQ(stateOf(restored), state);

  RunInfo info;
  info.world = "unit";
  info.wall_time_s = 3.0;
  const fs::path a = freshDir("state_original");
  const fs::path b = freshDir("state_restored");
  original.exportRun(a.string(), info);
  restored.exportRun(b.string(), info);
  for (const char* file : {"report.json", "map_level_0.pgm", "map_level_0.yaml", "map_level_1.pgm",
                           "trajectories/a_estimate.tum", "trajectories/a_localization.tum",
                           "trajectories/b_estimate.tum", "trajectories/a_ground_truth.tum"}) {
    ASSERT_TRUE(fs::exists(a / file)) << file;
    EXPECT_EQ(fileText(a / file), fileText(b / file)) << file;
  }
  // It goes on as the original would: new grids and poses land the same way.
  restored.addEstimate("a", 5.0, Pose3::Identity());
  original.addEstimate("a", 5.0, Pose3::Identity());
  EXPECT_EQ(stateOf(restored), stateOf(original));
}

TEST(BaseStationState, ACutOrForeignStateIsAnInputErrorAndChangesNothing) {
  const std::vector<std::uint8_t> state = stateOf(gatheredStation());
  BaseStation station{BaseStationConfig{}};
  station.setRobotPose("z", Pose3::Identity());
  station.updateGrid("z", 0, markedGrid(0, 0.0));
  const std::vector<std::uint8_t> before = stateOf(station);
  for (std::size_t size = 0; size < state.size(); size += 1 + state.size() / 300) {
    const std::vector<std::uint8_t> cut(state.begin(), state.begin() + static_cast<std::ptrdiff_t>(size));
    bytes::Reader in(cut, "checkpoint.ckpt");
    EXPECT_THROW(station.loadState(in), InputError) << size;
  }
  EXPECT_EQ(stateOf(station), before);
  std::vector<std::uint8_t> foreign = state;
  foreign[0] = 'X';
  bytes::Reader in(foreign, "checkpoint.ckpt");
  try {
    station.loadState(in);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint.ckpt: byte 0: not a base station state"),
              std::string::npos) << e.what();
  }
  // A robot count that cannot fit is refused before anything is allocated.
  std::vector<std::uint8_t> huge = stateOf(BaseStation{BaseStationConfig{}});
  for (std::size_t i = huge.size() - 8; i < huge.size(); ++i) huge[i] = 0xff;
  bytes::Reader in_huge(huge, "checkpoint.ckpt");
  EXPECT_THROW(station.loadState(in_huge), InputError);
  EXPECT_EQ(stateOf(station), before);
}

}  // namespace
}  // namespace mlm::base_station
