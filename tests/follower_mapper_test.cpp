#include "multilevel_mapping/follower/follower_mapper.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <optional>

namespace mlm::follower {
namespace {

constexpr double kRoomHalfSize = 4.0;  // square room [-4, 4]^2 around the start

// Range from `origin` along `angle` to the walls of the square room.
float roomRange(const Vector2& origin, double angle) {
  const Vector2 d(std::cos(angle), std::sin(angle));
  double t = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 2; ++axis) {
    if (std::abs(d[axis]) < 1e-12) continue;
    const double wall = d[axis] > 0 ? kRoomHalfSize : -kRoomHalfSize;
    t = std::min(t, (wall - origin[axis]) / d[axis]);
  }
  return static_cast<float>(t);
}

SyncedScan roomScan(double stamp, const Pose2& T_odom_base, const Attitude& attitude,
                    const Vector2& true_position, double true_yaw) {
  SyncedScan input;
  input.scan.stamp_s = stamp;
  input.scan.angle_min_rad = -M_PI;
  input.scan.angle_increment_rad = M_PI / 180.0;
  input.scan.range_min_m = 0.1;
  input.scan.range_max_m = 30.0;
  for (int i = 0; i < 360; ++i) {
    const double angle = input.scan.angle_min_rad + i * input.scan.angle_increment_rad;
    input.scan.ranges_m.push_back(roomRange(true_position, true_yaw + angle));
  }
  input.T_odom_base = T_odom_base;
  input.attitude = attitude;
  return input;
}

FollowerMapperConfig testConfig() {
  FollowerMapperConfig config;
  config.level_settle_scans = 2;
  return config;
}

TEST(FollowerMapper, MapsTheRoomWallsOnLevelZero) {
  FollowerMapper mapper(testConfig());
  for (int i = 0; i < 20; ++i) {
    const double x = 0.05 * i;
    mapper.processScan(roomScan(0.1 * i, makePose2(x, 0.0, 0.0), Attitude{}, Vector2(x, 0.0), 0.0));
  }
  ASSERT_EQ(mapper.grids().size(), 1u);
  const OccupancyGrid& grid = mapper.grids().at(0);
  int occupied = 0;
  int near_wall = 0;
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      const CellIndex cell(col, row);
      if (grid.state(cell) != CellState::kOccupied) continue;
      ++occupied;
      const Vector2 c = grid.cellCenter(cell);
      const double to_wall = kRoomHalfSize - std::max(std::abs(c.x()), std::abs(c.y()));
      near_wall += std::abs(to_wall) <= 0.08;
    }
  }
  EXPECT_GT(occupied, 4 * 8 / 0.05 * 0.8);  // most of the 32 m of wall
  EXPECT_EQ(near_wall, occupied);
  const auto centre = grid.cellAt(Vector2(0.5, 0.5));
  ASSERT_TRUE(centre.has_value());
  EXPECT_EQ(grid.state(*centre), CellState::kFree);
  EXPECT_NEAR(mapper.pose().translation().x(), 0.95, 1e-3);  // scan matching: sub-mm
}

TEST(FollowerMapper, ClimbsARampIntoANewLevelAndComesBack) {
  // The scans here always show the room from its centre, whatever the odometry says: this test
  // is about the level logic of the prediction, so the scan match is off.
  FollowerMapperConfig config = testConfig();
  config.scan_matching = false;
  FollowerMapper mapper(config);
  const double pitch_up = -10.0 * M_PI / 180.0;  // REP 103: nose up is negative pitch
  const double slope_length = 1.0 / std::sin(10.0 * M_PI / 180.0);
  double odom_x = 0.0;
  double t = 0.0;
  const auto step = [&](double along_m, double pitch) {
    odom_x += along_m;
    return mapper.processScan(roomScan(t += 0.1, makePose2(odom_x, 0.0, 0.0), Attitude{0.0, pitch, std::nullopt},
                                       Vector2(0.0, 0.0), 0.0));
  };
  for (int i = 0; i < 3; ++i) EXPECT_EQ(step(0.0, 0.0).level, 0);
  const int ramp_steps = 100;
  for (int i = 0; i < ramp_steps; ++i) EXPECT_FALSE(step(slope_length / ramp_steps, pitch_up).inserted);
  EXPECT_NEAR(mapper.pose().translation().z(), 1.0, 1e-9);
  EXPECT_NEAR(mapper.pose().translation().x(), 1.0 / std::tan(10.0 * M_PI / 180.0), 1e-9);
  EXPECT_FALSE(step(0.0, 0.0).inserted);  // settling
  const ScanResult upper = step(0.0, 0.0);
  EXPECT_TRUE(upper.new_level);
  EXPECT_EQ(upper.level, 1);
  EXPECT_NEAR(mapper.grids().at(1).levelHeight(), 1.0, 1e-9);
  // Down again (driving backwards keeps the test simple): back on the known level 0.
  for (int i = 0; i < ramp_steps; ++i) step(-slope_length / ramp_steps, pitch_up);
  step(0.0, 0.0);
  const ScanResult lower = step(0.0, 0.0);
  EXPECT_FALSE(lower.new_level);
  EXPECT_EQ(lower.level, 0);
  EXPECT_EQ(mapper.grids().size(), 2u);
}

