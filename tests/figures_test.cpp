#include "multilevel_mapping/base_station/figures.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

namespace mlm::base_station {
namespace {

namespace fs = std::filesystem;

std::string tempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("mlm_figures_test_" + name)).string();
}

// A 4 m x 2 m grid at 0.05 m: free, with an occupied wall along its top row.
OccupancyGrid wallGrid() {
  OccupancyGrid grid(0.05, 80, 40, makePose2(1.0, 2.0, 0.0), 0, 0.0);
  for (float& cell : grid.cells()) cell = -2.0f;
  for (int col = 0; col < 80; ++col) grid.setLogOdds(CellIndex(col, 39), 3.0f);
  return grid;
}

Trajectory straightLine(double z_m) {
  Trajectory poses;
  for (int i = 0; i <= 20; ++i) {
    poses.push_back({0.1 * i, makePose3(Vector3(1.5 + 0.1 * i, 3.0, z_m), 0, 0, 0)});
  }
  return poses;
}

cv::Vec3b pixelAt(const cv::Mat& image, const OccupancyGrid& grid, const Vector2& p_in_frame) {
  const double scale = static_cast<double>(image.cols) / grid.width();
  const Vector2 in_grid = grid.origin().inverse() * p_in_frame;
  return image.at<cv::Vec3b>(static_cast<int>(image.rows - in_grid.y() / grid.resolution() * scale),
                             static_cast<int>(in_grid.x() / grid.resolution() * scale));
}

TEST(Figures, MapFigureShowsCellsNorthUpAndTheTraceOnItsLevel) {
  const OccupancyGrid grid = wallGrid();
  const Trajectory on_level = straightLine(0.0);
  const Trajectory other_level = straightLine(1.0) ;
  const std::string path = tempPath("map.png");
  writeMapFigure(grid,
                 {{"estimate", &on_level, {255, 0, 0}, false},
                  {"upstairs", &other_level, {0, 0, 255}, false}},
                 0.15, path);
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_GE(std::max(image.cols, image.rows), 800);
  EXPECT_EQ(image.cols * grid.height(), image.rows * grid.width());
  // The wall is the grid's top row, so the image's top row (north up).
  EXPECT_EQ(image.at<cv::Vec3b>(0, image.cols / 2), cv::Vec3b(0, 0, 0));
  // The trace on this level is drawn in red (BGR), the one 1 m up is not drawn at all.
  EXPECT_EQ(pixelAt(image, grid, Vector2(2.5, 3.0)), cv::Vec3b(0, 0, 255));
  for (int row = 0; row < image.rows; ++row) {
    for (int col = 0; col < image.cols; ++col) {
      ASSERT_NE(image.at<cv::Vec3b>(row, col), cv::Vec3b(255, 0, 0)) << row << " " << col;
    }
  }
}

TEST(Figures, ErrorFigureIsWrittenOnlyWithSamples) {
  const std::string path = tempPath("error.png");
  fs::remove(path);
  EXPECT_FALSE(writeErrorFigure({{"none", {}, {0, 0, 0}}}, path));
  EXPECT_FALSE(fs::exists(path));
  ASSERT_TRUE(writeErrorFigure({{"follower", {{0.0, 0.01}, {1.0, 0.03}, {2.0, 0.02}}, {200, 0, 0}}},
                               path, 640, 320));
  const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_EQ(image.cols, 640);
  ASSERT_EQ(image.rows, 320);
}

TEST(Figures, PositionErrorPairsPosesByTime) {
  const Trajectory truth = straightLine(0.0);
  Trajectory estimate = truth;
  for (StampedPose& pose : estimate) pose.pose.translation().y() += 0.2;
  const auto errors = positionErrorOverTime(estimate, truth, 0.01);
  ASSERT_EQ(errors.size(), truth.size());
  for (const auto& [t, e] : errors) EXPECT_NEAR(e, 0.2, 1e-12) << t;
}

TEST(Figures, EmptyGridOrUnwritablePathIsAnInputError) {
  EXPECT_THROW(writeMapFigure(OccupancyGrid(0.05, 0, 0, Pose2::Identity()), {}, 0.1,
                              tempPath("empty.png")),
               InputError);
  EXPECT_THROW(writeMapFigure(wallGrid(), {}, 0.1, "/nonexistent_dir/map.png"), InputError);
}

}  // namespace
}  // namespace mlm::base_station
