#include "multilevel_mapping/leader/edge_features.hpp"
#include "multilevel_mapping/leader/level_grids.hpp"
#include "multilevel_mapping/sim/mesh.hpp"
#include "multilevel_mapping/sim/segment_distance.hpp"

#include "leader_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mlm::leader {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The four walls of a 10 x 6 m room around the LiDAR at (2, 1), sampled every `step` in x, y and
// at heights from the floor (z = -0.6) to 2.4 m above it, in the gravity frame at the LiDAR.
Points roomPoints(double step = 0.02) {
  Points points;
  const double x0 = -2.0, x1 = 8.0, y0 = -1.0, y1 = 5.0;
  for (double z = -0.55; z < 1.8; z += 0.25) {
    for (double x = x0; x <= x1; x += step) {
      points.emplace_back(x, y0, z);
      points.emplace_back(x, y1, z);
    }
    for (double y = y0; y <= y1; y += step) {
      points.emplace_back(x0, y, z);
      points.emplace_back(x1, y, z);
    }
  }
  return points;
}

TEST(EdgeFeatures, ARoomGivesItsFourWallsAsLinesWithTheirOrientation) {
  const EdgeFeatures features = extractEdgeFeatures(roomPoints(), {}, -0.6, 1.0, {});
  ASSERT_GE(features.lines.size(), 4u);
  // Every line lies along x or y; together they cover each wall.
  double along_x = 0.0, along_y = 0.0;
  for (const LineFeature& line : features.lines) {
    const double c = std::abs(std::cos(line.orientation_rad));
    const double s = std::abs(std::sin(line.orientation_rad));
    EXPECT_TRUE(c > 0.999 || s > 0.999) << line.orientation_rad;
    EXPECT_LT(line.rms_m, 0.01);
    (c > s ? along_x : along_y) += (line.end - line.start).norm();
  }
  EXPECT_GT(along_x, 2 * 10.0 * 0.9);
  EXPECT_GT(along_y, 2 * 6.0 * 0.9);
  // Lines run counter-clockwise: the wall at y = -1 (below the LiDAR) goes in +x.
  for (const LineFeature& line : features.lines) {
    if (std::abs(line.start.y() + 1.0f) < 0.02f && std::abs(line.end.y() + 1.0f) < 0.02f) {
      EXPECT_NEAR(line.orientation_rad, 0.0, 1e-3);
    }
  }
}

TEST(EdgeFeatures, ThePseudoScanMeasuresTheDistanceToTheWalls) {
  // Dense enough that every 0.5 deg beam holds a point at the nearest wall (2 m away).
  const EdgeFeatures features = extractEdgeFeatures(roomPoints(0.005), {}, -0.6, 1.0, {});
  const follower::Scan& scan = features.pseudo_scan;
  ASSERT_EQ(scan.ranges_m.size(), 720u);
  EXPECT_DOUBLE_EQ(scan.stamp_s, 1.0);
  // Distance along a bearing to the room's rectangle.
  const auto wall = [](double a) {
    const double c = std::cos(a), s = std::sin(a);
    double t = std::numeric_limits<double>::infinity();
    if (c > 1e-9) t = std::min(t, 8.0 / c);
    if (c < -1e-9) t = std::min(t, -2.0 / c);
    if (s > 1e-9) t = std::min(t, 5.0 / s);
    if (s < -1e-9) t = std::min(t, -1.0 / s);
    return t;
  };
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double a = scan.angle_min_rad + static_cast<double>(i) * scan.angle_increment_rad;
    // A beam is the nearest point over its bearing span: the nearer end of the span.
    const double h = 0.5 * scan.angle_increment_rad;
    const double nearest = std::min({wall(a - h), wall(a), wall(a + h)});
    EXPECT_NEAR(scan.ranges_m[i], nearest, 0.02) << "beam " << i;
  }
}

TEST(EdgeFeatures, GroundPointsAndPointsOutsideTheBandAreNotEdges) {
  Points points;
  for (double x = 1.0; x < 5.0; x += 0.05) {
    points.emplace_back(x, 0.0, -0.6);   // the floor: below the band
    points.emplace_back(x, 1.0, 0.3);    // a ramp's surface in the band, marked ground
    points.emplace_back(x, -1.0, 1.7);   // above the band (band_max 2.0 over the floor)
  }
  std::vector<std::uint8_t> ground(points.size(), 0);
  for (std::size_t i = 1; i < points.size(); i += 3) ground[i] = 1;
  const EdgeFeatures features = extractEdgeFeatures(points, ground, -0.6, 0.0, {});
  EXPECT_TRUE(features.edge_points.empty());
  EXPECT_TRUE(features.lines.empty());
  for (float r : features.pseudo_scan.ranges_m) EXPECT_TRUE(std::isinf(r));
}