TEST(FollowerMapper, IgnoresInvalidRangesAndClearsNoReturnBeams) {
  FollowerMapperConfig config = testConfig();
  config.level_settle_scans = 1;
  config.filter_scans = false;  // the one return would be an isolated point to the filter
  FollowerMapper mapper(config);
  SyncedScan input;
  input.scan.angle_min_rad = 0.0;
  input.scan.angle_increment_rad = M_PI / 2;
  input.scan.range_min_m = 0.1;
  input.scan.range_max_m = 30.0;
  const float inf = std::numeric_limits<float>::infinity();
  // One return (2 m along +x, the fifth beam) beside NaN, too close (-inf and 0.05 m) and none.
  input.scan.ranges_m = {std::numeric_limits<float>::quiet_NaN(), -inf, inf, 0.05f, 2.0f};
  const ScanResult result = mapper.processScan(input);
  EXPECT_TRUE(result.inserted);
  const OccupancyGrid& grid = mapper.grids().at(0);
  int occupied = 0;
  for (float l : grid.cells()) occupied += l > 0.0f;
  EXPECT_EQ(occupied, 1);
  // The +inf beam (pointing along -x) cleared space up to no_return_clear_range_m.
  const auto cleared = grid.cellAt(Vector2(-4.0, 0.01));
  ASSERT_TRUE(cleared.has_value());
  EXPECT_LT(grid.logOdds(*cleared), 0.0f);
}

TEST(FollowerMapper, ScanMatchingCorrectsDriftingOdometry) {
  FollowerMapper mapper(testConfig());
  // The odometry over-reads distance by 5 % and turns 0.02 rad per metre that the robot does not.
  for (int i = 0; i <= 40; ++i) {
    const double x = -1.5 + 0.075 * i;
    const Pose2 odometry = makePose2(1.05 * (x + 1.5), 0.0, 0.02 * (x + 1.5));
    const ScanResult result = mapper.processScan(
        roomScan(0.1 * i, odometry, Attitude{}, Vector2(x, 0.3), 0.0));
    if (i > 0) {
      EXPECT_TRUE(result.matched) << i;
    }
  }
  // The map frame is the first scan's pose, (-1.5, 0.3): the robot drove 3 m along its x.
  EXPECT_NEAR(mapper.pose().translation().x(), 3.0, 0.01);
  EXPECT_NEAR(mapper.pose().translation().y(), 0.0, 0.01);
  EXPECT_NEAR(yawOf(toPose2(mapper.pose())), 0.0, 0.003);
}

// Turning in place with no return in range (the pose is the prediction): across a gap in the
// gyro's samples (a new span) the wheels give the turn; within a span the gyro again.
TEST(FollowerMapper, TurnsByTheWheelsAcrossAGyroGap) {
  FollowerMapper mapper(testConfig());
  mapper.processScan(roomScan(0.0, Pose2::Identity(), Attitude{0.0, 0.0, 0.0, 0}, Vector2(0, 0), 0.0));
  SyncedScan blind = roomScan(0.1, makePose2(0, 0, 0.3), Attitude{0.0, 0.0, 0.0, 1}, Vector2(0, 0), 0.3);
  std::fill(blind.scan.ranges_m.begin(), blind.scan.ranges_m.end(),
            std::numeric_limits<float>::infinity());
  ASSERT_TRUE(mapper.processScan(blind).no_returns);
  EXPECT_NEAR(yawOf(toPose2(mapper.pose())), 0.3, 1e-9);
  blind.scan.stamp_s = 0.2;
  blind.T_odom_base = makePose2(0, 0, 0.5);  // the wheels over-read this turn
  blind.attitude.gyro_yaw_rad = 0.25;
  ASSERT_TRUE(mapper.processScan(blind).no_returns);
  EXPECT_NEAR(yawOf(toPose2(mapper.pose())), 0.55, 1e-9);
}

