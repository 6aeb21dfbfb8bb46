// For the offline tools that run the cores on the simulator without ROS: a world named on the
// command line, and a simulated robot frame as the follower core's input (scan, odometry, IMU
// attitude with the gyro's heading).
#pragma once

#include "multilevel_mapping/follower/scan_sync.hpp"
#include "multilevel_mapping/sim/simulator.hpp"

#include <string>

namespace mlm::tools {

/// A built-in world's file (sim/worlds/<name>.yaml), or `world` itself when it is a path.
inline std::string worldPath(const std::string& world) {
  if (world.find('/') != std::string::npos || world.find(".yaml") != std::string::npos) {
    return world;
  }
  return MLM_SOURCE_DIR "/sim/worlds/" + world + ".yaml";
}

/// `frame` must carry a 2D scan. The gyro's heading is integrated in `gyro_yaw` frame by frame.
inline follower::SyncedScan syncedScanOf(const sim::RobotFrame& frame,
                                         follower::GyroYawIntegrator& gyro_yaw) {
  follower::SyncedScan input;
  input.scan.stamp_s = frame.stamp_s;
  input.scan.angle_min_rad = frame.scan->angle_min_rad;
  input.scan.angle_increment_rad = frame.scan->angle_increment_rad;
  input.scan.range_min_m = frame.scan->range_min_m;
  input.scan.range_max_m = frame.scan->range_max_m;
  input.scan.ranges_m = frame.scan->ranges_m;
  input.T_odom_base = frame.T_odom_base;
  Pose3 imu = Pose3::Identity();
  imu.linear() = frame.imu.orientation.normalized().toRotationMatrix();
  const Vector3 rpy = rollPitchYawOf(imu);
  input.attitude = {rpy.x(), rpy.y(),
                    gyro_yaw.add(frame.stamp_s, frame.imu.angular_velocity_radps, rpy.x(), rpy.y())};
  return input;
}

}  // namespace mlm::tools