TEST(EdgeFeatures, NonFinitePointsAreSkippedAndAWrongMaskIsRefused) {
  Points points = roomPoints(0.1);
  const std::size_t finite = points.size();
  points.insert(points.begin(), finite / 2, Eigen::Vector3f::Constant(std::nanf("")));
  points.push_back(Eigen::Vector3f(std::numeric_limits<float>::infinity(), 0, 0));
  const EdgeFeatures with = extractEdgeFeatures(points, {}, -0.6, 0.0, {});
  const EdgeFeatures without = extractEdgeFeatures(roomPoints(0.1), {}, -0.6, 0.0, {});
  EXPECT_EQ(with.edge_points.size(), without.edge_points.size());
  EXPECT_EQ(with.lines.size(), without.lines.size());
  EXPECT_THROW(extractEdgeFeatures(points, std::vector<std::uint8_t>(3, 0), -0.6, 0.0, {}),
               std::invalid_argument);
  EXPECT_TRUE(extractEdgeFeatures({}, {}, -0.6, 0.0, {}).edge_points.empty());
}

TEST(EdgeFeatures, SplitThresholdGrowsWithRangeAndStepAndSplitsAGap) {
  const EdgeFeatureConfig config;
  const double dtheta = 0.2 * kPi / 180.0;
  EXPECT_GT(splitThresholdM(20.0, 20.0, dtheta, config), splitThresholdM(2.0, 2.0, dtheta, config));
  EXPECT_GT(splitThresholdM(5.0, 5.0, 4 * dtheta, config), splitThresholdM(5.0, 5.0, dtheta, config));
  EXPECT_GE(splitThresholdM(0.1, 0.1, 1e-6, config), config.split_min_m);
  // Two wall pieces along one line with a 0.5 m doorway: two segments, two lines.
  Points points;
  for (double x = -3.0; x <= 3.0; x += 0.02) {
    if (std::abs(x) < 0.25) continue;
    points.emplace_back(x, 3.0, 0.0);
  }
  const EdgeFeatures features = extractEdgeFeatures(points, {}, -0.6, 0.0, {});
  EXPECT_EQ(features.segments, 2);
  EXPECT_EQ(features.lines.size(), 2u);
}

TEST(EdgeFeatures, ConfigLoaderRejectsAnEmptyBandAndUnknownKeys) {
  EdgeFeatureConfig config;
  ConfigReader ok = ConfigReader::fromString("band_min_m: 0.2\nband_max_m: 1.5\n", "test");
  loadEdgeFeatureConfig(ok, config);
  EXPECT_DOUBLE_EQ(config.band_max_m, 1.5);
  ConfigReader empty = ConfigReader::fromString("band_min_m: 2.0\nband_max_m: 1.0\n", "test");
  EXPECT_THROW(loadEdgeFeatureConfig(empty, config), InputError);
  ConfigReader unknown = ConfigReader::fromString("band_height: 1.0\n", "test");
  EXPECT_THROW(loadEdgeFeatureConfig(unknown, config), InputError);
}