TEST(FollowerMapper, BadScansNeitherMoveTheEstimateNorCorruptTheMap) {
  FollowerMapper mapper(testConfig());
  for (int i = 0; i < 5; ++i) {
    mapper.processScan(roomScan(0.1 * i, makePose2(0.02 * i, 0, 0), Attitude{},
                                Vector2(0.02 * i, 0), 0.0));
  }
  const std::size_t map_points = mapper.pointMaps().at(0).size();
  const auto occupied = [&] {
    int count = 0;
    for (float l : mapper.grids().at(0).cells()) count += l > 0.5f;
    return count;
  };
  const int occupied_before = occupied();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  double t = 1.0;
  std::optional<Pose3> held;
  for (const std::vector<float>& ranges :
       {std::vector<float>(360, nan), std::vector<float>(360, inf), std::vector<float>(360, -inf),
        std::vector<float>{1.0f, 2.0f, 3.0f}, std::vector<float>{}}) {
    SyncedScan bad = roomScan(t += 0.1, makePose2(0.1, 0, 0), Attitude{}, Vector2(0.1, 0), 0.0);
    bad.scan.ranges_m = ranges;
    const ScanResult result = mapper.processScan(bad);
    EXPECT_FALSE(result.matched);
    EXPECT_FALSE(result.inserted && ranges.size() != 3u);  // no return at all: not mapped
    if (!held) held = result.T_map_base;  // the odometry step to 0.1 m, then no motion
    EXPECT_TRUE(result.T_map_base.isApprox(*held, 1e-12));
    EXPECT_NEAR(result.T_map_base.translation().x(), 0.1, 0.002);
  }
  EXPECT_LE(mapper.pointMaps().at(0).size(), map_points + 3);  // at most the 3-beam scan
  EXPECT_EQ(occupied(), occupied_before);  // a blinded scanner (all +inf) clears no wall
}

TEST(FollowerMapper, ARobotCarriedOffLosesTrackAndMapsNothingUntilAScanMatchesAgain) {
  FollowerMapper mapper(testConfig());
  for (int i = 0; i < 5; ++i) {
    const ScanResult result = mapper.processScan(
        roomScan(0.1 * i, makePose2(0.02 * i, 0, 0), Attitude{}, Vector2(0.02 * i, 0), 0.0));
    EXPECT_FALSE(result.lost) << i;
  }
  const std::size_t map_points = mapper.pointMaps().at(0).size();
  const std::vector<float> cells = mapper.grids().at(0).cells();
  // Carried to (2.5, 2.5) while the wheels stand still: every wall is 1.5 m or more from where
  // the odometry's pose puts it.
  double t = 0.4;
  for (int i = 0; i < 5; ++i) {
    const ScanResult result = mapper.processScan(
        roomScan(t += 0.1, makePose2(0.08, 0, 0), Attitude{}, Vector2(2.5, 2.5), 0.0));
    EXPECT_FALSE(result.matched) << i;
    EXPECT_TRUE(result.lost) << i;
    EXPECT_FALSE(result.inserted) << i;
  }
  EXPECT_EQ(mapper.pointMaps().at(0).size(), map_points);
  EXPECT_EQ(mapper.grids().at(0).cells(), cells);
  // Put back where the odometry says it is: it matches, and maps again.
  const ScanResult back = mapper.processScan(
      roomScan(t += 0.1, makePose2(0.1, 0, 0), Attitude{}, Vector2(0.1, 0), 0.0));
  EXPECT_TRUE(back.matched);
  EXPECT_FALSE(back.lost);
  EXPECT_TRUE(back.inserted);
}

