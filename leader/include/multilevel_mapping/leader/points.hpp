// The point sets the leader's pipeline passes between its stages, and the gravity alignment that
// every stage shares. ROS-free; no PCL here, so that this header stays cheap to include.
#pragma once

#include "multilevel_mapping/common/types.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace mlm::leader {

/// Points of one scan or map, in the frame the name says (`points_in_lidar`, `points_in_map`).
using Points = std::vector<Eigen::Vector3f>;

/// Rotation R = Ry(pitch) Rx(roll) that turns vectors of a frame with that roll and pitch
/// (from the IMU) into a gravity-aligned frame with the same yaw: z up, x the heading projected
/// on the horizontal plane. Points in the lidar frame times R are "points in gravity".
inline Eigen::Matrix3f gravityAlignment(double roll_rad, double pitch_rad) {
  return (Eigen::AngleAxisf(static_cast<float>(pitch_rad), Eigen::Vector3f::UnitY()) *
          Eigen::AngleAxisf(static_cast<float>(roll_rad), Eigen::Vector3f::UnitX()))
      .toRotationMatrix();
}

}  // namespace mlm::leader
