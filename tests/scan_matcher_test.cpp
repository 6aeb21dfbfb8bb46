#include "multilevel_mapping/follower/scan_matcher.hpp"
#include "segment_world.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <random>

namespace mlm::follower {
namespace {

using test::Segment;

// A 720-beam scan over the full turn, as the simulator's 2D LiDAR.
Scan scanOf(const std::vector<Segment>& walls, const Pose2& T_map_base, double noise_sigma_m,
            std::uint32_t seed) {
  std::mt19937 rng(seed);
  return test::scanOf(walls, T_map_base, test::ScanLayout{}, noise_sigma_m, rng);
}

// An L-shaped room with a pillar: every direction constrained.
std::vector<Segment> room() {
  return {{{-3, -2}, {5, -2}}, {{5, -2}, {5, 1}}, {{5, 1}, {1, 1}}, {{1, 1}, {1, 4}},
          {{1, 4}, {-3, 4}}, {{-3, 4}, {-3, -2}}, {{-1, 0}, {-0.6, 0}}, {{-0.6, 0}, {-0.6, 0.4}},
          {{-0.6, 0.4}, {-1, 0.4}}, {{-1, 0.4}, {-1, 0}}};
}

// A straight corridor along x, 2 m wide, far longer than the scan's range.
std::vector<Segment> corridor() { return {{{-50, -1}, {50, -1}}, {{-50, 1}, {50, 1}}}; }

PointMap2d mapOf(const std::vector<Segment>& walls, const std::vector<Pose2>& poses) {
  PointMap2d map(0.25);
  ScanPointsConfig config;
  config.voxel_size_m = 0.0;
  std::uint32_t seed = 100;
  for (const Pose2& pose : poses) {
    for (const ScanPoint& point :
         scanToPoints(scanOf(walls, pose, 0.01, seed++), Pose3::Identity(), Attitude{}, config)) {
      const Vector2 in_map = pose * point.position;
      if (!map.hasPointWithin(in_map, 0.05)) map.add({in_map, pose.linear() * point.normal});
    }
  }
  return map;
}

Eigen::Matrix3d weakPrior() { return Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal(); }

TEST(ScanMatcher, RecoversAnOffsetPoseInARoom) {
  const PointMap2d map = mapOf(room(), {makePose2(0, 0, 0), makePose2(2, -1, 0.3)});
  const Pose2 truth = makePose2(0.8, -0.5, 0.15);
  const std::vector<ScanPoint> points =
      scanToPoints(scanOf(room(), truth, 0.01, 7), Pose3::Identity(), Attitude{}, ScanPointsConfig{});
  for (const bool point_to_line : {true, false}) {
    ScanMatcherConfig config;
    config.point_to_line = point_to_line;
    const Pose2 prior = makePose2(0.55, -0.3, 0.15 + 0.08);
    const MatchResult result = matchScan(points, map, prior, weakPrior(), config);
    ASSERT_TRUE(result.ok()) << "point_to_line " << point_to_line;
    EXPECT_EQ(result.status, MatchStatus::kConverged);
    EXPECT_FALSE(result.degenerate);
    EXPECT_LT((result.T_map_base.translation() - truth.translation()).norm(), 0.005);
    EXPECT_LT(std::abs(wrapAngle(yawOf(result.T_map_base) - yawOf(truth))), 0.002);
    EXPECT_LT(result.rms_m, 0.03);
  }
}

TEST(ScanMatcher, PointToLineNeedsFewerIterationsThanPointToPoint) {
  const PointMap2d map = mapOf(room(), {makePose2(0, 0, 0)});
  const Pose2 truth = makePose2(0.3, 0.2, 0.05);
  const auto points =
      scanToPoints(scanOf(room(), truth, 0.01, 8), Pose3::Identity(), Attitude{}, ScanPointsConfig{});
  ScanMatcherConfig line;
  ScanMatcherConfig point;
  point.point_to_line = false;
  const MatchResult by_line = matchScan(points, map, makePose2(0, 0, 0), weakPrior(), line);
  const MatchResult by_point = matchScan(points, map, makePose2(0, 0, 0), weakPrior(), point);
  ASSERT_TRUE(by_line.ok() && by_point.ok());
  EXPECT_LT(by_line.iterations, by_point.iterations);
}

TEST(ScanMatcher, OutliersAreDownWeighted) {
  const PointMap2d map = mapOf(room(), {makePose2(0, 0, 0)});
  const Pose2 truth = makePose2(0.4, 0.1, -0.1);
  Scan scan = scanOf(room(), truth, 0.01, 9);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> fraction(0.2, 0.9);
  for (std::size_t i = 0; i < scan.ranges_m.size(); i += 4) {  // 25 % short returns
    scan.ranges_m[i] = static_cast<float>(scan.ranges_m[i] * fraction(rng));
  }
  const auto points = scanToPoints(scan, Pose3::Identity(), Attitude{}, ScanPointsConfig{});
  const MatchResult result = matchScan(points, map, makePose2(0.2, 0.2, 0.0), weakPrior(),
                                       ScanMatcherConfig{});
  ASSERT_TRUE(result.ok());
  EXPECT_LT((result.T_map_base.translation() - truth.translation()).norm(), 0.01);
  EXPECT_LT(std::abs(wrapAngle(yawOf(result.T_map_base) - yawOf(truth))), 0.003);
}

TEST(ScanMatcher, CorridorKeepsOdometryAlongItsAxis) {
  const PointMap2d map = mapOf(corridor(), {makePose2(0, 0, 0), makePose2(3, 0, 0)});
  const Pose2 truth = makePose2(1.5, 0.1, 0.02);
  const auto points =
      scanToPoints(scanOf(corridor(), truth, 0.01, 10), Pose3::Identity(), Attitude{}, ScanPointsConfig{});
  const Pose2 prior = makePose2(1.8, -0.05, 0.0);  // 0.3 m ahead, 0.15 m across
  const MatchResult result = matchScan(points, map, prior, weakPrior(), ScanMatcherConfig{});
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(result.degenerate);
  EXPECT_NEAR(std::abs(result.degenerate_direction_in_map.x()), 1.0, 1e-3);
  // Odometry along the corridor (the degenerate direction is x within the walls' noise).
  EXPECT_NEAR(result.T_map_base.translation().x(), 1.8, 1e-3);
  EXPECT_NEAR(result.T_map_base.translation().y(), 0.1, 0.005);  // the scan across it
  EXPECT_NEAR(yawOf(result.T_map_base), 0.02, 0.002);
  EXPECT_GT(result.covariance(0, 0), 100.0 * result.covariance(1, 1));
}

TEST(ScanMatcher, EmptyOrForeignMapFailsAndKeepsThePrior) {
  const Pose2 prior = makePose2(1.0, 2.0, 0.5);
  const auto points =
      scanToPoints(scanOf(room(), prior, 0.01, 11), Pose3::Identity(), Attitude{}, ScanPointsConfig{});
  const MatchResult empty = matchScan(points, PointMap2d(), prior, weakPrior(), ScanMatcherConfig{});
  EXPECT_EQ(empty.status, MatchStatus::kTooFewCorrespondences);
  EXPECT_TRUE(empty.T_map_base.isApprox(prior));
  PointMap2d far_away;
  far_away.add({Vector2(100, 100), Vector2::Zero()});
  EXPECT_FALSE(matchScan(points, far_away, prior, weakPrior(), ScanMatcherConfig{}).ok());
  EXPECT_FALSE(matchScan({}, mapOf(room(), {prior}), prior, weakPrior(), ScanMatcherConfig{}).ok());
}

TEST(ScanPoints, DropsInvalidReturnsAndOrientsNormalsToTheSensor) {
  Scan scan = scanOf(room(), Pose2::Identity(), 0.0, 1);
  scan.ranges_m[0] = std::numeric_limits<float>::quiet_NaN();
  scan.ranges_m[1] = std::numeric_limits<float>::infinity();
  scan.ranges_m[2] = -std::numeric_limits<float>::infinity();
  scan.ranges_m[3] = 0.05f;   // below range_min
  scan.ranges_m[4] = 50.0f;   // beyond range_max
  ScanPointsConfig config;
  config.voxel_size_m = 0.0;
  const auto points = scanToPoints(scan, Pose3::Identity(), Attitude{}, config);
  EXPECT_EQ(points.size(), 715u);
  int with_normal = 0;
  for (const ScanPoint& point : points) {
    ASSERT_TRUE(point.position.allFinite());
    if (point.normal.isZero()) continue;
    ++with_normal;
    EXPECT_NEAR(point.normal.norm(), 1.0, 1e-9);
    EXPECT_GT(point.normal.dot(-point.position), 0.0);
  }
  EXPECT_GT(with_normal, 650);  // corners and the pillar's short faces may have none
  std::vector<std::uint8_t> keep(scan.ranges_m.size(), 0);
  keep[100] = 1;
  EXPECT_EQ(scanToPoints(scan, Pose3::Identity(), Attitude{}, config, keep).size(), 1u);
  EXPECT_TRUE(scanToPoints(Scan{}, Pose3::Identity(), Attitude{}, config).empty());
}

TEST(ScanPoints, VoxelSubsampleKeepsOnePointPerVoxel) {
  std::vector<ScanPoint> points;
  for (int i = 0; i < 100; ++i) points.push_back({Vector2(0.01 * i, 0.0), Vector2::UnitY()});
  const auto kept = voxelSubsample(points, 0.1);
  EXPECT_EQ(kept.size(), 10u);
  for (const ScanPoint& point : kept) {
    const double in_voxel = point.position.x() / 0.1 - std::floor(point.position.x() / 0.1 + 1e-9);
    EXPECT_NEAR(in_voxel, 0.5, 0.11);
  }
}

TEST(PointMap, NearestMatchesBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coordinate(-5.0, 5.0);
  PointMap2d map(0.25);
  for (int i = 0; i < 2000; ++i) map.add({Vector2(coordinate(rng), coordinate(rng)), Vector2::Zero()});
  for (int q = 0; q < 500; ++q) {
    const Vector2 query(coordinate(rng), coordinate(rng));
    double best = std::numeric_limits<double>::infinity();
    std::uint32_t best_index = 0;
    for (std::uint32_t i = 0; i < map.size(); ++i) {
      const double d = (map.points()[i].position - query).norm();
      if (d < best) {
        best = d;
        best_index = i;
      }
    }
    const auto found = map.nearest(query, 0.3);
    if (best > 0.3) {
      EXPECT_FALSE(found.has_value());
    } else {
      ASSERT_TRUE(found.has_value());
      EXPECT_EQ(found->index, best_index);
      EXPECT_DOUBLE_EQ(found->distance_m, best);
    }
  }
  EXPECT_THROW(PointMap2d(0.0), std::invalid_argument);
}

TEST(ScanMatcherConfig, RejectsUnknownKeysAndBadValues) {
  const auto load = [](const std::string& text) {
    ConfigReader reader(YAML::Load(text), "matcher.yaml");
    ScanMatcherConfig config;
    loadScanMatcherConfig(reader, config);
    return config;
  };
  EXPECT_EQ(load("max_iterations: 7").max_iterations, 7);
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { load("max_iteration: 7"); }), "max_iteration"));
  EXPECT_TRUE(test::has(test::inputErrorOf([&] {
    load("coarse_correspondence_m: 0.1\nfine_correspondence_m: 0.2");
  }), "coarse_correspondence_m"));
}

}  // namespace
}  // namespace mlm::follower