TEST(FollowerMapper, ConfigRejectsUnknownKeysAndBadValues) {
  FollowerMapperConfig config;
  ConfigReader unknown = ConfigReader::fromString("resolution_m: 0.1\nresoluton: 2", "f.yaml");
  EXPECT_THROW(loadFollowerMapperConfig(unknown, config), InputError);
  ConfigReader bad = ConfigReader::fromString("resolution_m: -1", "f.yaml");
  const std::string error = test::inputErrorOf([&] { loadFollowerMapperConfig(bad, config); });
  EXPECT_TRUE(test::has(error, "f.yaml: resolution_m: must be positive")) << error;
}

// A drive through the room with turns and odometry that drifts, then up a ramp: scan i.
SyncedScan driveScan(int i) {
  const double t = 0.1 * i;
  if (i < 40) {
    const double x = 0.04 * i, yaw = 0.01 * i;
    return roomScan(t, makePose2(1.02 * x, 0.0, 1.03 * yaw), Attitude{0.0, 0.0, yaw}, Vector2(x, 0.0), yaw);
  }
  const double pitch_up = -10.0 * M_PI / 180.0;  // on the ramp: tilted scans, odometry only
  return roomScan(t, makePose2(1.6 + 0.05 * (i - 40), 0.0, 0.4), Attitude{0.0, pitch_up, 0.4},
                  Vector2(1.6, 0.0), 0.4);
}

void expectSameMapper(const FollowerMapper& a, const FollowerMapper& b, int scan) {
  EXPECT_TRUE(a.pose().matrix() == b.pose().matrix()) << "after scan " << scan;
  EXPECT_EQ(a.level(), b.level()) << scan;
  ASSERT_EQ(a.grids().size(), b.grids().size()) << scan;
  for (const auto& [level, grid] : a.grids()) EXPECT_EQ(grid.cells(), b.grids().at(level).cells()) << scan;
  ASSERT_EQ(a.pointMaps().size(), b.pointMaps().size()) << scan;
  for (const auto& [level, map] : a.pointMaps()) {
    EXPECT_EQ(map.size(), b.pointMaps().at(level).size()) << scan;
  }
}

TEST(FollowerMapperState, ARestoredMapperMapsTheNextScansBitForBit) {
  // Saved mid-room (scan matching, gyro, drift) and on the ramp (the ramp's own map, settling).
  for (const int saved_after : {25, 45}) {
    FollowerMapper live(testConfig());
    for (int i = 0; i < saved_after; ++i) live.processScan(driveScan(i));
    bytes::Writer out;
    live.saveState(out);
    FollowerMapper restored(testConfig());
    bytes::Reader in(out.data(), "follower state");
    restored.loadState(in);
    expectSameMapper(live, restored, saved_after);
    for (int i = saved_after; i < 60; ++i) {
      const ScanResult a = live.processScan(driveScan(i));
      const ScanResult b = restored.processScan(driveScan(i));
      EXPECT_EQ(a.matched, b.matched) << i;
      EXPECT_EQ(a.points_added, b.points_added) << i;
      expectSameMapper(live, restored, i);
    }
  }
}

TEST(FollowerMapperState, ACutStateIsAnInputErrorAndChangesNothing) {
  FollowerMapper saved(testConfig());
  for (int i = 0; i < 30; ++i) saved.processScan(driveScan(i));
  bytes::Writer out;
  saved.saveState(out);
  FollowerMapper other(testConfig());
  for (int i = 0; i < 10; ++i) other.processScan(driveScan(i));
  const Pose3 pose = other.pose();
  const std::vector<float> cells = other.grids().at(0).cells();
  for (std::size_t cut = 0; cut < out.data().size(); cut += 97) {
    bytes::Reader in(out.data().data(), cut, "follower state");
    const std::string error = test::inputErrorOf([&] { other.loadState(in); });
    EXPECT_TRUE(test::has(error, "follower state: byte ")) << cut << ": " << error;
  }
  std::vector<std::uint8_t> foreign = out.data();
  foreign[0] = 'X';
  bytes::Reader in(foreign, "follower state");
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { other.loadState(in); }), "follower mapper state"));
  EXPECT_TRUE(other.pose().matrix() == pose.matrix());
  EXPECT_EQ(other.grids().at(0).cells(), cells);
}

}  // namespace
}  // namespace mlm::follower
