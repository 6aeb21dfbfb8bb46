// sensor_msgs -> the follower core's sensor types, for every node that feeds a ScanSynchronizer
// (the follower's mapper, the base station's localizer).
#pragma once

#include "multilevel_mapping/follower/scan_sync.hpp"

#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>

namespace mlm::follower {

/// The scan's stamp, angles, range limits and ranges, unchanged (REP 117 infinities kept).
Scan fromLaserScanMsg(const sensor_msgs::LaserScan& msg);

/// Roll and pitch of the IMU's orientation; the gyro's heading through `gyro_yaw` unless the
/// message marks angular_velocity_covariance[0] = -1 (no gyro, as sensor_msgs/Imu defines).
Attitude attitudeFromImuMsg(const sensor_msgs::Imu& msg, GyroYawIntegrator& gyro_yaw);

}  // namespace mlm::follower
