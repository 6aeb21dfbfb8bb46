// Level awareness of the localizer: ramps, mezzanines, impossible particles.
#include "mcl_test_world.hpp"

namespace mlm::base_station {
namespace {

using namespace test;

// Two levels joined by a ramp along y = 3 from x = 6 (level 0) up to x = 10 (level 1, 1 m up).
// Level 0 is the room x 0..10, level 1 the platform x 10..16; the wall at x = 10 has a gap where
// the ramp arrives. Level 1 holds a box that level 0 has not. Both maps hold the ramp's side
// walls (seen from either level); level 1's map covers x 6..16, level 0's x 0..10.
struct TwoLevels {
  LevelLayout layout{{{0, 0.0, {{0, 0}, {10, 0}, {10, 6}, {0, 6}}},
                      {1, 1.0, {{10, 0}, {16, 0}, {16, 6}, {10, 6}}}},
                     {{0, 1, Vector2(6, 3), Vector2(10, 3), 1.6}}};
  std::vector<Segment> gap_wall = {{{10, 0}, {10, 2.2}}, {{10, 3.8}, {10, 6}}};
  std::vector<Segment> ramp_walls = {{{6, 2.2}, {10, 2.2}}, {{6, 3.8}, {10, 3.8}}};
  std::vector<Segment> level0 = join(join({{{0, 0}, {10, 0}}, {{0, 6}, {10, 6}}, {{0, 0}, {0, 6}},
                                           {{2, 4.5}, {3, 5.5}}},
                                          gap_wall),
                                     ramp_walls);
  std::vector<Segment> level1 = join(join({{{10, 0}, {16, 0}}, {{10, 6}, {16, 6}}, {{16, 0}, {16, 6}}},
                                          join(gap_wall, ramp_walls)),
                                     box(13.5, 0.8, 14.5, 1.8));
  std::vector<Segment> all = join(level0, level1);
};

TEST(LevelAwareness, ParticlesCrossTheRampOntoLevelOne) {
  const TwoLevels world;
  MonteCarloLocalizer filter(testConfig(), world.layout);
  filter.setLevelMap(0, rasterise(world.level0, 0, 0, 10, 6), 0.0);
  filter.setLevelMap(1, rasterise(world.level1, 6, 0, 16, 6), 1.0);
  const std::vector<Pose2> truth = route({{3, 3}, {14, 3}}, 0.0);
  filter.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  NoisyOdometry odometry(2);
  std::mt19937_64 rng(9);
  bool seen_on_ramp = false;
  drive(filter, truth, odometry, rng, [&](std::size_t) { return world.all; },
        [&](std::size_t i, const LocalizationEstimate& e) {
          const double x = truth[i].translation().x();
          if (x > 7.0 && x < 9.0) {
            seen_on_ramp = seen_on_ramp || e.on_ramp;
            EXPECT_NEAR(e.z_m, (x - 6.0) / 4.0, 0.1) << x;
          }
          EXPECT_LT(positionError(e, truth[i]), 0.1) << x;
        });
  EXPECT_TRUE(seen_on_ramp);
  const LocalizationEstimate e = *filter.estimate();
  EXPECT_EQ(e.level, 1);
  EXPECT_GT(e.level_weight, 0.99);
  EXPECT_NEAR(e.z_m, 1.0, 1e-9);
  EXPECT_FALSE(e.on_ramp);
}

TEST(LevelAwareness, NoLevelChangeWhereLevelsOverlapWithoutARamp) {
  // A mezzanine (level 1) over the west half of the ground floor (level 0), its ramp far east.
  const LevelLayout layout{{{0, 0.0, {{0, 0}, {20, 0}, {20, 6}, {0, 6}}},
                            {1, 3.0, {{0, 0}, {8, 0}, {8, 6}, {0, 6}}}},
                           {{0, 1, Vector2(18, 3), Vector2(8, 3), 1.6}}};
  const std::vector<Segment> ground = join(box(0, 0, 20, 6), box(3, 2, 4, 3));
  const std::vector<Segment> mezzanine = join(box(0, 0, 8, 6), {{{1, 4}, {2, 5}}});
  MonteCarloLocalizerConfig config = testConfig();
  config.random_injection = false;  // injection may put particles on any level
  MonteCarloLocalizer filter(config, layout);
  filter.setLevelMap(0, rasterise(ground, 0, 0, 20, 6), 0.0);
  filter.setLevelMap(1, rasterise(mezzanine, 0, 0, 8, 6), 3.0);
  const std::vector<Pose2> truth = route({{6, 1}, {1.5, 1}, {1.5, 5}, {6, 5}}, M_PI);
  filter.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  NoisyOdometry odometry(4);
  std::mt19937_64 rng(6);
  drive(filter, truth, odometry, rng, [&](std::size_t) { return ground; });
  for (const Particle& p : filter.particles()) ASSERT_EQ(p.level, 0);
  EXPECT_EQ(filter.estimate()->level, 0);
  EXPECT_DOUBLE_EQ(filter.estimate()->z_m, 0.0);
}

TEST(LevelAwareness, LeavingARampThroughItsSideIsImpossible) {
  const TwoLevels world;
  MonteCarloLocalizerConfig config = testConfig();
  config.random_injection = false;
  config.alpha1 = config.alpha2 = config.alpha3 = config.alpha4 = 0.0;
  MonteCarloLocalizer filter(config, world.layout);
  filter.setLevelMap(0, rasterise(world.level0, 0, 0, 10, 6), 0.0);
  filter.setLevelMap(1, rasterise(world.level1, 6, 0, 16, 6), 1.0);
  // On the ramp, heading across it: a 1 m step to the side leaves through the side edge.
  filter.setInitialPose(makePose2(8, 3, M_PI / 2), Eigen::Matrix3d::Zero(), 0);
  ASSERT_TRUE(filter.particles().front().ramp == 0);
  EXPECT_EQ(filter.update(Pose2::Identity(), Observation{}).status, UpdateStatus::kMotionOnly);
  EXPECT_EQ(filter.update(makePose2(1.0, 0, 0), Observation{}).status,
            UpdateStatus::kAllImpossible);
}

}  // namespace
}  // namespace mlm::base_station
