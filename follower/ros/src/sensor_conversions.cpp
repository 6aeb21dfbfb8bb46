#include "multilevel_mapping/follower/sensor_conversions.hpp"

namespace mlm::follower {

Scan fromLaserScanMsg(const sensor_msgs::LaserScan& msg) {
  Scan scan;
  scan.stamp_s = msg.header.stamp.toSec();
  scan.angle_min_rad = msg.angle_min;
  scan.angle_increment_rad = msg.angle_increment;
  scan.range_min_m = msg.range_min;
  scan.range_max_m = msg.range_max;
  scan.ranges_m = msg.ranges;
  return scan;
}

Attitude attitudeFromImuMsg(const sensor_msgs::Imu& msg, GyroYawIntegrator& gyro_yaw) {
  Pose3 orientation = Pose3::Identity();
  const auto& q = msg.orientation;
  orientation.linear() = Quaternion(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  const Vector3 rpy = rollPitchYawOf(orientation);
  Attitude attitude{rpy.x(), rpy.y(), std::nullopt};
  if (msg.angular_velocity_covariance[0] != -1.0) {
    const auto& w = msg.angular_velocity;
    attitude.gyro_yaw_rad =
        gyro_yaw.add(msg.header.stamp.toSec(), Vector3(w.x, w.y, w.z), rpy.x(), rpy.y());
    attitude.gyro_span = gyro_yaw.span();
  }
  return attitude;
}

}  // namespace mlm::follower
