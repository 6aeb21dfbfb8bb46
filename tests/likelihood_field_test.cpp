#include "multilevel_mapping/base_station/likelihood_field.hpp"

#include <gtest/gtest.h>

#include <random>

namespace mlm::base_station {
namespace {

TEST(SquaredDistanceTransform, MatchesBruteForceBelowTheCap) {
  const int width = 37, height = 23;
  std::mt19937 rng(3);
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(width * height), 0);
  for (auto& cell : occupied) cell = rng() % 40 == 0 ? 1 : 0;
  const float cap = 60.0f;
  const std::vector<float> d2 = squaredDistanceTransform(occupied, width, height, cap);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      float best = cap;
      for (int rr = 0; rr < height; ++rr) {
        for (int cc = 0; cc < width; ++cc) {
          if (!occupied[static_cast<std::size_t>(rr * width + cc)]) continue;
          best = std::min(best, static_cast<float>((r - rr) * (r - rr) + (c - cc) * (c - cc)));
        }
      }
      ASSERT_FLOAT_EQ(d2[static_cast<std::size_t>(r * width + c)], best) << c << "," << r;
    }
  }
}

TEST(SquaredDistanceTransform, NoObstacleGivesTheCap) {
  const std::vector<float> d2 = squaredDistanceTransform(std::vector<std::uint8_t>(12, 0), 4, 3, 9.0f);
  for (float value : d2) EXPECT_FLOAT_EQ(value, 9.0f);
}

class LikelihoodFieldTest : public ::testing::Test {
 protected:
  // 2 m x 1 m at 0.1 m, origin at (1, 2) turned by 90 deg; a wall along column 10, free cells
  // in columns 0..14, unknown beyond.
  LikelihoodFieldTest() : grid_(0.1, 20, 10, makePose2(1.0, 2.0, M_PI / 2)) {
    for (int r = 0; r < 10; ++r) {
      for (int c = 0; c < 15; ++c) grid_.setLogOdds(CellIndex(c, r), c == 10 ? 3.0f : -2.0f);
    }
  }
  OccupancyGrid grid_;
  LikelihoodFieldConfig config_;
};

TEST_F(LikelihoodFieldTest, ScoresByDistanceToTheWall) {
  const LikelihoodField field(grid_, config_);
  const double p_rand = config_.z_rand / config_.max_range_m;
  EXPECT_NEAR(field.logLikelihood(10, 4), std::log(config_.z_hit + p_rand), 1e-5);
  const double d = 0.2;
  const double expected = std::log(
      config_.z_hit * std::exp(-d * d / (2 * config_.sigma_hit_m * config_.sigma_hit_m)) + p_rand);
  EXPECT_NEAR(field.logLikelihood(8, 4), expected, 1e-5);
  EXPECT_LT(field.logLikelihood(5, 4), field.logLikelihood(8, 4));
  // Unknown cells and off the grid: the value at unknown_distance_m.
  EXPECT_FLOAT_EQ(field.logLikelihood(17, 4), unknownLogLikelihood(config_));
  EXPECT_FLOAT_EQ(field.logLikelihood(-1, 4), unknownLogLikelihood(config_));
  EXPECT_FLOAT_EQ(field.offGridLogLikelihood(), unknownLogLikelihood(config_));
  EXPECT_EQ(field.freeCells().size(), 140u);
}

TEST_F(LikelihoodFieldTest, LooksUpPointsThroughTheRotatedOrigin) {
  const LikelihoodField field(grid_, config_);
  // Cell (10, 4) has its centre at grid (1.05, 0.45): in map (1 - 0.45, 2 + 1.05).
  EXPECT_FLOAT_EQ(field.logLikelihoodAt(Vector2(0.55, 3.05)), field.logLikelihood(10, 4));
  const Vector2 center = field.cellCenterInMap(4 * 20 + 10);
  EXPECT_NEAR(center.x(), 0.55, 1e-9);
  EXPECT_NEAR(center.y(), 3.05, 1e-9);
}

TEST_F(LikelihoodFieldTest, UnknownDistanceZeroScoresUnknownLikeAWall) {
  config_.unknown_distance_m = 0.0;
  const LikelihoodField field(grid_, config_);
  EXPECT_FLOAT_EQ(field.logLikelihood(17, 4), field.logLikelihood(10, 4));
}

TEST(LikelihoodFieldConfig, LoaderRejectsBadValuesAndUnknownKeys) {
  LikelihoodFieldConfig config;
  ConfigReader good = ConfigReader::fromString("{sigma_hit_m: 0.2, z_rand: 0.1}", "test.yaml");
  loadLikelihoodFieldConfig(good, config);
  EXPECT_DOUBLE_EQ(config.sigma_hit_m, 0.2);
  ConfigReader unknown = ConfigReader::fromString("{sigma: 0.2}", "test.yaml");
  EXPECT_THROW(loadLikelihoodFieldConfig(unknown, config), InputError);
  ConfigReader negative = ConfigReader::fromString("{sigma_hit_m: -1}", "test.yaml");
  EXPECT_THROW(loadLikelihoodFieldConfig(negative, config), InputError);
}

}  // namespace
}  // namespace mlm::base_station
