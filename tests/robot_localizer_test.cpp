#include "multilevel_mapping/base_station/robot_localizer.hpp"
#include "multilevel_mapping/base_station/scan_observation.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include "mcl_test_world.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

namespace mlm::base_station {
namespace {

using namespace test;

RobotLocalizerConfig localizerConfig() {
  RobotLocalizerConfig config;
  config.mcl = testConfig();
  config.relocalize_period_s = 0.5;
  return config;
}

class RobotLocalizerTest : public ::testing::Test {
 protected:
  RobotLocalizerTest() : localizer_(localizerConfig(), LevelLayout{}) {
    localizer_.setLevelMap(0, grid_, 0.0);
  }
  // Drives `truth` with drifting odometry; returns the index of the first pose at which the
  // estimate is converged and within 0.1 m and 0.1 rad, if any.
  std::optional<std::size_t> driveUntilFound(const std::vector<Pose2>& truth, std::size_t first = 0) {
    std::optional<std::size_t> found;
    for (std::size_t i = first; i < truth.size(); ++i) {
      const Pose2 T_odom_base = i == 0 ? odometry_.pose() : odometry_.next(truth[i - 1], truth[i]);
      localizer_.update(0.1 * static_cast<double>(i), T_odom_base, scan(walls_, truth[i], rng_));
      const auto estimate = localizer_.estimate();
      if (!found && estimate && estimate->converged && positionError(*estimate, truth[i]) < 0.1 &&
          yawError(*estimate, truth[i]) < 0.1) {
        found = i;
      }
    }
    return found;
  }