// On the simulated leader's turns on the ground floor (before it drives up ground_to_a and
// after it came down ground_to_b), with the simulator's own surface class as the floor mask:
// the pseudo-scan's returns lie on the world's walls, and so do the occupied cells of OM_A.
TEST(EdgeFeatures, SimulatedLeaderPseudoScanAndGridLieOnTheWalls) {
  std::vector<sim::RobotFrame> frames =
      test::leaderFrames("four_ramps", test::LeaderRoute::kLeader, 10);
  frames.erase(std::remove_if(frames.begin(), frames.end(),
                              [](const sim::RobotFrame& frame) {
                                return std::abs(frame.T_world_base.translation().z()) > 0.01;
                              }),
               frames.end());
  ASSERT_GT(frames.size(), 50u);
  const sim::World world = test::leaderWorld("four_ramps", test::LeaderRoute::kLeader);
  const auto mesh = sim::buildWorldMesh(world);
  const sim::SegmentDistance cut(sim::sliceMesh(mesh, 0.3));
  LevelGrids grids({});
  std::size_t returns = 0, on_wall = 0;
  for (const sim::RobotFrame& frame : frames) {
    ASSERT_TRUE(frame.scan3d);
    const Vector3 rpy = rollPitchYawOf(frame.T_world_base);
    const Eigen::Matrix3f R = gravityAlignment(rpy.x(), rpy.y());
    Points points;
    std::vector<std::uint8_t> ground;
    for (std::size_t i = 0; i < frame.scan3d->points_in_lidar.size(); ++i) {
      points.push_back(R * frame.scan3d->points_in_lidar[i]);
      const sim::SurfaceClass s = frame.scan3d->surface[i];
      ground.push_back(s == sim::SurfaceClass::kFloor || s == sim::SurfaceClass::kRamp);
    }
    const EdgeFeatures features = extractEdgeFeatures(points, ground, -0.6, frame.stamp_s, {});
    const Pose2 T_world_lidar = toPose2(frame.T_world_base);
    for (std::size_t i = 0; i < features.pseudo_scan.ranges_m.size(); ++i) {
      const float r = features.pseudo_scan.ranges_m[i];
      if (!std::isfinite(r)) continue;
      const double a = features.pseudo_scan.angle_min_rad +
                       static_cast<double>(i) * features.pseudo_scan.angle_increment_rad;
      ++returns;
      on_wall += cut.distanceM(T_world_lidar * Vector2(r * std::cos(a), r * std::sin(a))) < 0.1;
    }
    grids.insert(features.pseudo_scan, T_world_lidar, frame.T_world_base.translation().z(),
                 rpy.x(), rpy.y());
  }
  ASSERT_GT(returns, 1000u);
  const double share = static_cast<double>(on_wall) / static_cast<double>(returns);
  std::cout << "four_ramps leader: " << share * 100 << " % of " << returns
            << " pseudo-scan returns within 0.1 m of a wall at 0.3 m\n";
  EXPECT_GE(share, 0.95);
  ASSERT_EQ(grids.grids().size(), 1u);
  const OccupancyGrid& grid = grids.grids().at(0);
  std::size_t occupied = 0, near = 0;
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      if (grid.state(CellIndex(col, row)) != CellState::kOccupied) continue;
      ++occupied;
      near += cut.distanceM(grid.cellCenter(CellIndex(col, row))) <= 0.1;
    }
  }
  const double grid_share = static_cast<double>(near) / static_cast<double>(occupied);
  std::cout << "four_ramps OM_A (ground-truth poses): " << grid_share * 100 << " % of "
            << occupied << " occupied cells within 0.1 m of a wall\n";
  EXPECT_GE(grid_share, 0.95);
}

TEST(LevelGrids, ATiltedStretchThenAHigherFlatOneOpensALevel) {
  LevelGrids grids({});
  follower::Scan scan;
  scan.angle_min_rad = -kPi / 2;
  scan.angle_increment_rad = kPi / 180.0;
  scan.range_min_m = 0.1;
  scan.range_max_m = 30.0;
  scan.ranges_m.assign(181, 3.0f);
  EXPECT_TRUE(grids.insert(scan, Pose2::Identity(), 0.0, 0.0, 0.0).mapped);
  EXPECT_FALSE(grids.insert(scan, Pose2::Identity(), 0.5, 0.0, -0.17).mapped);  // on a ramp
  LevelGridUpdate update;
  for (int i = 0; i < 5; ++i) update = grids.insert(scan, Pose2::Identity(), 1.0, 0.0, 0.0);
  EXPECT_TRUE(update.mapped);
  EXPECT_TRUE(update.new_level);
  EXPECT_EQ(update.level, 1);
  ASSERT_EQ(grids.grids().size(), 2u);
  EXPECT_DOUBLE_EQ(grids.grids().at(1).levelHeight(), 1.0);
  // Back down to the first height: level 0 again, no new level.
  grids.insert(scan, Pose2::Identity(), 0.5, 0.0, 0.17);
  for (int i = 0; i < 5; ++i) update = grids.insert(scan, Pose2::Identity(), 0.05, 0.0, 0.0);
  EXPECT_EQ(update.level, 0);
  EXPECT_FALSE(update.new_level);
  EXPECT_EQ(grids.grids().size(), 2u);
}

}  // namespace
}  // namespace mlm::leader
