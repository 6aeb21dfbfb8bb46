// A synthetic world for the LiDAR odometry's tests: the inside of a box room with solid boxes in
// it, the distance along a ray to its first surface, and a VLP-16's noise-free turn in it.
// gtest-free.
#pragma once

#include "multilevel_mapping/common/types.hpp"
#include "multilevel_mapping/leader/points.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace mlm::test {

struct Box {
  Vector3 lo;
  Vector3 hi;
};

struct BoxWorld {
  Box room;                ///< the LiDAR sees its inside: floor, walls, ceiling
  std::vector<Box> solids;  ///< boxes standing in it
};

/// Distance to the first surface along a unit ray from inside the room (slab method).
inline double castRay(const BoxWorld& world, const Vector3& origin, const Vector3& direction) {
  double nearest = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    if (direction[axis] > 0.0) {
      nearest = std::min(nearest, (world.room.hi[axis] - origin[axis]) / direction[axis]);
    } else if (direction[axis] < 0.0) {
      nearest = std::min(nearest, (world.room.lo[axis] - origin[axis]) / direction[axis]);
    }
  }
  for (const Box& box : world.solids) {
    double enter = 0.0;
    double leave = std::numeric_limits<double>::infinity();
    for (int axis = 0; axis < 3; ++axis) {
      const double t1 = (box.lo[axis] - origin[axis]) / direction[axis];
      const double t2 = (box.hi[axis] - origin[axis]) / direction[axis];
      enter = std::max(enter, std::min(t1, t2));
      leave = std::min(leave, std::max(t1, t2));
    }
    if (enter <= leave) nearest = std::min(nearest, enter);
  }
  return nearest;
}

/// A 12 x 8 x 3 m room with a crate, a pillar and a low box.
inline BoxWorld boxRoom() {
  return {{Vector3(-6, -4, 0), Vector3(6, 4, 3)},
          {{Vector3(1.5, 1.0, 0), Vector3(2.5, 2.0, 1.0)},
           {Vector3(-3.15, -2.15, 0), Vector3(-2.85, -1.85, 3.0)},
           {Vector3(-2.4, 2.25, 0), Vector3(-1.6, 2.75, 0.6)}}};
}

/// One noise-free turn from T_world_base in `world`: 16 rings over +-15 deg, `columns` columns
/// `column_deg` apart, the LiDAR 0.6 m above base_link, returns beyond max_range_m dropped.
inline leader::Points ringScan(const BoxWorld& world, const Pose3& T_world_base, int columns,
                       double column_deg,
                       double max_range_m = std::numeric_limits<double>::infinity()) {
  const Pose3 T_world_lidar = T_world_base * Eigen::Translation3d(0.0, 0.0, 0.6);
  leader::Points points_in_lidar;
  for (int column = 0; column < columns; ++column) {
    const double azimuth = column * column_deg * M_PI / 180.0;
    for (int ring = 0; ring < 16; ++ring) {
      const double elevation = (-15.0 + 2.0 * ring) * M_PI / 180.0;
      const Vector3 in_lidar(std::cos(elevation) * std::cos(azimuth),
                             std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      const double range =
          castRay(world, T_world_lidar.translation(), T_world_lidar.linear() * in_lidar);
      if (range < max_range_m) points_in_lidar.push_back((range * in_lidar).cast<float>());
    }
  }
  return points_in_lidar;
}

}  // namespace mlm::test