  std::vector<Segment> walls_ = roomWalls();
  OccupancyGrid grid_ = rasterise(walls_, 0, 0, 10, 6);  // its origin is (-0.5, -0.5)
  RobotLocalizer localizer_;
  NoisyOdometry odometry_{3};
  std::mt19937_64 rng_{9};
};

TEST_F(RobotLocalizerTest, RelocalizerFindsTheTruePoseInMapCoordinates) {
  ScanRelocalizer relocalizer;
  relocalizer.setLevelMap(0, grid_);
  const Pose2 truth = makePose2(3.0, 2.0, 0.4);
  const std::vector<PoseHypothesis> found = relocalizer.hypotheses(scan(walls_, truth, rng_));
  ASSERT_FALSE(found.empty());
  const auto near = std::find_if(found.begin(), found.end(), [&](const PoseHypothesis& h) {
    return (h.T_map_base.translation() - truth.translation()).norm() < 0.1 &&
           std::abs(wrapAngle(yawOf(h.T_map_base) - yawOf(truth))) < 0.05;
  });
  ASSERT_NE(near, found.end());
  EXPECT_EQ(near->level, 0);
  EXPECT_GT(near->score, 0.7);
  EXPECT_TRUE(std::is_sorted(found.begin(), found.end(), [](const auto& a, const auto& b) {
    return a.score > b.score;
  }));
  EXPECT_TRUE(relocalizer.hypotheses(Observation{}).empty());
}

TEST_F(RobotLocalizerTest, GlobalLocalizationFromScanMatchedHypotheses) {
  EXPECT_FALSE(localizer_.poseInMap(Pose2::Identity()).has_value());
  localizer_.requestGlobalLocalization();
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  const auto found = driveUntilFound(truth);
  ASSERT_TRUE(found.has_value());
  EXPECT_LT(*found, 20u);
  EXPECT_FALSE(localizer_.globalLocalizationPending());
  // Between filter updates the pose in map follows odometry through map -> odom.
  const Pose3 pose = *localizer_.poseInMap(odometry_.pose());
  EXPECT_LT((pose.translation().head<2>() - truth.back().translation()).norm(), 0.1);
}

TEST_F(RobotLocalizerTest, RecoversWhenItsBeliefIsWrong) {
  // A kidnapped robot, as the filter sees it: tracking, then the belief is 4 m and 2 rad off.
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  localizer_.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  ASSERT_TRUE(driveUntilFound({truth.begin(), truth.begin() + 20}).has_value());
  localizer_.setInitialPose(truth[20] * makePose2(0.0, 4.0, 2.0),
                            Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  ASSERT_GT(positionError(*localizer_.estimate(), truth[20]), 1.0);
  const auto found = driveUntilFound(truth, 21);
  ASSERT_TRUE(found.has_value());
  EXPECT_LT(*found - 21, 100u);
  EXPECT_LT(positionError(*localizer_.estimate(), truth.back()), 0.1);
}

TEST(ScanObservation, EndpointsInBaseWithinRangeAndNoneWhenTilted) {
  follower::Scan scan;
  scan.angle_min_rad = 0.0;
  scan.angle_increment_rad = M_PI / 2;
  scan.range_min_m = 0.1;
  scan.range_max_m = 30.0;
  scan.ranges_m = {2.0f, 20.0f, std::numeric_limits<float>::infinity(), 3.0f};
  const Pose3 T_base_lidar = makePose3(Vector3(0.2, 0.0, 0.3), 0, 0, 0);
  ScanObservationConfig config;
  config.max_range_m = 10.0;
  const Observation level = observationFromScan(scan, {0.0, 0.0, std::nullopt}, T_base_lidar, config);
  ASSERT_EQ(level.endpoints_in_base.size(), 2u);  // 20 m is beyond 10 m, +inf is no return
  EXPECT_NEAR(level.endpoints_in_base[0].x(), 2.2, 1e-9);
  EXPECT_NEAR(level.endpoints_in_base[1].y(), -3.0, 1e-9);
  EXPECT_NEAR(level.sensor_in_base.x(), 0.2, 1e-12);
  const Observation tilted =
      observationFromScan(scan, {0.0, 2.0 * config.max_tilt_rad, std::nullopt}, T_base_lidar, config);
  EXPECT_TRUE(tilted.endpoints_in_base.empty());
}

TEST(HorizontalOdometry, ScalesTheStepsByTheCosineOfThePitch) {
  HorizontalOdometry odometry;
  const Pose2 start = makePose2(1.0, 2.0, M_PI / 2);
  EXPECT_TRUE(odometry.update(start, 0.0).isApprox(start));
  // 1 m along an 11.31 degree ramp (heading +y) is 0.9806 m of horizontal travel.
  const double pitch = std::atan(0.2);
  const Pose2 horizontal = odometry.update(start * makePose2(1.0, 0.0, 0.0), -pitch);
  EXPECT_NEAR(horizontal.translation().x(), 1.0, 1e-9);
  EXPECT_NEAR(horizontal.translation().y(), 2.0 + std::cos(pitch), 1e-9);
  EXPECT_NEAR(yawOf(horizontal), M_PI / 2, 1e-12);
}

TEST(RobotLocalizerConfig, LoaderReadsAndRejects) {
  RobotLocalizerConfig config;
  ConfigReader reader(YAML::Load("{relocalize_period_s: 2.0, verify_scans: 5, "
                                 "relocalizer: {tile_m: 6.0}, mcl: {max_beams: 40}}"),
                      "test");
  loadRobotLocalizerConfig(reader, config);
  EXPECT_DOUBLE_EQ(config.relocalize_period_s, 2.0);
  EXPECT_EQ(config.verify_scans, 5);
  EXPECT_DOUBLE_EQ(config.relocalizer.tile_m, 6.0);
  EXPECT_EQ(config.mcl.max_beams, 40);
  for (const char* bad : {"{verify_scans: 0}", "{verify_min_fit: 1.5}", "{relocalize_period_s: -1}",
                          "{relocalizer: {yaw_sectors: 0}}", "{unknown: 1}"}) {
    RobotLocalizerConfig ignored;
    ConfigReader bad_reader(YAML::Load(bad), "test");
    EXPECT_THROW(loadRobotLocalizerConfig(bad_reader, ignored), InputError) << bad;
  }
}

// Checkpoints: the state as bytes, compared whole between two localizers.
std::vector<std::uint8_t> stateOf(const RobotLocalizer& localizer) {
  bytes::Writer out;
  localizer.saveState(out);
  return out.data();
}

void loadInto(RobotLocalizer& localizer, const std::vector<std::uint8_t>& state) {
  bytes::Reader in(state, "checkpoint");
  localizer.loadState(in);
}

TEST_F(RobotLocalizerTest, RestoredLocalizerContinuesExactlyWhileLost) {
  // The kidnapped robot of RecoversWhenItsBeliefIsWrong, saved while it tracks, while it is lost
  // and verifies scan-matched hypotheses, and after it recovered.
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  struct Step {
    double stamp_s;
    Pose2 T_odom_base;
    Observation observation;
  };
  struct Snapshot {
    RobotLocalizerUpdate update;
    std::optional<LocalizationEstimate> estimate;
    std::optional<Pose2> T_map_odom;
    std::vector<Particle> particles;
    std::vector<std::uint8_t> state;
  };
  constexpr std::size_t kKidnap = 20;
  const Pose2 wrong = truth[kKidnap] * makePose2(0.0, 4.0, 2.0);
  const Eigen::Matrix3d covariance = Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal();
  localizer_.setInitialPose(truth[0], covariance, 0);
  std::vector<Step> steps;
  std::vector<Snapshot> after;  // after[k]: the original after step k
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Pose2 T_odom_base = k == 0 ? odometry_.pose() : odometry_.next(truth[k - 1], truth[k]);
    steps.push_back({0.1 * static_cast<double>(k), T_odom_base, scan(walls_, truth[k], rng_)});
    if (k == kKidnap) localizer_.setInitialPose(wrong, covariance, 0);
    const RobotLocalizerUpdate update =
        localizer_.update(steps[k].stamp_s, T_odom_base, steps[k].observation);
    after.push_back({update, localizer_.estimate(), localizer_.T_map_odom(),
                     localizer_.filter().particles(), stateOf(localizer_)});
  }
  // The stretch is as RecoversWhenItsBeliefIsWrong found it: lost at the kidnap, hypotheses
  // searched and verified, and the filter back at the truth (reseeded by a verified one, or on
  // its own by injection, the verified one then confirming it).
  const auto any = [&](std::size_t from, std::size_t to, auto what) {
    return std::any_of(after.begin() + from, after.begin() + to, what);
  };
  ASSERT_TRUE(any(kKidnap, 40, [](const Snapshot& s) { return s.update.hypotheses > 0; }));
  ASSERT_TRUE(after[39].estimate.has_value());
  ASSERT_LT((after[39].estimate->T_map_base.translation() - truth[39].translation()).norm(), 0.3);

  // Saved after any of these steps, restored into a localizer with the map, it continues as the
  // original did.
  for (std::size_t saved = kKidnap - 2; saved < 40; ++saved) {
    RobotLocalizer restored(localizerConfig(), LevelLayout{});
    loadInto(restored, after[saved].state);
    restored.setLevelMap(0, grid_, 0.0);  // the map may come after the state
    ASSERT_EQ(stateOf(restored), after[saved].state);
    for (std::size_t k = saved + 1; k <= saved + 8; ++k) {
      SCOPED_TRACE("saved after step " + std::to_string(saved) + ", step " + std::to_string(k));
      if (k == kKidnap) restored.setInitialPose(wrong, covariance, 0);
      const RobotLocalizerUpdate update =
          restored.update(steps[k].stamp_s, steps[k].T_odom_base, steps[k].observation);
      const Snapshot& expected = after[k];
      EXPECT_EQ(update.filter.status, expected.update.filter.status);
      EXPECT_EQ(update.filter.injection_probability, expected.update.filter.injection_probability);
      EXPECT_EQ(update.hypotheses, expected.update.hypotheses);
      EXPECT_EQ(update.verified_reseed, expected.update.verified_reseed);
      ASSERT_TRUE(restored.estimate().has_value());
      EXPECT_TRUE(restored.estimate()->T_map_base.matrix() ==
                  expected.estimate->T_map_base.matrix());
      EXPECT_TRUE(restored.estimate()->covariance == expected.estimate->covariance);
      ASSERT_EQ(restored.T_map_odom().has_value(), expected.T_map_odom.has_value());
      if (expected.T_map_odom) {
        EXPECT_TRUE(restored.T_map_odom()->matrix() == expected.T_map_odom->matrix());
      }
      const std::vector<Particle>& particles = restored.filter().particles();
      ASSERT_EQ(particles.size(), expected.particles.size());
      for (std::size_t i = 0; i < particles.size(); ++i) {
        const Particle& p = particles[i];
        const Particle& q = expected.particles[i];
        ASSERT_TRUE(p.x_m == q.x_m && p.y_m == q.y_m && p.yaw_rad == q.yaw_rad &&
                    p.level == q.level && p.ramp == q.ramp && p.weight == q.weight)
            << "particle " << i;
      }
      ASSERT_EQ(stateOf(restored), expected.state);  // the tracks and everything else
    }
  }
}

TEST_F(RobotLocalizerTest, PendingGlobalLocalizationSurvivesARestore) {
  localizer_.requestGlobalLocalization();
  RobotLocalizer restored(localizerConfig(), LevelLayout{});
  restored.setLevelMap(0, grid_, 0.0);
  loadInto(restored, stateOf(localizer_));
  EXPECT_TRUE(restored.globalLocalizationPending());
  EXPECT_FALSE(restored.estimate().has_value());
  const Observation observation = scan(walls_, makePose2(3.0, 2.0, 0.4), rng_);
  const RobotLocalizerUpdate a = localizer_.update(0.0, odometry_.pose(), observation);
  const RobotLocalizerUpdate b = restored.update(0.0, odometry_.pose(), observation);
  EXPECT_TRUE(a.global_seeded);
  EXPECT_TRUE(b.global_seeded);
  EXPECT_EQ(a.hypotheses, b.hypotheses);
  EXPECT_EQ(stateOf(restored), stateOf(localizer_));
}

TEST_F(RobotLocalizerTest, BadStateThrowsAndChangesNothing) {
  const std::vector<Pose2> truth = route(kLoop, 0.0);
  localizer_.setInitialPose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal(), 0);
  driveUntilFound({truth.begin(), truth.begin() + 10});
  const std::vector<std::uint8_t> state = stateOf(localizer_);
  RobotLocalizer target(localizerConfig(), LevelLayout{});
  target.setLevelMap(0, grid_, 0.0);
  target.setInitialPose(makePose2(7, 4, 1), Eigen::Matrix3d::Identity() * 0.01, 0);
  target.update(0.0, Pose2::Identity(), scan(walls_, makePose2(7, 4, 1), rng_));
  const std::vector<std::uint8_t> before = stateOf(target);
  const LocalizationEstimate estimate = *target.estimate();
  // Every prefix through the robot's own fields and the filter's header, then a sample.
  for (std::size_t size = 0; size < state.size(); size += size < 1024 ? 1 : 89) {
    const std::vector<std::uint8_t> prefix(state.begin(), state.begin() + std::ptrdiff_t(size));
    EXPECT_THROW(loadInto(target, prefix), InputError) << size;
  }
  std::vector<std::uint8_t> bad = state;
  bad[1] = 'x';
  EXPECT_THROW(loadInto(target, bad), InputError);
  EXPECT_EQ(stateOf(target), before);
  EXPECT_TRUE(target.estimate()->T_map_base.matrix() == estimate.T_map_base.matrix());
  loadInto(target, state);
  EXPECT_EQ(stateOf(target), state);
}

}  // namespace
}  // namespace mlm::base_station
