// Pairs each 3D LiDAR cloud with the wheel odometry and the IMU attitude at its stamp. Unlike
// the follower's scan synchronizer, a cloud does not need the IMU: through an IMU gap it goes on
// with the attitude left out, and the LiDAR odometry keeps roll and pitch by itself. ROS-free.
#pragma once

#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/follower/scan_sync.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

namespace mlm::leader {

/// One LiDAR turn as the pipeline takes it.
struct Cloud {
  double stamp_s = 0.0;
  Points points_in_lidar;
  /// For evaluation only (simulated clouds): what each point hit, as sim::SurfaceClass
  /// values; empty for real clouds.
  std::vector<std::uint8_t> surface;
};

/// A cloud with the odometry interpolated at its stamp and, when the IMU covers the stamp, the
/// attitude.
struct SyncedCloud {
  Cloud cloud;
  Pose2 T_odom_base = Pose2::Identity();
  std::optional<follower::Attitude> attitude;
};

class CloudSynchronizer {
 public:
  /// A cloud waits for IMU samples around its stamp while the odometry has run less than
  /// `imu_wait_s` past it and `imu_expected` (see setImuExpected) holds; after that it goes on
  /// without an attitude. Clouds whose stamp the odometry never covers within `max_wait_s`
  /// are dropped.
  explicit CloudSynchronizer(double imu_wait_s = 0.3, double max_wait_s = 1.0)
      : imu_wait_s_(imu_wait_s), max_wait_s_(max_wait_s) {}

  /// False when the sample or cloud is older than the newest one of its stream (ignored).
  bool addOdometry(double stamp_s, const Pose2& T_odom_base);
  bool addAttitude(double stamp_s, const follower::Attitude& attitude);
  bool addCloud(Cloud cloud);
  /// Whether an IMU is there to wait for at all (a node sets false while its IMU topic has no
  /// publisher, so that a robot without an IMU is not held back).
  void setImuExpected(bool expected) { imu_expected_ = expected; }

  /// The clouds that can go now, oldest first.
  std::vector<SyncedCloud> popReady();
  std::size_t droppedClouds() const { return dropped_; }
  /// Clouds that went on without an attitude because the IMU did not cover their stamp.
  std::size_t cloudsWithoutAttitude() const { return without_attitude_; }

  /// The samples and clouds waiting, the newest cloud stamp, the counts and imu_expected, not
  /// the waits given to the constructor, for a checkpoint (features_state.cpp): loaded, it goes
  /// on where it was. loadState throws InputError, changing nothing, on bad bytes.
  void saveState(bytes::Writer& out) const;
  void loadState(bytes::Reader& in);

 private:
  struct OdomSample {
    double stamp_s;
    Pose2 T_odom_base;
  };
  struct AttitudeSample {
    double stamp_s;
    follower::Attitude attitude;
  };
  std::optional<Pose2> odometryAt(double stamp_s) const;
  std::optional<follower::Attitude> attitudeAt(double stamp_s) const;

  double imu_wait_s_;
  double max_wait_s_;
  bool imu_expected_ = true;
  std::deque<OdomSample> odometry_;
  std::deque<AttitudeSample> attitude_;
  std::deque<Cloud> clouds_;
  std::optional<double> newest_stamp_s_;  ///< of every cloud added, processed ones included
  std::size_t dropped_ = 0;
  std::size_t without_attitude_ = 0;
};

}  // namespace mlm::leader
