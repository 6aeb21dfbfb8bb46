#include "mcl_test_world.hpp"

namespace mlm::base_station {
namespace {

using namespace test;

class RoomTest : public ::testing::Test {
 protected:
  RoomTest() : filter_(testConfig()) {
    filter_.setLevelMap(0, rasterise(walls_, 0, 0, 10, 6), 0.0);
  }
  std::vector<Segment> walls_ = roomWalls();
  MonteCarloLocalizer filter_;
  NoisyOdometry odometry_{11};
  std::mt19937_64 rng_{5};
  std::function<std::vector<Segment>(std::size_t)> walls_of_ = [this](std::size_t) {
    return walls_;
  };
};

TEST_F(RoomTest, TracksFromAKnownStart) {
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  filter_.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  double worst_position = 0.0, worst_yaw = 0.0;
  drive(filter_, truth, odometry_, rng_, walls_of_, [&](std::size_t i, const LocalizationEstimate& e) {
    worst_position = std::max(worst_position, positionError(e, truth[i]));
    worst_yaw = std::max(worst_yaw, yawError(e, truth[i]));
    EXPECT_EQ(e.level, 0);
  });
  EXPECT_LT(worst_position, 0.05);
  EXPECT_LT(worst_yaw, 0.05);
  EXPECT_TRUE(filter_.estimate()->converged);
}

TEST_F(RoomTest, GlobalLocalizationConvergesAndKldShrinksTheSet) {
  MonteCarloLocalizerConfig config = testConfig();
  config.max_particles = 5000;
  config.min_particles = 200;
  MonteCarloLocalizer filter(config);
  filter.setLevelMap(0, rasterise(walls_, 0, 0, 10, 6), 0.0);
  ASSERT_TRUE(filter.globalLocalization());
  EXPECT_EQ(filter.particles().size(), 5000u);
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  std::optional<std::size_t> converged_at;
  drive(filter, truth, odometry_, rng_, walls_of_, [&](std::size_t i, const LocalizationEstimate& e) {
    const bool close = positionError(e, truth[i]) < 0.1 && yawError(e, truth[i]) < 0.1;
    if (!converged_at && close && e.converged) converged_at = i;
    if (converged_at && i > *converged_at + 10) {
      EXPECT_LT(positionError(e, truth[i]), 0.1) << i;
    }
  });
  ASSERT_TRUE(converged_at.has_value());
  EXPECT_LT(*converged_at, 30u);
  // KLD: a converged cloud needs far fewer particles than the 5000 of the global start.
  EXPECT_LT(filter.particles().size(), 1000u);
}

TEST_F(RoomTest, RecoversFromAKidnapWithInjection) {
  const std::vector<Pose2> first = route({{2, 1.5}, {8, 1.5}}, 0.0);
  filter_.setInitialPose(first[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  drive(filter_, first, odometry_, rng_, walls_of_);
  ASSERT_LT(positionError(*filter_.estimate(), first.back()), 0.05);
  // Teleport: the robot is carried to the other side of the room; odometry does not see it.
  const std::vector<Pose2> second = route({{8, 4.5}, {2, 4.5}, {2, 1.5}, {8, 1.5}}, M_PI);
  std::optional<std::size_t> recovered_at;
  bool injected = false;
  for (std::size_t i = 0; i < second.size(); ++i) {
    const Pose2 T_odom_base = i == 0 ? odometry_.next(first.back(), first.back() * makePose2(0.1, 0, 0))
                                     : odometry_.next(second[i - 1], second[i]);
    const UpdateResult result = filter_.update(T_odom_base, scan(walls_, second[i], rng_));
    injected = injected || result.injection_probability > 0.1;
    if (result.status != UpdateStatus::kUpdated) continue;
    const LocalizationEstimate e = *filter_.estimate();
    if (!recovered_at && positionError(e, second[i]) < 0.1 && e.converged) recovered_at = i;
  }
  EXPECT_TRUE(injected);
  ASSERT_TRUE(recovered_at.has_value());
  EXPECT_LT(*recovered_at, 80u);
  EXPECT_LT(positionError(*filter_.estimate(), second.back()), 0.05);
}

TEST_F(RoomTest, IsDeterministicForASeed) {
  const std::vector<Pose2> truth = route({{2, 1.5}, {4, 1.5}}, 0.0);
  std::vector<Particle> runs[2];
  for (auto& particles : runs) {
    MonteCarloLocalizer filter(testConfig());
    filter.setLevelMap(0, rasterise(walls_, 0, 0, 10, 6), 0.0);
    filter.globalLocalization();
    NoisyOdometry odometry(3);
    std::mt19937_64 rng(4);
    drive(filter, truth, odometry, rng, walls_of_);
    particles = filter.particles();
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    ASSERT_EQ(runs[0][i].x_m, runs[1][i].x_m);
    ASSERT_EQ(runs[0][i].weight, runs[1][i].weight);
  }
}

TEST_F(RoomTest, BadInputGivesAStatusOrThrows) {
  MonteCarloLocalizer empty(testConfig());
  const Observation obs = scan(walls_, makePose2(2, 1.5, 0), rng_);
  EXPECT_EQ(empty.update(Pose2::Identity(), obs).status, UpdateStatus::kNoMap);
  EXPECT_FALSE(empty.globalLocalization());
  EXPECT_FALSE(empty.estimate().has_value());
  EXPECT_EQ(filter_.update(Pose2::Identity(), obs).status, UpdateStatus::kNotInitialized);
  EXPECT_THROW(filter_.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 4),
               InputError);
  Eigen::Matrix3d nan_cov = Eigen::Matrix3d::Identity();
  nan_cov(0, 0) = std::nan("");
  EXPECT_THROW(filter_.setInitialPose(makePose2(2, 1.5, 0), nan_cov, 0), InputError);
  filter_.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 0);
  Pose2 nan_pose = makePose2(0, 0, 0);
  nan_pose.translation().x() = std::nan("");
  EXPECT_EQ(filter_.update(nan_pose, obs).status, UpdateStatus::kNonFiniteOdometry);
  Observation nan_obs = obs;
  nan_obs.endpoints_in_base[3].y() = std::nan("");
  EXPECT_EQ(filter_.update(Pose2::Identity(), nan_obs).status, UpdateStatus::kNonFiniteEndpoint);
  EXPECT_EQ(filter_.update(Pose2::Identity(), Observation{}).status, UpdateStatus::kMotionOnly);
  const UpdateResult below = filter_.update(makePose2(0.01, 0, 0), obs);
  EXPECT_EQ(below.status, UpdateStatus::kBelowMotionThreshold);
  const UpdateResult moved = filter_.update(makePose2(0.1, 0, 0), obs);
  EXPECT_EQ(moved.status, UpdateStatus::kUpdated);
  EXPECT_EQ(moved.beams_used, 60);
  EXPECT_NE(std::string(describe(UpdateStatus::kNonFiniteEndpoint)).find("endpoint"),
            std::string::npos);
}

TEST(MonteCarloLocalizerConfig, LoaderReadsAndRejects) {
  MonteCarloLocalizerConfig config;
  ConfigReader good = ConfigReader::fromString(
      "{max_particles: 3000, alpha3: 0.2, likelihood_field: {sigma_hit_m: 0.15}}", "mcl.yaml");
  loadMonteCarloLocalizerConfig(good, config);
  EXPECT_EQ(config.max_particles, 3000);
  EXPECT_DOUBLE_EQ(config.alpha3, 0.2);
  EXPECT_DOUBLE_EQ(config.likelihood_field.sigma_hit_m, 0.15);
  ConfigReader bad = ConfigReader::fromString("{min_particles: 10, max_particles: 5}", "mcl.yaml");
  EXPECT_THROW(loadMonteCarloLocalizerConfig(bad, config), InputError);
  ConfigReader unknown = ConfigReader::fromString("{particles: 10}", "mcl.yaml");
  EXPECT_THROW(loadMonteCarloLocalizerConfig(unknown, config), InputError);
}

}  // namespace
}  // namespace mlm::base_station
