#include "multilevel_mapping/leader/cloud_sync.hpp"

#include <gtest/gtest.h>

namespace mlm::leader {
namespace {

Cloud cloudAt(double t) {
  Cloud cloud;
  cloud.stamp_s = t;
  cloud.points_in_lidar = {Eigen::Vector3f(1, 2, 3)};
  return cloud;
}

follower::Attitude pitched(double pitch) {
  follower::Attitude attitude;
  attitude.pitch_rad = pitch;
  return attitude;
}

TEST(CloudSynchronizer, ACloudWaitsForItsOdometryAndImuThenGetsBothInterpolated) {
  CloudSynchronizer sync;
  sync.addOdometry(0.0, makePose2(0, 0, 0));
  sync.addAttitude(0.0, pitched(0.0));
  EXPECT_TRUE(sync.addCloud(cloudAt(0.05)));
  EXPECT_TRUE(sync.popReady().empty());
  sync.addOdometry(0.1, makePose2(1, 0, 0.2));
  EXPECT_TRUE(sync.popReady().empty());  // the IMU sample after the stamp is on its way
  sync.addAttitude(0.1, pitched(0.1));
  const std::vector<SyncedCloud> ready = sync.popReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_NEAR(ready[0].T_odom_base.translation().x(), 0.5, 1e-12);
  EXPECT_NEAR(yawOf(ready[0].T_odom_base), 0.1, 1e-12);
  ASSERT_TRUE(ready[0].attitude);
  EXPECT_NEAR(ready[0].attitude->pitch_rad, 0.05, 1e-12);
  EXPECT_EQ(ready[0].cloud.points_in_lidar.size(), 1u);
}

TEST(CloudSynchronizer, ThroughAnImuGapCloudsGoOnWithoutAttitude) {
  CloudSynchronizer sync(0.3);
  sync.addAttitude(0.0, pitched(0.0));
  for (int k = 0; k <= 10; ++k) sync.addOdometry(0.1 * k, makePose2(0.1 * k, 0, 0));
  sync.addCloud(cloudAt(0.5));  // the IMU stopped at 0.0; odometry ran 0.5 s past the cloud
  const std::vector<SyncedCloud> ready = sync.popReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_FALSE(ready[0].attitude);
  EXPECT_EQ(sync.cloudsWithoutAttitude(), 1u);
  // Without an IMU at all (no publisher), a cloud does not wait.
  CloudSynchronizer no_imu;
  no_imu.setImuExpected(false);
  no_imu.addOdometry(0.0, Pose2::Identity());
  no_imu.addCloud(cloudAt(0.0));
  EXPECT_EQ(no_imu.popReady().size(), 1u);
}

TEST(CloudSynchronizer, OutOfOrderInputIsRefusedAndUncoveredCloudsAreDropped) {
  CloudSynchronizer sync(0.3, 1.0);
  EXPECT_TRUE(sync.addCloud(cloudAt(1.0)));
  EXPECT_FALSE(sync.addCloud(cloudAt(0.5)));
  EXPECT_TRUE(sync.addOdometry(1.5, Pose2::Identity()));
  EXPECT_FALSE(sync.addOdometry(1.2, Pose2::Identity()));
  // The odometry begins after the cloud: it can never be covered.
  EXPECT_TRUE(sync.popReady().empty());
  EXPECT_EQ(sync.droppedClouds(), 1u);
}

TEST(CloudSynchronizer, ACloudOlderThanOneAlreadyHandedOutIsRefused) {
  CloudSynchronizer sync(0.3, 1.0);
  sync.setImuExpected(false);
  for (int i = 0; i <= 20; ++i) sync.addOdometry(0.1 * i, Pose2::Identity());
  EXPECT_TRUE(sync.addCloud(cloudAt(1.0)));
  ASSERT_EQ(sync.popReady().size(), 1u);
  // The queue is empty now, but 0.95 s is still older than the cloud handed out.
  EXPECT_FALSE(sync.addCloud(cloudAt(0.95)));
  EXPECT_TRUE(sync.addCloud(cloudAt(1.05)));
  EXPECT_EQ(sync.popReady().size(), 1u);
  EXPECT_EQ(sync.droppedClouds(), 0u);
}

}  // namespace
}  // namespace mlm::leader
