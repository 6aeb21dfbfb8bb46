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

}  // namespace
}  // namespace mlm::base_station
