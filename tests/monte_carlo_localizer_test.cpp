#include "mcl_test_world.hpp"

#include <sstream>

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

// Checkpoints: the state as bytes, compared whole between two filters.
std::vector<std::uint8_t> stateOf(const MonteCarloLocalizer& filter) {
  bytes::Writer out;
  filter.saveState(out);
  return out.data();
}

void loadInto(MonteCarloLocalizer& filter, const std::vector<std::uint8_t>& state) {
  bytes::Reader in(state, "checkpoint");
  filter.loadState(in);
}

void expectSameEstimate(const std::optional<LocalizationEstimate>& a,
                        const std::optional<LocalizationEstimate>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (!a) return;
  EXPECT_TRUE(a->T_map_base.matrix() == b->T_map_base.matrix());
  EXPECT_TRUE(a->covariance == b->covariance);
  EXPECT_EQ(a->level, b->level);
  EXPECT_EQ(a->level_weight, b->level_weight);
  EXPECT_EQ(a->cluster_weight, b->cluster_weight);
  EXPECT_EQ(a->z_m, b->z_m);
  EXPECT_EQ(a->on_ramp, b->on_ramp);
  EXPECT_EQ(a->position_std_m, b->position_std_m);
  EXPECT_EQ(a->n_eff, b->n_eff);
  EXPECT_EQ(a->particle_count, b->particle_count);
  EXPECT_EQ(a->converged, b->converged);
}

void expectSameParticles(const std::vector<Particle>& a, const std::vector<Particle>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Particle& p = a[i];
    const Particle& q = b[i];
    ASSERT_TRUE(p.x_m == q.x_m && p.y_m == q.y_m && p.yaw_rad == q.yaw_rad && p.level == q.level &&
                p.ramp == q.ramp && p.weight == q.weight)
        << "particle " << i;
  }
}

// Where the particle count lies in a state: the count followed by the first particle's x.
std::size_t particleCountOffset(const std::vector<std::uint8_t>& state,
                                const MonteCarloLocalizer& filter) {
  bytes::Writer pattern;
  pattern.u32(static_cast<std::uint32_t>(filter.particles().size()));
  pattern.f64(filter.particles().front().x_m);
  const std::vector<std::uint8_t>& bytes = pattern.data();
  const auto at = std::search(state.begin(), state.end(), bytes.begin(), bytes.end());
  EXPECT_NE(at, state.end());
  return static_cast<std::size_t>(at - state.begin());
}

void putU32(std::vector<std::uint8_t>& state, std::size_t offset, std::uint32_t value) {
  for (int k = 0; k < 4; ++k) state[offset + k] = static_cast<std::uint8_t>(value >> (8 * k));
}

class CheckpointTest : public ::testing::Test {
 protected:
  CheckpointTest() : filter_(testConfig(), rampLayout()) {
    filter_.setLevelMap(0, grid_, 0.0);
  }
  // Level 0's outline around the room and a ramp beside the route up to a level without a
  // map: particles step onto it, and off its side (impossible).
  static LevelLayout rampLayout() {
    LevelLayout layout;
    layout.levels = {{0, 0.0, {{-0.5, -0.5}, {10.5, -0.5}, {10.5, 6.5}, {-0.5, 6.5}}},
                     {1, 3.0, {}}};
    layout.ramps = {{0, 1, {8.5, 2.0}, {8.5, 4.0}, 0.6}};
    return layout;
  }
  // The same scan and odometry for every filter driven, one step of `truth` at a time.
  struct Step {
    Pose2 T_odom_base;
    Observation observation;
  };
  std::vector<Step> steps(const std::vector<Pose2>& truth, std::size_t first, std::size_t last) {
    std::vector<Step> out;
    for (std::size_t i = first; i < last; ++i) {
      const Pose2 T_odom_base = i == 0 ? odometry_.pose() : odometry_.next(truth[i - 1], truth[i]);
      out.push_back({T_odom_base, scan(walls_, truth[i], rng_)});
    }
    return out;
  }
  std::vector<Segment> walls_ = roomWalls();
  OccupancyGrid grid_ = rasterise(walls_, 0, 0, 10, 6);
  MonteCarloLocalizer filter_;
  NoisyOdometry odometry_{11};
  std::mt19937_64 rng_{5};
};

