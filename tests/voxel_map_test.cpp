#include "multilevel_mapping/leader/map_export.hpp"
#include "multilevel_mapping/leader/voxel_map.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <tuple>

namespace mlm::leader {
namespace {

// A 2 m x 2 m wall at x = 3 m seen from the origin, sampled every 2.5 cm.
Points wallAtX3() {
  Points points;
  for (float y = -1.f; y < 1.f; y += 0.025f) {
    for (float z = 0.f; z < 2.f; z += 0.025f) points.emplace_back(3.03f, y, z);
  }
  return points;
}

std::set<std::tuple<int, int, int>> distinctVoxels(const Points& points, double resolution_m) {
  std::set<std::tuple<int, int, int>> voxels;
  for (const Eigen::Vector3f& p : points) {
    voxels.emplace(static_cast<int>(std::floor(p.x() / resolution_m)),
                   static_cast<int>(std::floor(p.y() / resolution_m)),
                   static_cast<int>(std::floor(p.z() / resolution_m)));
  }
  return voxels;
}

TEST(VoxelMap, HitsMarkEachVoxelOncePerInsert) {
  VoxelMap map;
  const Points wall = wallAtX3();
  const VoxelInsertStats stats = map.insert(wall, Eigen::Vector3f::Zero());
  EXPECT_EQ(stats.points_used, wall.size());
  EXPECT_EQ(stats.points_rejected, 0u);
  const std::size_t expected = distinctVoxels(wall, 0.1).size();
  EXPECT_EQ(stats.voxels_created, expected);
  EXPECT_EQ(map.size(), expected);
  EXPECT_EQ(map.occupiedCount(), expected);
  // 16 points share a voxel, yet it has one hit of log-odds.
  const VoxelIndex index = *map.voxelOf(Eigen::Vector3f(3.03f, 0.01f, 0.51f));
  EXPECT_EQ(index, VoxelIndex(30, 0, 5));
  EXPECT_FLOAT_EQ(*map.logOdds(index), map.config().hit_log_odds);
  EXPECT_TRUE(map.isOccupied(index));
  EXPECT_TRUE(map.center(index).isApprox(Eigen::Vector3f(3.05f, 0.05f, 0.55f)));
}

TEST(VoxelMap, LogOddsClampAtTheMaximum) {
  VoxelMap map;
  for (int i = 0; i < 10; ++i) map.insert({Eigen::Vector3f(1.f, 1.f, 1.f)}, Eigen::Vector3f::Zero());
  EXPECT_FLOAT_EQ(*map.logOdds(*map.voxelOf(Eigen::Vector3f(1.f, 1.f, 1.f))),
                  map.config().max_log_odds);
  EXPECT_EQ(map.insertCount(), 10u);
}

TEST(VoxelMap, NegativeCoordinatesRoundDown) {
  VoxelMap map;
  EXPECT_EQ(*map.voxelOf(Eigen::Vector3f(-0.05f, -0.1f, 0.f)), VoxelIndex(-1, -1, 0));
  EXPECT_EQ(*map.voxelOf(Eigen::Vector3f(-0.0001f, 0.0999f, -10.f)), VoxelIndex(-1, 0, -100));
}

TEST(VoxelMap, ClearingRaysLowerVoxelsInFrontOfReturns) {
  VoxelMapConfig config;
  config.clearing_ray_stride = 1;
  VoxelMap map(config);
  const Eigen::Vector3f origin(0.05f, 0.05f, 0.05f);
  map.insert({Eigen::Vector3f(1.55f, 0.05f, 0.05f)}, origin);
  const VoxelIndex obstacle(15, 0, 0);
  ASSERT_TRUE(map.isOccupied(obstacle));
  // The obstacle moved away: returns behind it, along the same line, clear it; one hit
  // outweighs two misses (OctoMap's defaults), three bring it below occupied.
  for (int i = 0; i < 3; ++i) {
    const VoxelInsertStats stats = map.insert({Eigen::Vector3f(4.05f, 0.05f, 0.05f)}, origin);
    EXPECT_EQ(stats.clearing_rays, 1u);
    EXPECT_EQ(stats.voxels_cleared, 1u);
  }
  EXPECT_FLOAT_EQ(*map.logOdds(obstacle), config.hit_log_odds + 3 * config.miss_log_odds);
  EXPECT_FALSE(map.isOccupied(obstacle));
  EXPECT_TRUE(map.isOccupied(VoxelIndex(40, 0, 0)));  // the end voxel is never cleared
}

TEST(VoxelMap, OneUpdatePerVoxelAndInsertAndHitsBeforeMisses) {
  VoxelMapConfig config;
  config.clearing_ray_stride = 1;
  VoxelMap map(config);
  const Eigen::Vector3f origin(0.05f, 0.05f, 0.05f);
  map.insert({Eigen::Vector3f(2.55f, 0.05f, 0.05f), Eigen::Vector3f(1.55f, 0.05f, 0.05f)},
             origin);
  // Five rays pass through both voxels; the one at 1.55 m is also hit by this insert.
  Points through;
  for (int i = 0; i < 5; ++i) through.emplace_back(4.05f, 0.05f, 0.05f + 0.01f * i);
  through.emplace_back(1.55f, 0.05f, 0.05f);
  map.insert(through, origin);
  EXPECT_FLOAT_EQ(*map.logOdds(VoxelIndex(25, 0, 0)), config.hit_log_odds + config.miss_log_odds);
  EXPECT_FLOAT_EQ(*map.logOdds(VoxelIndex(15, 0, 0)), 2 * config.hit_log_odds);
}

TEST(VoxelMap, DiagonalClearingRayVisitsTheVoxelsOnTheLine) {
  VoxelMapConfig config;
  config.clearing_ray_stride = 1;
  VoxelMap map(config);
  Points cells;
  for (int i = 1; i < 20; ++i) cells.emplace_back(0.1f * i + 0.05f, 0.1f * i + 0.05f, 0.05f);
  map.insert(cells, Eigen::Vector3f(0.05f, 0.05f, 0.05f));
  map.insert({Eigen::Vector3f(2.52f, 2.51f, 0.05f)}, Eigen::Vector3f(0.05f, 0.05f, 0.05f));
  int cleared = 0;
  for (int i = 1; i < 20; ++i) {
    cleared += *map.logOdds(VoxelIndex(i, i, 0)) < config.hit_log_odds ? 1 : 0;
  }
  EXPECT_GE(cleared, 18);  // a ray along the diagonal passes (i, i) or its edge neighbours
}

TEST(VoxelMap, HitsOnlyWhenTheStrideIsZero) {
  VoxelMapConfig config;
  config.clearing_ray_stride = 0;
  VoxelMap map(config);
  map.insert({Eigen::Vector3f(1.55f, 0.05f, 0.05f)}, Eigen::Vector3f::Zero());
  const VoxelInsertStats stats = map.insert({Eigen::Vector3f(4.05f, 0.05f, 0.05f)},
                                            Eigen::Vector3f::Zero());
  EXPECT_EQ(stats.clearing_rays, 0u);
  EXPECT_TRUE(map.isOccupied(VoxelIndex(15, 0, 0)));
}

TEST(VoxelMap, InvalidPointsAreRejectedWithoutTouchingTheMap) {
  VoxelMap map;
  const Points wall = wallAtX3();
  map.insert(wall, Eigen::Vector3f::Zero());
  const std::size_t size = map.size();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const Points bad{{nan, 0.f, 0.f}, {0.f, inf, 0.f}, {0.f, 0.f, -inf}, {2e5f, 0.f, 0.f}};
  const VoxelInsertStats stats = map.insert(bad, Eigen::Vector3f::Zero());
  EXPECT_EQ(stats.points_rejected, bad.size());
  EXPECT_EQ(stats.points_used, 0u);
  EXPECT_EQ(map.size(), size);
  const VoxelInsertStats from_nan = map.insert(wall, Eigen::Vector3f(nan, 0.f, 0.f));
  EXPECT_EQ(from_nan.points_rejected, wall.size());
  EXPECT_EQ(map.size(), size);
  EXPECT_FALSE(map.voxelOf(Eigen::Vector3f(nan, 0.f, 0.f)));
  EXPECT_FALSE(map.logOdds(VoxelIndex(kVoxelIndexLimit, 0, 0)));
}

TEST(VoxelMap, TheTableGrowsAndKeepsEveryVoxel) {
  VoxelMap map;
  Points points;
  for (int i = -40; i < 40; ++i) {
    for (int j = -40; j < 40; ++j) points.emplace_back(0.1f * i + 0.05f, 0.1f * j + 0.05f, -3.f);
  }
  map.insert(points, Eigen::Vector3f::Zero());
  EXPECT_EQ(map.size(), points.size());
  for (const Eigen::Vector3f& p : points) ASSERT_TRUE(map.isOccupied(*map.voxelOf(p)));
  EXPECT_GE(map.memoryBytes(), 2 * points.size() * 16);
  EXPECT_EQ(map.voxels().size(), points.size());
  EXPECT_EQ(map.occupiedCenters().size(), points.size());
}

TEST(VoxelMap, ConfigIsCheckedWhereverItComesFrom) {
  VoxelMapConfig config;
  ConfigReader reader = ConfigReader::fromString(
      "resolution_m: 0.2\nclearing_ray_stride: 4\nhit_log_odds: 1.0\n", "voxel_map");
  loadVoxelMapConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.resolution_m, 0.2);
  EXPECT_EQ(config.clearing_ray_stride, 4);
  EXPECT_FLOAT_EQ(config.hit_log_odds, 1.f);
  const auto fails = [](const std::string& yaml) {
    VoxelMapConfig loaded;
    ConfigReader bad = ConfigReader::fromString(yaml, "voxel_map");
    loadVoxelMapConfig(bad, loaded);
  };
  EXPECT_THROW(fails("resolutoin_m: 0.1\n"), InputError);
  EXPECT_THROW(fails("resolution_m: 0\n"), InputError);
  EXPECT_THROW(fails("clearing_ray_stride: -1\n"), InputError);
  EXPECT_THROW(fails("max_log_odds: 0.5\n"), InputError);
  VoxelMapConfig bad;
  bad.miss_log_odds = 0.5f;
  EXPECT_THROW(VoxelMap{bad}, std::invalid_argument);
}

TEST(VoxelMap, OctomapExportLoadsBackWithTheOccupiedVoxels) {
  VoxelMapConfig config;
  config.clearing_ray_stride = 1;
  VoxelMap map(config);
  map.insert(wallAtX3(), Eigen::Vector3f::Zero());
  map.insert({Eigen::Vector3f(1.55f, 0.05f, 0.05f), Eigen::Vector3f(-2.f, -3.f, 1.f)},
             Eigen::Vector3f::Zero());
  for (int i = 0; i < 3; ++i) {  // clears the voxel at 1.55 m
    map.insert({Eigen::Vector3f(4.05f, 0.05f, 0.05f)}, Eigen::Vector3f::Zero());
  }
  ASSERT_FALSE(map.isOccupied(*map.voxelOf(Eigen::Vector3f(1.55f, 0.05f, 0.05f))));

  const std::string path = ::testing::TempDir() + "/voxel_map_test.bt";
  writeOctomap(map, path);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(path));
  EXPECT_DOUBLE_EQ(tree.getResolution(), 0.1);
  for (const Eigen::Vector3f& c : map.occupiedCenters()) {
    const octomap::OcTreeNode* node = tree.search(c.x(), c.y(), c.z());
    ASSERT_NE(node, nullptr) << c.transpose();
    EXPECT_TRUE(tree.isNodeOccupied(node));
  }
  EXPECT_EQ(tree.search(1.55, 0.05, 0.05), nullptr);  // cleared: not exported
  tree.expand();
  std::size_t occupied = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    occupied += tree.isNodeOccupied(*it) ? 1 : 0;
  }
  EXPECT_EQ(occupied, map.occupiedCount());

  EXPECT_THROW(writeOctomap(map, "/nonexistent_dir/map.bt"), InputError);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace mlm::leader
