#include "multilevel_mapping/follower/scan_sync.hpp"

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>

namespace mlm::follower {
namespace {

Scan scanAt(double t) {
  Scan scan;
  scan.stamp_s = t;
  scan.ranges_m = {1.0f};
  return scan;
}

TEST(ScanSynchronizer, IdenticalStampsMatchAtOnce) {
  ScanSynchronizer sync;
  sync.addScan(scanAt(1.0));
  EXPECT_TRUE(sync.popReady().empty());  // no odometry, no IMU yet
  sync.addOdometry(1.0, makePose2(2.0, 0.0, 0.0));
  EXPECT_TRUE(sync.popReady().empty());
  sync.addAttitude(1.0, Attitude{0.0, 0.1, std::nullopt});
  const auto ready = sync.popReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_DOUBLE_EQ(ready[0].T_odom_base.translation().x(), 2.0);
  EXPECT_DOUBLE_EQ(ready[0].attitude.pitch_rad, 0.1);
}

TEST(ScanSynchronizer, InterpolatesBetweenSamples) {
  ScanSynchronizer sync;
  sync.addOdometry(0.0, makePose2(0.0, 0.0, 3.0));
  sync.addAttitude(0.0, Attitude{0.0, 0.0, std::nullopt});
  sync.addScan(scanAt(0.25));
  sync.addOdometry(1.0, makePose2(4.0, 0.0, -3.0));  // yaw wraps through pi
  sync.addAttitude(1.0, Attitude{0.4, 0.8, std::nullopt});
  const auto ready = sync.popReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_NEAR(ready[0].T_odom_base.translation().x(), 1.0, 1e-12);
  const double expected_yaw = wrapAngle(3.0 + 0.25 * wrapAngle(-3.0 - 3.0));
  EXPECT_NEAR(yawOf(ready[0].T_odom_base), expected_yaw, 1e-9);
  EXPECT_NEAR(ready[0].attitude.roll_rad, 0.1, 1e-12);
  EXPECT_NEAR(ready[0].attitude.pitch_rad, 0.2, 1e-12);
}

TEST(ScanSynchronizer, DropsScansBeforeTheFirstSampleAndOutOfOrderInput) {
  ScanSynchronizer sync;
  sync.addScan(scanAt(0.5));
  sync.addOdometry(1.0, Pose2::Identity());
  sync.addAttitude(1.0, Attitude{});
  EXPECT_TRUE(sync.popReady().empty());
  EXPECT_EQ(sync.droppedScans(), 1u);
  EXPECT_FALSE(sync.addOdometry(0.9, Pose2::Identity()));
  EXPECT_TRUE(sync.addScan(scanAt(1.0)));
  EXPECT_FALSE(sync.addScan(scanAt(1.0)));
  EXPECT_EQ(sync.popReady().size(), 1u);
}

TEST(ScanSynchronizer, AScanDeliveredAgainAfterItWasMatchedIsRefused) {
  // A restarted node may be sent a frame again that it already had (sim_node's lockstep
  // resend): matching it twice would map the scan twice.
  ScanSynchronizer sync;
  sync.addOdometry(1.0, Pose2::Identity());
  sync.addAttitude(1.0, Attitude{});
  EXPECT_TRUE(sync.addScan(scanAt(1.0)));
  EXPECT_EQ(sync.popReady().size(), 1u);
  EXPECT_FALSE(sync.addScan(scanAt(1.0)));
  EXPECT_FALSE(sync.addScan(scanAt(0.9)));
  EXPECT_TRUE(sync.popReady().empty());
  EXPECT_TRUE(sync.addScan(scanAt(1.1)));
}

TEST(ScanSynchronizer, ScanArrivingAfterNewerSamplesStillMatches) {
  // Replayed bags deliver each topic on its own connection: odometry and IMU of the next frame
  // may come before the scan of this one.
  ScanSynchronizer sync;
  sync.addOdometry(0.0, makePose2(0.0, 0.0, 0.0));
  sync.addAttitude(0.0, Attitude{});
  sync.addScan(scanAt(0.0));
  EXPECT_EQ(sync.popReady().size(), 1u);
  sync.addOdometry(0.1, makePose2(1.0, 0.0, 0.0));
  sync.addAttitude(0.1, Attitude{});
  EXPECT_TRUE(sync.popReady().empty());
  sync.addOdometry(0.2, makePose2(2.0, 0.0, 0.0));
  sync.addAttitude(0.2, Attitude{});
  EXPECT_TRUE(sync.popReady().empty());
  sync.addScan(scanAt(0.1));
  const auto ready = sync.popReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_DOUBLE_EQ(ready[0].T_odom_base.translation().x(), 1.0);
  EXPECT_EQ(sync.droppedScans(), 0u);
}

TEST(ScanSynchronizer, ScanWaitingTooLongIsDropped) {
  ScanSynchronizer sync(0.5);
  sync.addOdometry(0.0, Pose2::Identity());
  sync.addAttitude(0.0, Attitude{});
  sync.addScan(scanAt(0.1));
  sync.addAttitude(0.2, Attitude{});  // odometry stalls at 0.0 s
  EXPECT_TRUE(sync.popReady().empty());
  EXPECT_EQ(sync.droppedScans(), 0u);
  for (double t = 0.3; t < 1.0; t += 0.1) sync.addAttitude(t, Attitude{});
  sync.addOdometry(0.05, Pose2::Identity());
  EXPECT_TRUE(sync.popReady().empty());
  // Newest odometry 0.05 s: the scan is not waited for longer than min(newest) - stamp > 0.5 s.
  sync.addOdometry(0.09, Pose2::Identity());
  sync.addOdometry(0.7, Pose2::Identity());
  EXPECT_EQ(sync.popReady().size(), 1u);  // now both bracket 0.1 s
}

TEST(ScanSynchronizer, WithoutAnyImuScansAreDroppedAndCountedNotQueued) {
  ScanSynchronizer sync(0.5);
  for (int i = 0; i < 20; ++i) {
    sync.addOdometry(0.1 * i, Pose2::Identity());
    sync.addScan(scanAt(0.1 * i));
    EXPECT_TRUE(sync.popReady().empty());
  }
  EXPECT_GE(sync.droppedScans(), 14u);  // all but those within max_wait of the newest scan
  EXPECT_EQ(sync.droppedWithoutAttitude(), sync.droppedScans());
  EXPECT_EQ(sync.droppedWithoutOdometry(), 0u);
}

TEST(ScanShape, FewerRangesThanAnnouncedOrABadIncrementIsAProblem) {
  const double step = M_PI / 360.0;
  EXPECT_FALSE(scanShapeProblem(-M_PI, -M_PI + 719 * step, step, 720));  // angle_max: last beam
  EXPECT_FALSE(scanShapeProblem(-M_PI, M_PI, step, 720));               // angle_max: sweep end
  const auto lost = scanShapeProblem(-M_PI, -M_PI + 719 * step, step, 700);
  ASSERT_TRUE(lost.has_value());
  EXPECT_NE(lost->find("700 ranges"), std::string::npos);
  EXPECT_NE(lost->find("720"), std::string::npos);
  EXPECT_TRUE(scanShapeProblem(0.0, 1.0, 0.0, 10));
  EXPECT_TRUE(scanShapeProblem(0.0, 1.0, std::numeric_limits<double>::quiet_NaN(), 10));
}

TEST(GyroYawIntegrator, IntegratesTheWorldYawRateAndIgnoresOlderSamples) {
  GyroYawIntegrator gyro;
  EXPECT_DOUBLE_EQ(gyro.add(0.0, Vector3(0, 0, 0.5), 0.0, 0.0), 0.0);  // the first sample starts
  for (int i = 1; i <= 10; ++i) gyro.add(0.1 * i, Vector3(0, 0, 0.5), 0.0, 0.0);
  EXPECT_NEAR(gyro.add(1.0, Vector3(0, 0, 9.0), 0.0, 0.0), 0.5, 1e-12);  // same stamp: no time
  EXPECT_NEAR(gyro.add(0.5, Vector3(0, 0, 9.0), 0.0, 0.0), 0.5, 1e-12);  // older: ignored
  // Pitched by 30 degrees, turning about the world's vertical at 0.2 rad/s: the body sees the
  // rate split between its z and x axes, and the integral is the world yaw again.
  GyroYawIntegrator pitched(5.0);  // samples 2 s apart are no gap here
  const double pitch = M_PI / 6;
  const Vector3 in_base(-std::sin(pitch) * 0.2, 0.0, std::cos(pitch) * 0.2);
  pitched.add(0.0, in_base, 0.0, pitch);
  EXPECT_NEAR(pitched.add(2.0, in_base, 0.0, pitch), 0.4, 1e-12);
}

// An IMU that drops out for 2 s: the turn over the gap is unknown, so nothing is counted for
// it and a new span starts; the synchronizer gives no gyro heading between samples of two
// spans.
TEST(GyroYawIntegrator, AGapCountsNothingAndStartsANewSpan) {
  GyroYawIntegrator gyro(0.5);
  for (int i = 0; i <= 10; ++i) gyro.add(0.1 * i, Vector3(0, 0, 0.5), 0.0, 0.0);
  EXPECT_EQ(gyro.span(), 0u);
  EXPECT_FALSE(gyro.lastGapS());
  EXPECT_NEAR(gyro.add(3.0, Vector3(0, 0, 9.0), 0.0, 0.0), 0.5, 1e-12);
  EXPECT_EQ(gyro.span(), 1u);
  ASSERT_TRUE(gyro.lastGapS());
  EXPECT_NEAR(*gyro.lastGapS(), 2.0, 1e-12);
  EXPECT_NEAR(gyro.add(3.4, Vector3(0, 0, 1.0), 0.0, 0.0), 0.9, 1e-12);  // 0.4 s: no gap
  EXPECT_FALSE(gyro.lastGapS());
  EXPECT_EQ(gyro.span(), 1u);

  ScanSynchronizer sync;
  sync.addOdometry(0.0, makePose2(0, 0, 0));
  sync.addOdometry(4.0, makePose2(0, 0, 0));
  sync.addAttitude(1.0, Attitude{0.0, 0.0, 0.5, 0});
  sync.addAttitude(3.0, Attitude{0.0, 0.0, 0.5, 1});
  sync.addAttitude(3.4, Attitude{0.0, 0.0, 0.9, 1});
  sync.addScan(scanAt(2.0));  // in the gap
  sync.addScan(scanAt(3.2));  // after it
  const std::vector<SyncedScan> ready = sync.popReady();
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_FALSE(ready[0].attitude.gyro_yaw_rad);
  EXPECT_EQ(ready[0].attitude.gyro_span, 1u);
  ASSERT_TRUE(ready[1].attitude.gyro_yaw_rad);
  EXPECT_NEAR(*ready[1].attitude.gyro_yaw_rad, 0.7, 1e-12);
  EXPECT_EQ(ready[1].attitude.gyro_span, 1u);
}

// Feeds step `i` of a drive: odometry at 100 Hz, IMU at 200 Hz (a gyro yaw on every other
// sample), a scan at 10 Hz that arrives a little after the samples around it.
void feedStep(ScanSynchronizer& sync, int i) {
  const double t = 0.005 * i;
  sync.addAttitude(t, Attitude{0.01 * std::sin(t), 0.02 * t, i % 2 ? std::optional<double>(0.3 * t) : std::nullopt});
  if (i % 2 == 0) sync.addOdometry(t, makePose2(0.5 * t, 0.1 * t * t, 0.3 * t));
  if (i % 20 == 7) sync.addScan(scanAt(t - 0.02));
}

TEST(ScanSynchronizerState, ARestoredSynchronizerPairsTheNextScansAsTheLiveOneDoes) {
  ScanSynchronizer live;
  for (int i = 0; i < 250; ++i) feedStep(live, i);
  live.popReady();
  feedStep(live, 250);  // a scan and samples waiting
  bytes::Writer out;
  live.saveState(out);
  ScanSynchronizer restored;
  bytes::Reader in(out.data(), "sync state");
  restored.loadState(in);
  EXPECT_EQ(in.left(), 0u);
  for (int i = 251; i < 400; ++i) {
    feedStep(live, i);
    feedStep(restored, i);
    const std::vector<SyncedScan> a = live.popReady();
    const std::vector<SyncedScan> b = restored.popReady();
    ASSERT_EQ(a.size(), b.size()) << i;
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].scan.stamp_s, b[k].scan.stamp_s);
      EXPECT_TRUE(a[k].T_odom_base.matrix() == b[k].T_odom_base.matrix()) << i;
      EXPECT_EQ(a[k].attitude.pitch_rad, b[k].attitude.pitch_rad) << i;
      EXPECT_EQ(a[k].attitude.gyro_yaw_rad, b[k].attitude.gyro_yaw_rad) << i;
    }
  }
  EXPECT_EQ(live.droppedScans(), restored.droppedScans());
  // Cut anywhere, the state is an InputError and the synchronizer keeps what it had.
  for (std::size_t cut = 0; cut < out.data().size(); cut += 13) {
    bytes::Reader part(out.data().data(), cut, "sync state");
    EXPECT_THROW(restored.loadState(part), InputError) << cut;
  }
  feedStep(live, 400);
  feedStep(restored, 400);
  EXPECT_EQ(live.popReady().size(), restored.popReady().size());
}

}  // namespace
}  // namespace mlm::follower
