// A simulated leader frame as the input of the leader core's pipeline, for the leader's tests,
// benchmarks and offline tool. gtest-free.
#pragma once

#include "multilevel_mapping/leader/cloud_sync.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <cstdint>
#include <optional>

namespace mlm::test {

/// A simulated leader frame as the leader core's input: the turn with its surface class, the
/// wheel odometry and the IMU's roll and pitch (no gyro heading: the leader does not use it).
inline leader::SyncedCloud syncedCloudOf(const sim::RobotFrame& frame) {
  leader::SyncedCloud input;
  input.cloud.stamp_s = frame.stamp_s;
  input.cloud.points_in_lidar = frame.scan3d->points_in_lidar;
  input.cloud.surface.reserve(frame.scan3d->surface.size());
  for (sim::SurfaceClass s : frame.scan3d->surface) {
    input.cloud.surface.push_back(static_cast<std::uint8_t>(s));
  }
  input.T_odom_base = frame.T_odom_base;
  Pose3 imu = Pose3::Identity();
  imu.linear() = frame.imu.orientation.normalized().toRotationMatrix();
  const Vector3 rpy = rollPitchYawOf(imu);
  input.attitude = follower::Attitude{rpy.x(), rpy.y(), std::nullopt};
  return input;
}

}  // namespace mlm::test