TEST_F(CheckpointTest, RestoredFilterContinuesExactly) {
  // A wrong belief: poor fits, so particles are injected and resampled throughout. Odd particle
  // counts leave the generator's spare Gaussian set at some of the saves.
  MonteCarloLocalizerConfig config = testConfig();
  config.min_particles = 501;
  MonteCarloLocalizer original(config, rampLayout());
  original.setLevelMap(0, grid_, 0.0);
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  original.setInitialPose(truth[0] * makePose2(3.0, 2.0, 1.5),
                          Eigen::Vector3d(0.1, 0.1, 0.03).asDiagonal(), 0);
  struct Snapshot {
    UpdateResult result;
    std::optional<LocalizationEstimate> estimate;
    std::vector<Particle> particles;
    std::vector<std::uint8_t> state;
  };
  const std::vector<Step> path = steps(truth, 0, 40);
  const std::vector<PoseHypothesis> hypotheses = {{truth[12], 0, 0.9}};
  std::vector<Snapshot> after;  // after[k]: the original after step k
  for (std::size_t k = 0; k < path.size(); ++k) {
    const UpdateResult result = original.update(path[k].T_odom_base, path[k].observation);
    if (k == 10) original.setInjectionHypotheses(hypotheses);  // saved with step 10
    after.push_back({result, original.estimate(), original.particles(), stateOf(original)});
  }
  const auto count = [&](bool injected) {
    return std::count_if(after.begin(), after.end(), [&](const Snapshot& s) {
      return s.result.resampled && (!injected || s.result.injection_probability > 0.0);
    });
  };
  ASSERT_GT(count(false), 10);
  ASSERT_GT(count(true), 10);

  // Saved after any step, restored into a filter with the maps but no layout (the state holds
  // it), it continues as the original did.
  for (std::size_t saved = 5; saved + 4 < path.size(); ++saved) {
    MonteCarloLocalizer restored(config);
    restored.setLevelMap(0, grid_, 0.0);
    loadInto(restored, after[saved].state);
    ASSERT_EQ(stateOf(restored), after[saved].state);
    ASSERT_EQ(restored.layout().ramps.size(), 1u);
    for (std::size_t k = saved + 1; k <= saved + 4; ++k) {
      SCOPED_TRACE("saved after step " + std::to_string(saved) + ", step " + std::to_string(k));
      const UpdateResult result = restored.update(path[k].T_odom_base, path[k].observation);
      EXPECT_EQ(result.status, after[k].result.status);
      EXPECT_EQ(result.resampled, after[k].result.resampled);
      EXPECT_EQ(result.injection_probability, after[k].result.injection_probability);
      EXPECT_EQ(result.fit, after[k].result.fit);
      if (k == 10) restored.setInjectionHypotheses(hypotheses);
      expectSameEstimate(restored.estimate(), after[k].estimate);
      expectSameParticles(restored.particles(), after[k].particles);
      ASSERT_EQ(stateOf(restored), after[k].state);
    }
  }
}

TEST_F(CheckpointTest, StateBeforeInitialisationRestoresUninitialised) {
  const std::vector<std::uint8_t> state = stateOf(filter_);
  MonteCarloLocalizer restored(testConfig());
  restored.setLevelMap(0, grid_, 0.0);
  restored.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 0);
  loadInto(restored, state);
  EXPECT_FALSE(restored.estimate().has_value());
  EXPECT_TRUE(restored.particles().empty());
  EXPECT_TRUE(restored.hasMap(0));  // the maps stay
  const Observation obs = scan(walls_, makePose2(2, 1.5, 0), rng_);
  EXPECT_EQ(restored.update(Pose2::Identity(), obs).status, UpdateStatus::kNotInitialized);
  // Initialised after the restore, it is the filter that was saved, initialised the same way.
  filter_.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 0);
  restored.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 0);
  expectSameParticles(filter_.particles(), restored.particles());
}

TEST_F(CheckpointTest, StateRightAfterInitialisationRunsTheFirstUpdate) {
  filter_.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 0);
  MonteCarloLocalizer restored(testConfig());
  loadInto(restored, stateOf(filter_));
  restored.setLevelMap(0, grid_, 0.0);  // maps may come after the state
  const Observation obs = scan(walls_, makePose2(2, 1.5, 0), rng_);
  EXPECT_EQ(filter_.update(makePose2(1, 1, 0), obs).status, UpdateStatus::kUpdated);
  EXPECT_EQ(restored.update(makePose2(1, 1, 0), obs).status, UpdateStatus::kUpdated);
  expectSameEstimate(restored.estimate(), filter_.estimate());
  expectSameParticles(filter_.particles(), restored.particles());
}

