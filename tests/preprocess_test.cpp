#include "multilevel_mapping/leader/preprocess.hpp"
#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <tuple>

namespace mlm::leader {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Points spread over a 20 m x 20 m x 2 m block around the sensor, away from its blind zone.
Points randomCloud(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-10.0f, 10.0f);
  std::uniform_real_distribution<float> z(-0.6f, 1.4f);
  Points points;
  while (points.size() < n) {
    const Eigen::Vector3f p(xy(rng), xy(rng), z(rng));
    if (p.norm() > 1.0f) points.push_back(p);
  }
  return points;
}

void expectPartition(const PreprocessStats& stats, std::size_t voxelised) {
  EXPECT_EQ(stats.input, stats.over_limit + stats.non_finite + stats.out_of_range +
                             stats.outside_roi + voxelised);
}

TEST(PreprocessConfig, LoadsEveryKeyAndRejectsUnknownOnes) {
  ConfigReader reader = ConfigReader::fromString(
      "{range_min_m: 0.5, range_max_m: 30, roi_min_m: [-20, -20, -2], roi_max_m: [20, 20, 3],"
      " voxel_m: 0.2, max_points: 1000}",
      "test");
  PreprocessConfig config;
  loadPreprocessConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.range_min_m, 0.5);
  EXPECT_DOUBLE_EQ(config.range_max_m, 30.0);
  EXPECT_DOUBLE_EQ(config.roi_min_m[2], -2.0);
  EXPECT_DOUBLE_EQ(config.roi_max_m[0], 20.0);
  EXPECT_DOUBLE_EQ(config.voxel_m, 0.2);
  EXPECT_EQ(config.max_points, 1000);

  ConfigReader unknown = ConfigReader::fromString("{voxel_size: 0.1}", "test");
  EXPECT_THROW(loadPreprocessConfig(unknown, config), InputError);
}

TEST(PreprocessConfig, BadValuesThrowNamingTheKey) {
  const std::map<std::string, std::string> bad = {
      {"{range_min_m: -1}", "range_min_m"},
      {"{range_min_m: 5, range_max_m: 5}", "range_max_m"},
      {"{roi_min_m: [0, 0, 0], roi_max_m: [1, 1, 0]}", "roi_max_m"},
      {"{roi_min_m: [0, 0]}", "roi_min_m"},
      {"{voxel_m: -0.1}", "voxel_m"},
      {"{voxel_m: 0.00001}", "voxel_m"},
      {"{max_points: 0}", "max_points"}};
  for (const auto& [yaml, key] : bad) {
    ConfigReader reader = ConfigReader::fromString(yaml, "test");
    PreprocessConfig config;
    try {
      loadPreprocessConfig(reader, config);
      ADD_FAILURE() << yaml << " was accepted";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
    }
  }
}

TEST(Preprocess, EmptyAndNanOnlyCloudsGiveNothing) {
  const PreprocessResult empty = preprocess({}, {});
  EXPECT_TRUE(empty.points_in_lidar.empty());
  EXPECT_EQ(empty.stats.input, 0u);

  const Points nans(1000, Eigen::Vector3f(kNaN, 1.0f, std::numeric_limits<float>::infinity()));
  const PreprocessResult result = preprocess(nans, {});
  EXPECT_TRUE(result.points_in_lidar.empty());
  EXPECT_EQ(result.stats.non_finite, 1000u);
  EXPECT_EQ(result.stats.output, 0u);
}

TEST(Preprocess, DropsPointsOutOfRangeAndOutsideTheRoi) {
  const Points points = {{0.1f, 0.0f, 0.0f},    // robot body: closer than 0.4 m
                         {60.0f, 0.0f, 0.0f},   // beyond 50 m
                         {0.0f, 0.0f, 6.0f},    // above the ROI
                         {30.0f, 30.0f, 0.0f},  // 42 m away: in range and in the ROI
                         {0.0f, 45.0f, 0.0f},   // 45 m: in range, outside the ROI's |y| <= 40
                         {3.0f, 0.0f, -0.6f}};
  const PreprocessResult result = preprocess(points, {});
  EXPECT_EQ(result.stats.out_of_range, 2u);
  EXPECT_EQ(result.stats.outside_roi, 2u);
  EXPECT_EQ(result.stats.output, 2u);
  expectPartition(result.stats, 2);
}

TEST(Preprocess, KeepsTheCentroidOfEveryOccupiedVoxelLikeABruteForceGrid) {
  const Points points = randomCloud(20000, 3);
  PreprocessConfig config;
  config.voxel_m = 0.25;
  const PreprocessResult result = preprocess(points, config);

  std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> voxels;
  for (const Eigen::Vector3f& p : points) {
    const Eigen::Vector3d cell =
        ((p.cast<double>() - Eigen::Vector3d(-40, -40, -5)) / 0.25).array().floor();
    auto& [sum, count] = voxels[{static_cast<int>(cell.x()), static_cast<int>(cell.y()),
                                 static_cast<int>(cell.z())}];
    if (count == 0) sum.setZero();
    sum += p.cast<double>();
    ++count;
  }
  ASSERT_EQ(result.points_in_lidar.size(), voxels.size());
  std::map<std::tuple<int, int, int>, Eigen::Vector3f> ours;
  for (const Eigen::Vector3f& c : result.points_in_lidar) {
    const Eigen::Vector3d cell =
        ((c.cast<double>() - Eigen::Vector3d(-40, -40, -5)) / 0.25).array().floor();
    ours[{static_cast<int>(cell.x()), static_cast<int>(cell.y()), static_cast<int>(cell.z())}] = c;
  }
  for (const auto& [cell, entry] : voxels) {
    ASSERT_EQ(ours.count(cell), 1u);
    EXPECT_LT((ours[cell].cast<double>() - entry.first / entry.second).norm(), 1e-5);
  }
  EXPECT_EQ(result.stats.output, voxels.size());
}

TEST(Preprocess, ZeroVoxelKeepsEveryValidPointInOrder) {
  const Points points = randomCloud(100, 4);
  PreprocessConfig config;
  config.voxel_m = 0.0;
  EXPECT_EQ(preprocess(points, config).points_in_lidar, points);
}

TEST(Preprocess, CutsAnOversizedCloudAndSaysSo) {
  const Points points = randomCloud(10 * 30000, 5);  // ten VLP-16 turns' worth
  PreprocessConfig config;
  config.max_points = 30000;
  const PreprocessResult result = preprocess(points, config);
  EXPECT_EQ(result.stats.over_limit, 9u * 30000u);
  EXPECT_EQ(result.stats.input, points.size());
  EXPECT_EQ(result.points_in_lidar,
            preprocess(Points(points.begin(), points.begin() + 30000), config).points_in_lidar);
}

TEST(Preprocess, IsDeterministicAndFastOnATurn) {
  const Points points = randomCloud(28800, 6);
  const PreprocessResult first = preprocess(points, {});
  EXPECT_EQ(preprocess(points, {}).points_in_lidar, first.points_in_lidar);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) EXPECT_FALSE(preprocess(points, {}).points_in_lidar.empty());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
      20;
  std::cout << "preprocess of 28,800 points: " << ms << " ms\n";
  // A loose bound for loaded CI machines (the benchmark measures it); none in a debug or a
  // sanitizer build (scripts/sanitize.sh defines MLM_SANITIZE), whose times say nothing.
#if defined(NDEBUG) && !defined(MLM_SANITIZE)
  EXPECT_LT(ms, 10.0);
#endif
}

}  // namespace
}  // namespace mlm::leader
