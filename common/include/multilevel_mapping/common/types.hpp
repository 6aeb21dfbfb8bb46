// Domain names for the Eigen types used across the stack, and the small value types that every
// role shares. ROS-free.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mlm {

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
using Quaternion = Eigen::Quaterniond;

/// Rigid transform in the plane. Named by frames where it is used: `T_map_base` maps points in
/// `base` to points in `map`.
using Pose2 = Eigen::Isometry2d;
/// Rigid transform in space, named by frames as `Pose2`.
using Pose3 = Eigen::Isometry3d;

/// Index of a level. 0 is the level the first robot starts on; each level has a nominal floor
/// height [m] kept beside it.
using LevelId = std::int32_t;

/// Column (x) and row (y) of a grid cell; row 0 is the row at the grid origin.
using CellIndex = Eigen::Array2i;

/// Pose2 from x [m], y [m] and yaw [rad].
inline Pose2 makePose2(double x, double y, double yaw) {
  Pose2 pose = Pose2::Identity();
  pose.translation() = Vector2(x, y);
  pose.linear() = Eigen::Rotation2Dd(yaw).toRotationMatrix();
  return pose;
}

/// Yaw [rad] in (-pi, pi] of a planar pose.
inline double yawOf(const Pose2& pose) {
  return std::atan2(pose.linear()(1, 0), pose.linear()(0, 0));
}

/// Pose3 from a translation [m] and roll, pitch, yaw [rad] (rotation Rz(yaw) Ry(pitch) Rx(roll)).
inline Pose3 makePose3(const Vector3& translation, double roll, double pitch, double yaw) {
  Pose3 pose = Pose3::Identity();
  pose.translation() = translation;
  pose.linear() = (Eigen::AngleAxisd(yaw, Vector3::UnitZ()) *
                   Eigen::AngleAxisd(pitch, Vector3::UnitY()) *
                   Eigen::AngleAxisd(roll, Vector3::UnitX()))
                      .toRotationMatrix();
  return pose;
}

/// Roll, pitch, yaw [rad] of a rotation composed as in `makePose3` (pitch in [-pi/2, pi/2]).
inline Vector3 rollPitchYawOf(const Pose3& pose) {
  const Eigen::Matrix3d& R = pose.linear();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Vector3(roll, pitch, yaw);
}

/// The planar part of a 3D pose: x, y and yaw; z, roll and pitch are dropped.
inline Pose2 toPose2(const Pose3& pose) {
  return makePose2(pose.translation().x(), pose.translation().y(), rollPitchYawOf(pose).z());
}

/// Wraps an angle [rad] into (-pi, pi].
inline double wrapAngle(double angle_rad) {
  return std::atan2(std::sin(angle_rad), std::cos(angle_rad));
}

}  // namespace mlm
