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

  void setMaps(MonteCarloLocalizer& filter) const {
    filter.setLevelMap(0, rasterise(level0, 0, 0, 10, 6), 0.0);
    filter.setLevelMap(1, rasterise(level1, 6, 0, 16, 6), 1.0);
  }
};

TEST(LevelAwareness, ParticlesCrossTheRampOntoLevelOne) {
  const TwoLevels world;
  MonteCarloLocalizer filter(testConfig(), world.layout);
  world.setMaps(filter);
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
  world.setMaps(filter);
  // On the ramp, heading across it: a 1 m step to the side leaves through the side edge.
  filter.setInitialPose(makePose2(8, 3, M_PI / 2), Eigen::Matrix3d::Zero(), 0);
  ASSERT_TRUE(filter.particles().front().ramp == 0);
  EXPECT_EQ(filter.update(Pose2::Identity(), Observation{}).status, UpdateStatus::kMotionOnly);
  EXPECT_EQ(filter.update(makePose2(1.0, 0, 0), Observation{}).status,
            UpdateStatus::kAllImpossible);
}

// The layout from a robot's 2.5D map: no outlines, ramps given in the robot's map frame and set
// while the filter runs.
TEST(LevelAwareness, MappedRampsLetParticlesChangeLevelEvenWhenLate) {
  const TwoLevels world;
  // The mapping robot's frame: 2 m east and 1 m north of `map`, turned by 90 deg.
  const Pose3 T_map_robotmap = makePose3(Vector3(2.0, 1.0, 0.0), 0.0, 0.0, M_PI / 2);
  const std::vector<MappedRamp> mapped{{T_map_robotmap.inverse() * Vector3(6, 3, 0.0),
                                        T_map_robotmap.inverse() * Vector3(10, 3, 1.0), 1.6}};
  std::vector<std::string> problems;
  const LevelLayout layout = layoutFromMappedRamps(
      mapped, T_map_robotmap, [](double z) { return z > 0.5 ? 1 : 0; }, &problems);
  ASSERT_EQ(layout.ramps.size(), 1u);
  EXPECT_TRUE(problems.empty());

  // When the layout comes: before the robot reaches the ramp, after it has left the ramp's top
  // (replayed along the estimate's path, or not), or never.
  enum class When { kBefore, kAfterReplayed, kAfterNoReplay, kNever };
  for (const When when : {When::kBefore, When::kAfterReplayed, When::kAfterNoReplay, When::kNever}) {
    MonteCarloLocalizerConfig config = testConfig();
    config.random_injection = false;  // injection would find level 1 without any ramp
    if (when == When::kAfterNoReplay) config.layout_replay_m = 0.0;
    MonteCarloLocalizer filter(config);
    world.setMaps(filter);
    const std::vector<Pose2> truth = route({{3, 3}, {14, 3}}, 0.0);
    filter.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
    NoisyOdometry odometry(2);
    std::mt19937_64 rng(9);
    const double set_at_x = when == When::kBefore ? 5.0 : 12.0;
    bool set = false;
    std::optional<LevelId> moved;
    drive(filter, truth, odometry, rng, [&](std::size_t) { return world.all; },
          [&](std::size_t i, const LocalizationEstimate&) {
            if (when != When::kNever && !set && truth[i].translation().x() > set_at_x) {
              moved = filter.setLayout(layout);
              set = true;
            }
          });
    const bool up = when == When::kBefore || when == When::kAfterReplayed;
    const int name = static_cast<int>(when);
    // Without the ramp no particle ever leaves level 0: the filter cannot follow the robot up.
    EXPECT_EQ(filter.estimate()->level, up ? 1 : 0) << "case " << name;
    EXPECT_EQ(moved.has_value(), when == When::kAfterReplayed) << "case " << name;
    if (up) {
      EXPECT_LT(positionError(*filter.estimate(), truth.back()), 0.1) << "case " << name;
    }
  }
}

TEST(LevelLayoutFromMappedRamps, MovesRampsIntoTheMapAndDropsBadOnes) {
  const Pose3 T_map_robotmap = makePose3(Vector3(1.0, 0.0, 0.5), 0.0, 0.0, M_PI);
  // Heights in `map`: 0.5 and 1.5 (robot frame 0 and 1), named 10 and 11.
  auto level_at = [](double z) { return z < 1.0 ? 10 : 11; };
  const std::vector<MappedRamp> mapped{
      {Vector3(0, 0, 0), Vector3(4, 0, 1), 1.6},
      {Vector3(0, 0, 0), Vector3(4, 0, 0.1), 1.6},                         // one level
      {Vector3(0, 0, 0), Vector3(4, 0, 1), 0.0},                           // no width
      {Vector3(2, 2, 0), Vector3(2, 2, 1), 1.0},                           // no length
      {Vector3(0, 0, 0), Vector3(std::nan(""), 0, 1), 1.0}};               // not finite
  std::vector<std::string> problems;
  const LevelLayout layout = layoutFromMappedRamps(mapped, T_map_robotmap, level_at, &problems);
  ASSERT_EQ(layout.ramps.size(), 1u);
  EXPECT_EQ(layout.ramps[0].from_level, 10);
  EXPECT_EQ(layout.ramps[0].to_level, 11);
  EXPECT_NEAR(layout.ramps[0].start.x(), 1.0, 1e-12);
  EXPECT_NEAR(layout.ramps[0].end.x(), -3.0, 1e-12);
  EXPECT_NEAR(layout.ramps[0].end.y(), 0.0, 1e-12);
  ASSERT_EQ(layout.levels.size(), 2u);
  EXPECT_NEAR(layout.find(11)->height_m, 1.5, 1e-12);
  EXPECT_TRUE(layout.find(11)->outline.empty());
  EXPECT_TRUE(withinOutline(layout, 11, Vector2(100, 100)));  // no outline: no bound
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_NE(problems[0].find("ramp 1: "), std::string::npos);
  EXPECT_NE(problems[0].find("one level"), std::string::npos);
  EXPECT_NE(problems[1].find("ramp 2: width_m"), std::string::npos);
  EXPECT_NE(problems[2].find("ramp 3: start and end"), std::string::npos);
  EXPECT_NE(problems[3].find("ramp 4: not finite"), std::string::npos);
}

}  // namespace
}  // namespace mlm::base_station