TEST_F(CheckpointTest, TruncatedStateThrowsAndChangesNothing) {
  const std::vector<Pose2> truth = route({{2, 1.5}, {8, 1.5}}, 0.0);
  filter_.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  for (const Step& step : steps(truth, 0, 10)) filter_.update(step.T_odom_base, step.observation);
  const std::vector<std::uint8_t> state = stateOf(filter_);
  MonteCarloLocalizer target(testConfig());
  target.setLevelMap(0, grid_, 0.0);
  target.setInitialPose(makePose2(7, 4, 1), Eigen::Matrix3d::Identity() * 0.01, 0);
  const std::vector<std::uint8_t> before = stateOf(target);
  const LocalizationEstimate estimate = *target.estimate();
  // Every prefix through the header, layout and first particles, then a sample of the rest.
  for (std::size_t size = 0; size < state.size(); size += size < 2048 ? 1 : 97) {
    const std::vector<std::uint8_t> prefix(state.begin(), state.begin() + std::ptrdiff_t(size));
    EXPECT_THROW(loadInto(target, prefix), InputError) << size;
  }
  for (std::size_t cut = 1; cut <= 16; ++cut) {
    const std::vector<std::uint8_t> prefix(state.begin(), state.end() - std::ptrdiff_t(cut));
    EXPECT_THROW(loadInto(target, prefix), InputError) << cut;
  }
  EXPECT_EQ(stateOf(target), before);
  EXPECT_TRUE(target.estimate()->T_map_base.matrix() == estimate.T_map_base.matrix());
  loadInto(target, state);  // the whole state still loads
  EXPECT_EQ(stateOf(target), state);
}

TEST_F(CheckpointTest, CorruptStateThrows) {
  filter_.setInitialPose(makePose2(2, 1.5, 0), Eigen::Matrix3d::Identity() * 0.01, 0);
  const std::vector<std::uint8_t> state = stateOf(filter_);
  MonteCarloLocalizer target(testConfig());
  const auto corrupt = [&](const std::function<void(std::vector<std::uint8_t>&)>& change) {
    std::vector<std::uint8_t> bad = state;
    change(bad);
    EXPECT_THROW(loadInto(target, bad), InputError);
    EXPECT_FALSE(target.estimate().has_value());
  };
  corrupt([](auto& bad) { bad[0] = 'X'; });                        // magic
  corrupt([](auto& bad) { putU32(bad, 4, 99); });                  // version
  const std::size_t count = particleCountOffset(state, filter_);  // 40 bytes a particle
  const std::size_t n = filter_.particles().size();
  corrupt([&](auto& bad) { putU32(bad, count, 0xFFFFFFFFu); });   // fails before allocating
  corrupt([&](auto& bad) { putU32(bad, count, 10 * 2000); });     // the bound: runs out of bytes
  corrupt([&](auto& bad) { bad[count + 4 + 7] = 0x7F, bad[count + 4 + 6] = 0xF8; });  // x NaN
  corrupt([&](auto& bad) { putU32(bad, count + 4 + 28, 1); });     // ramp 1 of a 1-ramp layout
  corrupt([&](auto& bad) { putU32(bad, count + 4 + 28, static_cast<std::uint32_t>(-2)); });
  corrupt([&](auto& bad) { putU32(bad, count + 4 + 40 * n, static_cast<std::uint32_t>(n - 1)); });
  EXPECT_NO_THROW(loadInto(target, state));
}

TEST_F(CheckpointTest, UnreadableGeneratorStateThrows) {
  // Before any draw the generator is as seeded, so its text can be found in the state.
  const std::vector<std::uint8_t> state = stateOf(filter_);
  std::ostringstream text;
  text << std::mt19937_64(testConfig().seed);
  const std::string rng = text.str();
  const auto at = std::search(state.begin(), state.end(), rng.begin(), rng.end());
  ASSERT_NE(at, state.end());
  std::vector<std::uint8_t> bad = state;
  bad[static_cast<std::size_t>(at - state.begin()) + 3] = 'x';
  MonteCarloLocalizer target(testConfig());
  EXPECT_THROW(loadInto(target, bad), InputError);
  EXPECT_NO_THROW(loadInto(target, state));
}

}  // namespace
}  // namespace mlm::base_station
