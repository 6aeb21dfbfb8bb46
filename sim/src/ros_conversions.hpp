// The simulator's sensor frames as ROS messages. Free functions, testable without roscore.
#pragma once

#include "multilevel_mapping/sim/simulator.hpp"

#include <multilevel_mapping/ImageBoxArray.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>

#include <string>

namespace mlm::sim::conversions {

/// A 2D sweep; ranges keep REP 117's infinities.
sensor_msgs::LaserScan toLaserScan(const Scan2d& scan, const std::string& frame_id, double scan_time_s);

/// A 3D turn as the Velodyne driver publishes it: fields x y z intensity (float32) and ring
/// (uint16), plus `surface` (uint8, SurfaceClass) that only evaluation code may read.
sensor_msgs::PointCloud2 toPointCloud2(const Scan3d& scan, const std::string& frame_id);

/// The image as rgb8.
sensor_msgs::Image toImage(const CameraFrame& frame, const std::string& frame_id);
/// Pinhole intrinsics without distortion (plumb_bob, zero coefficients).
sensor_msgs::CameraInfo toCameraInfo(const CameraConfig& config, const std::string& frame_id,
                                     double stamp_s);
/// The ground-truth boxes of the ramps in view.
multilevel_mapping::ImageBoxArray toImageBoxes(const CameraFrame& frame, const std::string& frame_id);

/// An IMU reading with the covariances of its noise model.
sensor_msgs::Imu toImu(const ImuSample& imu, const ImuNoise& noise, const std::string& frame_id,
                       double stamp_s);

}  // namespace mlm::sim::conversions
