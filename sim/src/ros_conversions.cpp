#include "ros_conversions.hpp"

#include <sensor_msgs/image_encodings.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>

namespace mlm::sim::conversions {

sensor_msgs::LaserScan toLaserScan(const Scan2d& scan, const std::string& frame_id,
                                   double scan_time_s) {
  sensor_msgs::LaserScan msg;
  msg.header.stamp = ros::Time(scan.stamp_s);
  msg.header.frame_id = frame_id;
  msg.angle_min = static_cast<float>(scan.angle_min_rad);
  msg.angle_increment = static_cast<float>(scan.angle_increment_rad);
  const double beams = scan.ranges_m.empty() ? 0.0 : static_cast<double>(scan.ranges_m.size() - 1);
  msg.angle_max = static_cast<float>(scan.angle_min_rad + scan.angle_increment_rad * beams);
  msg.scan_time = static_cast<float>(scan_time_s);
  msg.range_min = static_cast<float>(scan.range_min_m);
  msg.range_max = static_cast<float>(scan.range_max_m);
  msg.ranges = scan.ranges_m;
  return msg;
}

sensor_msgs::PointCloud2 toPointCloud2(const Scan3d& scan, const std::string& frame_id) {
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp = ros::Time(scan.stamp_s);
  msg.header.frame_id = frame_id;
  // Explicit offsets with a 20-byte point: every float stays 4-byte aligned (packed fields
  // would make a 19-byte point and misaligned float stores).
  const auto field = [](const char* name, std::uint32_t offset, std::uint8_t type) {
    sensor_msgs::PointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = type;
    f.count = 1;
    return f;
  };
  msg.fields = {field("x", 0, sensor_msgs::PointField::FLOAT32),
                field("y", 4, sensor_msgs::PointField::FLOAT32),
                field("z", 8, sensor_msgs::PointField::FLOAT32),
                field("intensity", 12, sensor_msgs::PointField::FLOAT32),
                field("ring", 16, sensor_msgs::PointField::UINT16),
                field("surface", 18, sensor_msgs::PointField::UINT8)};
  msg.point_step = 20;
  sensor_msgs::PointCloud2Modifier modifier(msg);
  modifier.resize(scan.points_in_lidar.size());
  sensor_msgs::PointCloud2Iterator<float> x(msg, "x");
  sensor_msgs::PointCloud2Iterator<float> intensity(msg, "intensity");
  sensor_msgs::PointCloud2Iterator<std::uint16_t> ring(msg, "ring");
  sensor_msgs::PointCloud2Iterator<std::uint8_t> surface(msg, "surface");
  for (std::size_t i = 0; i < scan.points_in_lidar.size();
       ++i, ++x, ++intensity, ++ring, ++surface) {
    x[0] = scan.points_in_lidar[i].x();
    x[1] = scan.points_in_lidar[i].y();
    x[2] = scan.points_in_lidar[i].z();
    *intensity = scan.intensity[i];
    *ring = scan.ring[i];
    *surface = static_cast<std::uint8_t>(scan.surface[i]);
  }
  msg.is_dense = true;  // only returns: no NaN points
  return msg;
}

sensor_msgs::Image toImage(const CameraFrame& frame, const std::string& frame_id) {
  sensor_msgs::Image msg;
  msg.header.stamp = ros::Time(frame.stamp_s);
  msg.header.frame_id = frame_id;
  msg.width = static_cast<std::uint32_t>(frame.width);
  msg.height = static_cast<std::uint32_t>(frame.height);
  msg.encoding = sensor_msgs::image_encodings::RGB8;
  msg.is_bigendian = 0;
  msg.step = 3 * msg.width;
  msg.data = frame.rgb;
  return msg;
}

sensor_msgs::CameraInfo toCameraInfo(const CameraConfig& config, const std::string& frame_id,
                                     double stamp_s) {
  const CameraIntrinsics k = intrinsics(config);
  sensor_msgs::CameraInfo msg;
  msg.header.stamp = ros::Time(stamp_s);
  msg.header.frame_id = frame_id;
  msg.width = static_cast<std::uint32_t>(k.width);
  msg.height = static_cast<std::uint32_t>(k.height);
  msg.distortion_model = "plumb_bob";
  msg.D.assign(5, 0.0);
  msg.K = {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0};
  msg.R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  msg.P = {k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return msg;
}

multilevel_mapping::ImageBoxArray toImageBoxes(const CameraFrame& frame,
                                               const std::string& frame_id) {
  multilevel_mapping::ImageBoxArray msg;
  msg.header.stamp = ros::Time(frame.stamp_s);
  msg.header.frame_id = frame_id;
  for (const RampBox& box : frame.ramp_boxes) {
    multilevel_mapping::ImageBox out;
    out.ramp = box.ramp;
    out.x_min = box.x_min;
    out.y_min = box.y_min;
    out.x_max = box.x_max;
    out.y_max = box.y_max;
    out.visible_pixels = box.visible_pixels;
    msg.boxes.push_back(out);
  }
  return msg;
}

sensor_msgs::Imu toImu(const ImuSample& imu, const ImuNoise& noise, const std::string& frame_id,
                       double stamp_s) {
  sensor_msgs::Imu msg;
  msg.header.stamp = ros::Time(stamp_s);
  msg.header.frame_id = frame_id;
  msg.orientation.x = imu.orientation.x();
  msg.orientation.y = imu.orientation.y();
  msg.orientation.z = imu.orientation.z();
  msg.orientation.w = imu.orientation.w();
  msg.angular_velocity.x = imu.angular_velocity_radps.x();
  msg.angular_velocity.y = imu.angular_velocity_radps.y();
  msg.angular_velocity.z = imu.angular_velocity_radps.z();
  msg.linear_acceleration.x = imu.linear_acceleration_mps2.x();
  msg.linear_acceleration.y = imu.linear_acceleration_mps2.y();
  msg.linear_acceleration.z = imu.linear_acceleration_mps2.z();
  const double roll_pitch = noise.orientation_sigma_rad * noise.orientation_sigma_rad;
  msg.orientation_covariance = {roll_pitch, 0, 0, 0, roll_pitch, 0,
                                0,          0, noise.yaw_sigma_rad * noise.yaw_sigma_rad};
  for (int i = 0; i < 3; ++i) {
    msg.angular_velocity_covariance[4 * i] = noise.gyro_sigma_radps * noise.gyro_sigma_radps;
    msg.linear_acceleration_covariance[4 * i] = noise.accel_sigma_mps2 * noise.accel_sigma_mps2;
  }
  return msg;
}

}  // namespace mlm::sim::conversions
